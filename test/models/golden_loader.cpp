// The weight loader on the real weight file and on damaged copies of it: every defect is refused
// with a message naming the file and (where there is one) the tensor; nothing crashes.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"
#include "file_bytes.hpp"

using namespace cahsor::models;
using Catch::Matchers::Contains;

namespace {

const std::string kDir = CAHSOR_MODELS_GOLDEN_DIR;
const std::string kWeights = kDir + "/weights_seed7.cahw";

const std::vector<std::byte>& weights_bytes() {  // read once; each section copies it
  static const std::vector<std::byte> b = cahsor::test::file_bytes<std::byte>(kWeights);
  return b;
}

// A tensor's table entry, read from the table like any reader would.
std::byte* tensor_entry(std::vector<std::byte>& b, const std::string& name) {
  std::uint32_t count;
  std::memcpy(&count, b.data() + 12, 4);
  for (std::uint32_t i = 0; i < count; ++i) {
    std::byte* e = b.data() + 64 + 128 * i;
    if (std::string(reinterpret_cast<const char*>(e)) == name) return e;
  }
  FAIL("no tensor " << name);
  return nullptr;
}

std::size_t tensor_offset(std::vector<std::byte>& b, const std::string& name) {
  std::uint64_t off;
  std::memcpy(&off, tensor_entry(b, name) + 104, 8);
  return static_cast<std::size_t>(off);
}

// After a deliberate change: the tensor's CRC (if named) and the file CRC are made right again,
// so only the model loader's checks can catch it.
void refresh_crcs(std::vector<std::byte>& b, const std::string& tensor = "") {
  if (!tensor.empty()) {
    std::byte* e = tensor_entry(b, tensor);
    std::uint64_t off, nbytes;
    std::memcpy(&off, e + 104, 8);
    std::memcpy(&nbytes, e + 112, 8);
    const std::uint32_t crc = crc32(b.data() + off, nbytes);
    std::memcpy(e + 120, &crc, 4);
  }
  const std::uint32_t crc = crc32(b.data(), b.size() - 8);
  std::memcpy(b.data() + b.size() - 8, &crc, 4);
}

void set_float(std::vector<std::byte>& b, const std::string& name, std::size_t index, float v) {
  std::memcpy(b.data() + tensor_offset(b, name) + 4 * index, &v, 4);
  refresh_crcs(b, name);
}

std::string parse_error(const std::vector<std::byte>& b) {
  try {
    (void)WeightFile::parse(b, "damaged.cahw");
  } catch (const WeightFileError& e) {
    return e.what();
  }
  return "";
}

std::string model_error(const std::string& path) {
  try {
    (void)Model::load(path, kernels_for(Isa::kScalar));
  } catch (const WeightFileError& e) {
    return e.what();
  }
  return "";
}

std::string model_error(const std::vector<std::byte>& b) {
  try {
    (void)Model::from(WeightFile::parse(b, "patched.cahw"), kernels_for(Isa::kScalar));
  } catch (const WeightFileError& e) {
    return e.what();
  }
  return "";
}

// A same-length replacement inside the provenance text, file CRC refreshed.
std::vector<std::byte> with_provenance_edit(std::vector<std::byte> b, const std::string& from,
                                            const std::string& to) {
  REQUIRE(from.size() == to.size());
  std::uint64_t off, size;
  std::memcpy(&off, b.data() + 32, 8);
  std::memcpy(&size, b.data() + 40, 8);
  std::string text(reinterpret_cast<const char*>(b.data() + off), size);
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  std::memcpy(b.data() + off + at, to.data(), to.size());
  refresh_crcs(b);
  return b;
}

}  // namespace

TEST_CASE("loader: the exported file loads, every tensor checked", "[loader]") {
  const WeightFile f = WeightFile::load(kWeights);
  REQUIRE(f.kind() == "cahsor-weights");
  REQUIRE(f.find("heads_vsi.bumpiness.fc1.weight") != nullptr);
  REQUIRE(reinterpret_cast<std::uintptr_t>(f.tensors()[0].data) % 64 == 0);
  REQUIRE_NOTHROW(Model::from(f, kernels_for(Isa::kScalar)));
  REQUIRE_THROWS_WITH(f.get("vs.fc1.bias", {511}), Contains("vs.fc1.bias") && Contains("[512]"));
}

