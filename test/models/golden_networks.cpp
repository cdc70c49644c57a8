// Every network and representation on every backend against the PyTorch golden vectors
// (models/FORMAT.md §5-6). Pass rule: max|c − g| ≤ 1e-4 · max|g| over each tensor.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"
#include "golden_files.hpp"

using namespace cahsor::models;

namespace {

const WeightFile& vectors() {
  static const WeightFile f = WeightFile::load(cahsor::models::test::golden_vectors_path());
  return f;
}
const WeightFile& weights() {
  static const WeightFile f = WeightFile::load(cahsor::models::test::golden_weights_path());
  return f;
}
const TensorView& g(const std::string& name) {
  const TensorView* t = vectors().find("golden." + name);
  if (t == nullptr) FAIL("golden tensor missing: " << name);
  return *t;
}

// max|c − g| / max|g|, the FORMAT.md pass measure.
double golden_err(const float* c, const TensorView& ref) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < ref.count; ++i) {
    const double d = std::abs(static_cast<double>(c[i]) - static_cast<double>(ref.data[i]));
    if (std::isnan(d)) return INFINITY;
    num = std::max(num, d);
    den = std::max(den, std::abs(static_cast<double>(ref.data[i])));
  }
  return den > 0.0 ? num / den : num;
}

void check(const std::string& name, Isa isa, const float* c, const TensorView& ref) {
  const double e = golden_err(c, ref);
  std::cout << "golden " << std::left << std::setw(22) << name << " " << std::setw(7)
            << isa_name(isa) << " max|c-g|/max|g| = " << std::scientific << std::setprecision(2)
            << e << std::defaultfloat << "\n";
  INFO(name << " on " << isa_name(isa));
  REQUIRE(e <= 1e-4);
}

int rows(const TensorView& t) {
  return static_cast<int>(t.shape[0]);
}

}  // namespace

TEST_CASE("golden: periodogram equals scipy.signal.periodogram", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    Workspace ws(m, 8);
    const auto& in = g("psd.in");
    std::vector<float> out(g("psd.out").count);
    m.psd(in.data, rows(in), out.data(), ws);
    check("psd", isa, out.data(), g("psd.out"));
  }
}

TEST_CASE("golden: vision encoder (trunk and output)", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    Workspace ws(m, 8);
    const auto& in = g("vision.in");
    std::vector<float> out(g("vision.out").count), trunk(g("vision.trunk").count);
    m.vision(in.data, rows(in), out.data(), ws, trunk.data());
    check("vision.trunk", isa, trunk.data(), g("vision.trunk"));
    check("vision.out", isa, out.data(), g("vision.out"));
  }
}

TEST_CASE("golden: speed encoder, joint VS encoder", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    Workspace ws(m, 16);
    std::vector<float> out(g("speed.out").count);
    m.speed(g("speed.in").data, rows(g("speed.in")), out.data(), ws);
    check("speed", isa, out.data(), g("speed.out"));
    std::vector<float> vs(g("vs.out").count);
    m.vs(g("vs.in_patch").data, g("vs.in_speed").data, rows(g("vs.in_speed")), vs.data(), ws);
    check("vs", isa, vs.data(), g("vs.out"));
  }
}

TEST_CASE("golden: inertia encoder (PSD features and output)", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    Workspace ws(m, 4);
    std::vector<float> out(g("inertia.out").count), pa(g("inertia.psd_accel").count),
        pg(g("inertia.psd_gyro").count);
    m.inertia(g("inertia.in_accel").data, g("inertia.in_gyro").data, 4, out.data(), ws, pa.data(),
              pg.data());
    check("inertia.psd_accel", isa, pa.data(), g("inertia.psd_accel"));
    check("inertia.psd_gyro", isa, pg.data(), g("inertia.psd_gyro"));
    check("inertia", isa, out.data(), g("inertia.out"));
  }
}

TEST_CASE("golden: projector", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    Workspace ws(m, 8);
    std::vector<float> out(g("projector.out").count);
    m.projector(g("projector.in").data, 8, out.data(), ws);
    check("projector", isa, out.data(), g("projector.out"));
  }
}

TEST_CASE("golden: heads VS, I, VSI (plain path)", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    Workspace ws(m, 64);
    for (HeadSet hs : kHeadSets) {
      const std::string c = std::string("heads_") + head_set_name(hs);
      std::vector<float> out(64 * 3), z(64 * 3);
      m.heads(hs, g(c + ".in_rep").data, g(c + ".in_cmd").data, 64, out.data(), ws, z.data());
      check(c + ".z", isa, z.data(), g(c + ".out_z"));
      check(c, isa, out.data(), g(c + ".out"));
    }
  }
}

