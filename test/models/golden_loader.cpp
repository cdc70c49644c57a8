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

using namespace cahsor::models;
using Catch::Matchers::Contains;

namespace {

const std::string kDir = CAHSOR_MODELS_GOLDEN_DIR;
const std::string kWeights = kDir + "/weights_seed7.cahw";

std::vector<std::byte> read_all(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<char> c((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<std::byte> b(c.size());
  std::memcpy(b.data(), c.data(), c.size());
  return b;
}

// Byte offset of a tensor's data, read from the table like any reader would.
std::size_t tensor_offset(const std::vector<std::byte>& b, const std::string& name) {
  std::uint32_t count;
  std::memcpy(&count, b.data() + 12, 4);
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::byte* e = b.data() + 64 + 128 * i;
    if (std::string(reinterpret_cast<const char*>(e)) == name) {
      std::uint64_t off;
      std::memcpy(&off, e + 104, 8);
      return static_cast<std::size_t>(off);
    }
  }
  FAIL("no tensor " << name);
  return 0;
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

}  // namespace

TEST_CASE("loader: the exported file loads, every tensor checked", "[loader]") {
  const WeightFile f = WeightFile::load(kWeights);
  REQUIRE(f.kind() == "cahsor-weights");
  REQUIRE(f.find("heads_vsi.bumpiness.fc1.weight") != nullptr);
  REQUIRE(reinterpret_cast<std::uintptr_t>(f.tensors()[0].data) % 64 == 0);
  REQUIRE_NOTHROW(Model::from(f, kernels_for(Isa::kScalar)));
  REQUIRE_THROWS_WITH(f.get("vs.fc1.bias", {511}), Contains("vs.fc1.bias") && Contains("[512]"));
}

TEST_CASE("loader: truncated files are refused, at every kind of cut", "[loader]") {
  const auto b = read_all(kWeights);
  for (std::size_t cut : {std::size_t{0}, std::size_t{7}, std::size_t{63},
                          std::size_t{64 + 128 * 3}, b.size() / 2, b.size() - 9, b.size() - 1}) {
    std::vector<std::byte> t(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(cut));
    const std::string msg = parse_error(t);
    INFO("cut at " << cut << ": " << msg);
    REQUIRE_THAT(msg, Contains("damaged.cahw"));
  }
}

TEST_CASE("loader: damaged bytes are refused naming what was damaged", "[loader]") {
  const auto good = read_all(kWeights);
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
  SECTION("version") {
    auto b = good;
    b[8] = std::byte{2};
    REQUIRE_THAT(parse_error(b), Contains("format_version 2"));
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
                   Contains("heads_vsi.bumpiness.fc1.weight") && Contains("[256,1025]"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_missing_tensor.cahw"),
               Contains("heads_i.roll.fc3.bias") && Contains("missing"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_extra_tensor.cahw"),
               Contains("heads_vs.roll.fc4.weight") && Contains("unexpected"));
  REQUIRE_THAT(model_error(kDir + "/weights_seed7_nan.cahw"),
               Contains("vs.fc2.bias") && Contains("element 17"));
  REQUIRE_THAT(model_error(kDir + "/vectors_seed7.cahw"), Contains("cahsor-golden"));
  REQUIRE_THAT(model_error(kDir + "/no_such_file.cahw"),
               Contains("no_such_file.cahw") && Contains("cannot open"));
}

TEST_CASE("networks: NaN inputs and oversize batches give clear errors", "[loader]") {
  const Model m = Model::load(kWeights, kernels_for(Isa::kScalar));
  Workspace ws(m, 2);
  std::vector<float> patch(2 * kPatchFloats, 0.5f), out(2 * 512);
  patch[kPatchFloats + 77] = std::numeric_limits<float>::quiet_NaN();
  REQUIRE_THROWS_WITH(m.vision(patch.data(), 2, out.data(), ws),
                      Contains("vision") && Contains("row 1 element 77"));
  REQUIRE_THROWS_AS(m.vision(patch.data(), 3, out.data(), ws), std::length_error);
  std::vector<float> rep(512, 0.01f), cmd = {1.0f, std::numeric_limits<float>::infinity()};
  std::vector<float> h(3);
  REQUIRE_THROWS_WITH(m.heads(HeadSet::kVs, rep.data(), cmd.data(), 1, h.data(), ws),
                      Contains("command"));
  std::vector<float> imu(400 * 3, 0.1f);
  imu[5] = std::numeric_limits<float>::quiet_NaN();
  REQUIRE_THROWS_WITH(m.inertia(imu.data(), imu.data(), 1, out.data(), ws), Contains("accel"));

  const QueryEngine e(m);
  PatchCache cache(2);
  patch[kPatchFloats + 77] = 0.5f;
  e.encode_patches(patch.data(), 2, 0, cache, ws);
  QueryWorkspace qws(4);
  std::vector<Query> q(3, Query{1, 2.0f, 0.1f, 2.0f, 0.0f});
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
  FixedRep fixed;
  rep[100] = std::numeric_limits<float>::quiet_NaN();
  std::vector<float> c2 = {1.0f, 0.0f};
  st = e.query_fixed(HeadSet::kVs, rep.data(), c2.data(), 1, qo.data(), qws, fixed);
  REQUIRE(st.error == QueryError::kNonFiniteInput);
  REQUIRE(st.index == 100);
}