TEST_CASE("loader: metadata of the random file (variant, provenance, statistics)", "[loader]") {
  const WeightFile f = WeightFile::load(kWeights);
  const Model m = Model::from(f, kernels_for(Isa::kScalar));
  const ModelMetadata& md = m.metadata();
  REQUIRE(m.variant() == "random");
  REQUIRE(md.is_random());
  REQUIRE(md.head_sets.size() == 3);
  for (HeadSet h : kHeadSets)
    REQUIRE(md.has_head_set(h));
  REQUIRE(md.command_period_s == Approx(0.02));
  REQUIRE(!md.training.git_commit.empty());
  REQUIRE(md.training.data_manifest_sha256 == "none");
  REQUIRE_THAT(md.training.seeds_json, Contains("\"weights\": 7"));
  REQUIRE(md.training.metrics_json == "{}");
  REQUIRE(md.quantile_levels == std::vector<float>{0.5f, 0.9f, 0.95f, 0.99f, 0.999f});
  const TensorView& lq = *f.find("labels.quantiles");
  for (int h = 0; h < 3; ++h) {
    REQUIRE(md.label_quantile(h, 0.95) == lq.data[h * 5 + 2]);
    REQUIRE(md.label_default_thresholds[static_cast<std::size_t>(h)] ==
            f.find("labels.default_thresholds")->data[h]);
  }
  REQUIRE_FALSE(md.label_quantile(0, 0.97).has_value());
  REQUIRE_FALSE(md.label_quantile(3, 0.95).has_value());
  for (HeadSet kind : kHeadSets) {
    const NoveltyModel& nm = md.novelty_model(kind);
    const std::string p = std::string("novelty_") + head_set_name(kind) + ".";
    REQUIRE(nm.rep() == head_rep_size(kind));
    REQUIRE(nm.rank() == 64);
    REQUIRE(nm.default_threshold() == f.find(p + "default_threshold")->data[0]);
    REQUIRE(md.novelty_quantile(kind, 0.99) == f.find(p + "quantiles")->data[3]);
  }
}

TEST_CASE("loader: truncated files are refused, at every kind of cut", "[loader]") {
  const auto& b = weights_bytes();
  for (std::size_t cut : {std::size_t{0}, std::size_t{7}, std::size_t{63},
                          std::size_t{64 + 128 * 3}, b.size() / 2, b.size() - 9, b.size() - 1}) {
    std::vector<std::byte> t(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(cut));
    const std::string msg = parse_error(t);
    INFO("cut at " << cut << ": " << msg);
    REQUIRE_THAT(msg, Contains("damaged.cahw"));
  }
}

TEST_CASE("loader: damaged bytes are refused naming what was damaged", "[loader]") {
  const auto& good = weights_bytes();
  SECTION("tensor data: CRC names the tensor") {
    auto b = good;
    b[tensor_offset(b, "vs.vision.skip3.conv2.weight") + 40] ^= std::byte{0x10};
    REQUIRE_THAT(parse_error(b), Contains("vs.vision.skip3.conv2.weight") && Contains("CRC"));
  }
  SECTION("magic") {
    auto b = good;
    b[2] = std::byte{'X'};
    REQUIRE_THAT(parse_error(b), Contains("magic"));
  }
  SECTION("version 1 (the previous format) and an unknown one") {
    auto b = good;
    b[8] = std::byte{1};
    REQUIRE_THAT(parse_error(b), Contains("damaged.cahw") && Contains("format_version 1") &&
                                     Contains("reads 2") && Contains("re-export"));
    b[8] = std::byte{3};
    REQUIRE_THAT(parse_error(b), Contains("format_version 3"));
  }
  SECTION("provenance JSON: syntax, and the container's keys") {
    auto b =
        with_provenance_edit(good, "\"kind\": \"cahsor-weights\"", "\"kind\"  \"cahsor-weights\"");
    REQUIRE_THAT(parse_error(b), Contains("provenance JSON at byte") && Contains("':'"));
    b = with_provenance_edit(good, "\"kind\": \"cahsor-weights\"", "\"kind\": 17              ");
    REQUIRE_THAT(parse_error(b), Contains("'kind'") && Contains("not a string"));
    b = with_provenance_edit(good, "\"format_version\": 2", "\"format_version\": 1");
    REQUIRE_THAT(parse_error(b), Contains("'format_version'") && Contains("byte"));
    b = with_provenance_edit(good, "\"bn_eps\"", "\"kind\"  ");
    REQUIRE_THAT(parse_error(b), Contains("duplicate key") && Contains("byte"));
  }
  SECTION("dtype of a tensor") {
    auto b = good;
    b[64 + 128 * 5 + 80] = std::byte{2};
    REQUIRE_THAT(parse_error(b), Contains("dtype 2"));
  }
  SECTION("shape field without matching nbytes") {
    auto b = good;
    b[64 + 128 * 0 + 88] = std::byte{9};
    REQUIRE_THAT(parse_error(b), Contains("vs.vision.block1.conv.weight") && Contains("nbytes"));
  }
  SECTION("provenance or padding: file CRC") {
    auto b = good;
    std::uint64_t prov;
    std::memcpy(&prov, good.data() + 32, 8);
    b[prov + 1] ^= std::byte{1};
    REQUIRE_THAT(parse_error(b), Contains("file CRC"));
  }
  SECTION("end magic") {
    auto b = good;
    b[b.size() - 1] = std::byte{'X'};
    REQUIRE_THAT(parse_error(b), Contains("end magic"));
  }
}

