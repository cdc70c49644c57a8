// Each exact factorisation of the query path against the plain computation (concatenations,
// LayerNorm on the concatenated vector, separate heads), on every backend.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"
#include "test_util.hpp"

using namespace cahsor::models;
using cahsor::models::test::random_vec;

namespace {

const std::string kWeights = std::string(CAHSOR_MODELS_GOLDEN_DIR) + "/weights_seed7.cahw";

const WeightFile& weights() {
  static const WeightFile f = WeightFile::load(kWeights);
  return f;
}

// max|a − b| / max|b|
double err(const std::vector<float>& a, const std::vector<float>& b) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    num = std::max(num, std::abs(static_cast<double>(a[i]) - static_cast<double>(b[i])));
    den = std::max(den, std::abs(static_cast<double>(b[i])));
  }
  return std::isnan(num) ? std::numeric_limits<double>::infinity() : num / den;
}

}  // namespace

TEST_CASE("factorised VS query path equals encoder + concat + plain heads", "[factorised]") {
  std::mt19937 rng(11);
  const int np = 9, nq = 300;
  const auto patches = random_vec(static_cast<std::size_t>(np) * kPatchFloats, rng, 0.0f, 1.0f);
  std::vector<Query> q(nq);
  std::uniform_int_distribution<int> pick(0, np - 1);
  std::uniform_real_distribution<float> v(-1.0f, 4.8f), d(-0.51f, 0.51f), vy(-0.6f, 0.6f);
  for (auto& x : q)
    x = Query{pick(rng), v(rng), d(rng), v(rng), vy(rng)};
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    const QueryEngine e(m);
    Workspace ws(m, nq);
    // Plain: ψV per patch, then per query concat [ψV ‖ ψS] → fc1 → fc2 → L2, then the heads
    // with LayerNorm on [ψ ‖ c].
    std::vector<float> vis(static_cast<std::size_t>(np) * 512);
    m.vision(patches.data(), np, vis.data(), ws);
    std::vector<float> vq(static_cast<std::size_t>(nq) * 512), sq(nq * 2), cq(nq * 2);
    for (int i = 0; i < nq; ++i) {
      std::copy_n(vis.data() + q[i].patch * 512, 512, vq.data() + i * 512);
      sq[2 * i] = q[i].speed_vx;
      sq[2 * i + 1] = q[i].speed_vy;
      cq[2 * i] = q[i].v;
      cq[2 * i + 1] = q[i].steer;
    }
    std::vector<float> psi(static_cast<std::size_t>(nq) * 512), plain(nq * 3);
    m.vs_from_vision(vq.data(), sq.data(), nq, psi.data(), ws);
    m.heads(HeadSet::kVs, psi.data(), cq.data(), nq, plain.data(), ws);
    // Factorised, from the same ψV (isolates the algebra) and from the patches.
    PatchCache cache(np), cache2(np);
    e.cache_from_vision(vis.data(), np, 0, cache);
    e.encode_patches(patches.data(), np, 0, cache2, ws);
    for (int p = 0; p < np; ++p) {
      for (int j = 0; j < 512; ++j)
        REQUIRE(cache.row(p)[j] == cache2.row(p)[j]);
    }
    QueryWorkspace qws(64);
    std::vector<float> fact(nq * 3);
    REQUIRE(e.query_vs(cache, q.data(), nq, fact.data(), qws).ok());
    INFO(isa_name(isa));
    REQUIRE(err(fact, plain) < 1e-5);
    // Two threads hand out the same chunks: bitwise the same result.
    QueryPool pool(e, 2, 64);
    std::vector<float> par(nq * 3);
    REQUIRE(pool.query_vs(cache, q.data(), nq, par.data()).ok());
    REQUIRE(par == fact);
  }
}

TEST_CASE("factorised fixed-representation heads equal plain heads (VS, I, VSI)", "[factorised]") {
  std::mt19937 rng(12);
  const int n = 1000;
  std::vector<float> cmd(2 * n);
  std::uniform_real_distribution<float> v(-1.0f, 4.8f), d(-0.51f, 0.51f);
  for (int i = 0; i < n; ++i) {
    cmd[2 * i] = v(rng);
    cmd[2 * i + 1] = d(rng);
  }
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    const QueryEngine e(m);
    Workspace ws(m, n);
    for (HeadSet hs : {HeadSet::kVs, HeadSet::kI, HeadSet::kVsi}) {
      const int r = head_rep_size(hs);
      // Not unit-norm on purpose: the fold must not assume Σψ² = 1.
      const auto rep = random_vec(static_cast<std::size_t>(r), rng, -0.2f, 0.3f);
      std::vector<float> reps(static_cast<std::size_t>(n) * r);
      for (int i = 0; i < n; ++i)
        std::copy(rep.begin(), rep.end(), reps.begin() + i * r);
      std::vector<float> plain(n * 3), fact(n * 3), par(n * 3);
      m.heads(hs, reps.data(), cmd.data(), n, plain.data(), ws);
      QueryWorkspace qws(128);
      FixedRep fixed;
      REQUIRE(e.query_fixed(hs, rep.data(), cmd.data(), n, fact.data(), qws, fixed).ok());
      INFO(isa_name(isa) << " " << head_set_name(hs));
      REQUIRE(err(fact, plain) < 1e-5);
      QueryPool pool(e, 2, 128);
      REQUIRE(pool.query_fixed(hs, rep.data(), cmd.data(), n, par.data()).ok());
      REQUIRE(par == fact);
    }
  }
}
