// Every network and representation on every backend against the PyTorch golden vectors
// (models/FORMAT.md §5-6). Pass rule: max|c − g| ≤ 1e-4 · max|g| over each tensor.
#include <catch2/catch.hpp>

#include <cmath>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"

using namespace cahsor::models;

namespace {

const std::string kDir = CAHSOR_MODELS_GOLDEN_DIR;

const WeightFile& vectors() {
  static const WeightFile f = WeightFile::load(kDir + "/vectors_seed7.cahw");
  return f;
}
const WeightFile& weights() {
  static const WeightFile f = WeightFile::load(kDir + "/weights_seed7.cahw");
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
    for (HeadSet hs : {HeadSet::kVs, HeadSet::kI, HeadSet::kVsi}) {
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
    q[static_cast<std::size_t>(i)] = Query{static_cast<std::int32_t>(idx.data[i]), cmd.data[2 * i],
                                           cmd.data[2 * i + 1], sp.data[2 * i], sp.data[2 * i + 1]};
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
    std::vector<float> out(300);
    QueryWorkspace qws(32);
    FixedRep fixed;
    REQUIRE(e.query_fixed(HeadSet::kVsi, rep.data(), cmd.data, 100, out.data(), qws, fixed).ok());
    check("shared", isa, out.data(), g("shared.out"));
  }
}