TEST_CASE("golden: MPPI-shaped query batch through the factorised path", "[golden]") {
  const auto& idx = g("query.in_patch_index");
  const auto& sp = g("query.in_speed");
  const auto& cmd = g("query.in_cmd");
  const int n = static_cast<int>(idx.count);
  std::vector<Query> q(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const float* r = cmd.data + static_cast<std::size_t>(i) * kCmdRaw;  // FORMAT.md §3.6 row
    Query& x = q[static_cast<std::size_t>(i)];
    x = Query{
        static_cast<std::int32_t>(idx.data[i]), r[0], r[1], sp.data[2 * i], sp.data[2 * i + 1], {}};
    for (int j = 0; j < kCmdHistory; ++j)
      x.history.last[j] = Command{r[2 + 2 * j], r[3 + 2 * j]};
  }
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    const QueryEngine e(m);
    Workspace ws(m, 6);
    PatchCache cache(6);
    e.encode_patches(g("query.in_patch").data, 6, 0, cache, ws);
    std::vector<float> out(static_cast<std::size_t>(n) * 3);
    QueryWorkspace qws(16);  // several chunks
    REQUIRE(e.query_vs(cache, q.data(), n, out.data(), qws).ok());
    check("query", isa, out.data(), g("query.out"));
    QueryPool pool(e, 2, 8);
    std::vector<float> out2(out.size());
    REQUIRE(pool.query_vs(cache, q.data(), n, out2.data()).ok());
    check("query.pool2", isa, out2.data(), g("query.out"));
  }
}

TEST_CASE("golden: shared-control tick (VSI representation, fixed-rep heads)", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    const QueryEngine e(m);
    Workspace ws(m, 1);
    std::vector<float> rep(1024);
    m.vs(g("shared.in_patch").data, g("shared.in_speed").data, 1, rep.data(), ws);
    m.inertia(g("shared.in_accel").data, g("shared.in_gyro").data, 1, rep.data() + 512, ws);
    check("shared.rep", isa, rep.data(), g("shared.rep"));
    const auto& cmd = g("shared.in_cmd");
    const auto& h = g("shared.in_history");
    CommandHistory hist;
    for (int j = 0; j < kCmdHistory; ++j)
      hist.last[j] = Command{h.data[2 * j], h.data[2 * j + 1]};
    std::vector<float> out(300);
    QueryWorkspace qws(32);
    FixedRep fixed;
    REQUIRE(
        e.query_fixed(HeadSet::kVsi, rep.data(), hist, cmd.data, 100, out.data(), qws, fixed).ok());
    check("shared", isa, out.data(), g("shared.out"));
  }
}

TEST_CASE("golden: novelty of VS, I and VSI representations", "[golden]") {
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    const QueryEngine e(m);
    for (HeadSet kind : kHeadSets) {
      const std::string c = std::string("novelty_") + head_set_name(kind);
      const auto& in = g(c + ".in");
      std::vector<float> out(static_cast<std::size_t>(rows(in)));
      for (int i = 0; i < rows(in); ++i) {
        REQUIRE(e.novelty(kind, in.data + static_cast<std::size_t>(i) * in.shape[1],
                          out[static_cast<std::size_t>(i)])
                    .ok());
      }
      check(c, isa, out.data(), g(c + ".out"));
    }
  }
}

// Run only on a shipped weight file (models_golden_<name>, FORMAT.md §5): it must be a trained
// one with its whole record, within the size the repository allows.
TEST_CASE("shipped weights: a trained file with its provenance and statistics", "[.shipped]") {
  const std::string path = cahsor::models::test::golden_weights_path();
  const Model m = Model::load(path, kernels_for(default_isa()));
  const ModelMetadata& md = m.metadata();
  INFO(path << ": variant " << md.variant);
  REQUIRE_FALSE(md.is_random());
  REQUIRE_FALSE(md.head_sets.empty());
  REQUIRE(md.training.git_commit.size() >= 7);
  REQUIRE(md.training.data_manifest_sha256.size() == 64);
  REQUIRE(md.training.metrics_json != "{}");
  REQUIRE(md.training.seeds_json != "{}");
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  REQUIRE(static_cast<long>(f.tellg()) <= 25L * 1024 * 1024);
}