TEST_CASE("loader: container-valid files with wrong contents are refused by the model",
          "[loader]") {
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_bad_shape.cahw"),
               Contains("weights_seed7_bad_shape.cahw") &&
                   Contains("heads_vsi.bumpiness.fc1.weight") && Contains("[256,1033]"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_missing_tensor.cahw"),
               Contains("heads_i.roll.fc3.bias") && Contains("missing"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_extra_tensor.cahw"),
               Contains("heads_vs.roll.fc4.weight") && Contains("unexpected"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_nan.cahw"),
               Contains("vs.fc2.bias") && Contains("element 17"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_no_commit.cahw"),
               Contains("weights_seed7_no_commit.cahw") && Contains("'training.git_commit'") &&
                   Contains("missing"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_no_variant.cahw"),
               Contains("'variant'") && Contains("missing"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_bad_head_set.cahw"),
               Contains("'head_sets'") && Contains("byte"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_bad_period.cahw"),
               Contains("'command_period_s'") && Contains("-0.02"));
  REQUIRE_THAT(model_error(kDir + "/vectors_seed7.cahw"), Contains("cahsor-golden"));
  REQUIRE_THAT(model_error(kDir + "/no_such_file.cahw"),
               Contains("no_such_file.cahw") && Contains("cannot open"));
}

TEST_CASE("loader: wrong metadata values are refused naming tensor, element and byte", "[loader]") {
  const auto& good = weights_bytes();
  auto b = good;
  set_float(b, "novelty_vsi.variances", 5, 0.0f);
  const std::size_t at = tensor_offset(b, "novelty_vsi.variances") + 20;
  REQUIRE_THAT(model_error(b), Contains("patched.cahw") && Contains("'novelty_vsi.variances'") &&
                                   Contains("element 5") &&
                                   Contains("byte " + std::to_string(at)) && Contains(">= 1e-12"));
  b = good;
  set_float(b, "stats.quantile_levels", 2, 0.85f);
  REQUIRE_THAT(model_error(b),
               Contains("'stats.quantile_levels' element 2") && Contains("strictly increasing"));
  b = good;
  set_float(b, "labels.quantiles", 8, -1.0f);
  REQUIRE_THAT(model_error(b), Contains("'labels.quantiles' element 8") && Contains("negative"));
  b = good;
  set_float(b, "labels.default_thresholds", 1, std::numeric_limits<float>::quiet_NaN());
  REQUIRE_THAT(model_error(b),
               Contains("'labels.default_thresholds' element 1") && Contains("not finite"));
  b = good;
  set_float(b, "novelty_i.components", 3, 0.5f);
  REQUIRE_THAT(model_error(b), Contains("'novelty_i.components'") && Contains("orthonormal"));
  b = good;
  set_float(b, "novelty_vs.residual_variances", 0, -2.0f);
  REQUIRE_THAT(model_error(b), Contains("'novelty_vs.residual_variances' element 0"));
  // A shorter variances tensor than there are components: the shape names it.
  b = good;
  std::byte* e = tensor_entry(b, "novelty_i.variances");
  const std::uint32_t k = 63;
  const std::uint64_t nbytes = 4 * k;
  std::memcpy(e + 88, &k, 4);
  std::memcpy(e + 112, &nbytes, 8);
  refresh_crcs(b, "novelty_i.variances");
  REQUIRE_THAT(model_error(b),
               Contains("'novelty_i.variances'") && Contains("[63]") && Contains("[64]"));
}

TEST_CASE("networks: NaN inputs and oversize batches give clear errors", "[loader]") {
  const Model m = Model::load(kWeights, kernels_for(Isa::kScalar));
  Workspace ws(m, 2);
  std::vector<float> patch(2 * kPatchFloats, 0.5f), out(2 * 512);
  patch[kPatchFloats + 77] = std::numeric_limits<float>::quiet_NaN();
  REQUIRE_THROWS_WITH(m.vision(patch.data(), 2, out.data(), ws),
                      Contains("vision") && Contains("row 1 element 77"));
  REQUIRE_THROWS_AS(m.vision(patch.data(), 3, out.data(), ws), std::length_error);
  std::vector<float> rep(512, 0.01f), cmd = {1.0f, 0.0f, 1.0f, 0.0f, 1.0f, 0.0f, 1.0f, 0.0f};
  cmd[5] = std::numeric_limits<float>::infinity();
  std::vector<float> h(3);
  REQUIRE_THROWS_WITH(m.heads(HeadSet::kVs, rep.data(), cmd.data(), 1, h.data(), ws),
                      Contains("command") && Contains("element 5"));
  std::vector<float> imu(400 * 3, 0.1f);
  imu[5] = std::numeric_limits<float>::quiet_NaN();
  REQUIRE_THROWS_WITH(m.inertia(imu.data(), imu.data(), 1, out.data(), ws), Contains("accel"));

  const QueryEngine e(m);
  PatchCache cache(2);
  patch[kPatchFloats + 77] = 0.5f;
  e.encode_patches(patch.data(), 2, 0, cache, ws);
  QueryWorkspace qws(4);
  std::vector<Query> q(3, Query{1, 2.0f, 0.1f, 2.0f, 0.0f, {}});
  std::vector<float> qo(9);
  q[2].patch = 2;
  auto st = e.query_vs(cache, q.data(), 3, qo.data(), qws);
  REQUIRE(st.error == QueryError::kBadPatchIndex);
  REQUIRE(st.index == 2);
  q[2].patch = 0;
  q[1].speed_vy = std::numeric_limits<float>::quiet_NaN();
  st = e.query_vs(cache, q.data(), 3, qo.data(), qws);
  REQUIRE(st.error == QueryError::kNonFiniteInput);
  REQUIRE(st.index == 1);
  REQUIRE(std::string(st.what()).find("non-finite") != std::string::npos);
  q[1].speed_vy = 0.0f;
  q[2].history.last[2].steer = std::numeric_limits<float>::infinity();
  st = e.query_vs(cache, q.data(), 3, qo.data(), qws);
  REQUIRE(st.error == QueryError::kNonFiniteInput);
  REQUIRE(st.index == 2);
  FixedRep fixed;
  CommandHistory hist;
  std::vector<float> c2 = {1.0f, 0.0f};
  hist.last[1].v = std::numeric_limits<float>::quiet_NaN();
  st = e.query_fixed(HeadSet::kVs, rep.data(), hist, c2.data(), 1, qo.data(), qws, fixed);
  REQUIRE(st.error == QueryError::kNonFiniteInput);
  hist.last[1].v = 1.0f;
  rep[100] = std::numeric_limits<float>::quiet_NaN();
  st = e.query_fixed(HeadSet::kVs, rep.data(), hist, c2.data(), 1, qo.data(), qws, fixed);
  REQUIRE(st.error == QueryError::kNonFiniteInput);
  REQUIRE(st.index == 100);
  float dist = -1.0f;
  st = e.novelty(HeadSet::kVs, rep.data(), dist);
  REQUIRE(st.error == QueryError::kNonFiniteInput);
  REQUIRE(st.index == 100);
  REQUIRE(dist == -1.0f);
}
