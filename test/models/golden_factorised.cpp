// Each exact factorisation of the query path against the plain computation (concatenations,
// LayerNorm on ψ, the command features standardised beside it, separate heads), on every
// backend; the novelty score against a double-precision reading of FORMAT.md §3.8.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"
#include "golden_files.hpp"
#include "test_util.hpp"

using namespace cahsor::models;
using cahsor::models::test::random_vec;

namespace {

const WeightFile& weights() {
  static const WeightFile f = WeightFile::load(cahsor::models::test::golden_weights_path());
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

CommandHistory random_history(std::mt19937& rng) {
  std::uniform_real_distribution<float> v(-1.0f, 4.8f), d(-0.51f, 0.51f);
  CommandHistory h;
  for (auto& c : h.last)
    c = Command{v(rng), d(rng)};
  return h;
}

// The raw command row of FORMAT.md §3.6.
void put_row(float v, float steer, const CommandHistory& h, float* row) {
  row[0] = v;
  row[1] = steer;
  for (int j = 0; j < kCmdHistory; ++j) {
    row[2 + 2 * j] = h.last[j].v;
    row[3 + 2 * j] = h.last[j].steer;
  }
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
    x = Query{pick(rng), v(rng), d(rng), v(rng), vy(rng), random_history(rng)};
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    const QueryEngine e(m);
    Workspace ws(m, nq);
    // Plain: ψV per patch, then per query concat [ψV ‖ ψS] → fc1 → fc2 → L2, then the heads
    // on ψ and the raw command row.
    std::vector<float> vis(static_cast<std::size_t>(np) * 512);
    m.vision(patches.data(), np, vis.data(), ws);
    std::vector<float> vq(static_cast<std::size_t>(nq) * 512), sq(nq * 2), cq(nq * kCmdRaw);
    for (int i = 0; i < nq; ++i) {
      std::copy_n(vis.data() + q[i].patch * 512, 512, vq.data() + i * 512);
      sq[2 * i] = q[i].speed_vx;
      sq[2 * i + 1] = q[i].speed_vy;
      put_row(q[i].v, q[i].steer, q[i].history, cq.data() + i * kCmdRaw);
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
    // The history matters: another history gives other predictions.
    std::vector<Query> q2 = q;
    for (auto& x : q2)
      x.history.last[0].v += 1.0f;
    std::vector<float> other(nq * 3);
    REQUIRE(e.query_vs(cache, q2.data(), nq, other.data(), qws).ok());
    REQUIRE(err(other, fact) > 1e-3);
  }
}

TEST_CASE("factorised fixed-representation heads equal plain heads (VS, I, VSI)", "[factorised]") {
  std::mt19937 rng(12);
  const int n = 1000;
  std::vector<float> cand(2 * n);
  std::uniform_real_distribution<float> v(-1.0f, 4.8f), d(-0.51f, 0.51f);
  for (int i = 0; i < n; ++i) {
    cand[2 * i] = v(rng);
    cand[2 * i + 1] = d(rng);
  }
  const CommandHistory hist = random_history(rng);
  std::vector<float> rows(static_cast<std::size_t>(n) * kCmdRaw);
  for (int i = 0; i < n; ++i)
    put_row(cand[2 * i], cand[2 * i + 1], hist, rows.data() + i * kCmdRaw);
  for (Isa isa : supported_isas()) {
    const Model m = Model::from(weights(), kernels_for(isa));
    const QueryEngine e(m);
    Workspace ws(m, n);
    for (HeadSet hs : kHeadSets) {
      const int r = head_rep_size(hs);
      // Not unit-norm on purpose: the fold must not assume Σψ² = 1.
      const auto rep = random_vec(static_cast<std::size_t>(r), rng, -0.2f, 0.3f);
      std::vector<float> reps(static_cast<std::size_t>(n) * r);
      for (int i = 0; i < n; ++i)
        std::copy(rep.begin(), rep.end(), reps.begin() + i * r);
      std::vector<float> plain(n * 3), fact(n * 3), par(n * 3);
      m.heads(hs, reps.data(), rows.data(), n, plain.data(), ws);
      QueryWorkspace qws(128);
      FixedRep fixed;
      REQUIRE(e.query_fixed(hs, rep.data(), hist, cand.data(), n, fact.data(), qws, fixed).ok());
      INFO(isa_name(isa) << " " << head_set_name(hs));
      REQUIRE(err(fact, plain) < 1e-5);
      QueryPool pool(e, 2, 128);
      REQUIRE(pool.query_fixed(hs, rep.data(), hist, cand.data(), n, par.data()).ok());
      REQUIRE(par == fact);
      // In two steps (the product over ψ once, the history's terms after it): the same heads.
      FixedRep split;
      std::vector<float> two(n * 3);
      REQUIRE(e.prepare_rep(hs, rep.data(), split).ok());
      REQUIRE(e.set_history(random_history(rng), split).ok());  // replaced below: only h_rep stays
      REQUIRE(e.set_history(hist, split).ok());
      for (int i = 0; i < n; i += qws.chunk())
        e.fixed_chunk(split, cand.data() + 2 * i, std::min(qws.chunk(), n - i), two.data() + 3 * i,
                      qws);
      REQUIRE(err(two, plain) < 1e-5);
      CommandHistory bad = hist;
      bad.last[2].steer = std::nanf("");
      CHECK(e.set_history(bad, split).error == QueryError::kNonFiniteInput);
    }
  }
}

TEST_CASE("novelty equals FORMAT.md §3.8 evaluated in double, on every backend", "[factorised]") {
  std::mt19937 rng(13);
  const WeightFile& f = weights();
  std::vector<Model> models;
  for (Isa isa : supported_isas())
    models.push_back(Model::from(f, kernels_for(isa)));
  for (HeadSet kind : kHeadSets) {
    const std::string p = std::string("novelty_") + head_set_name(kind) + ".";
    const TensorView& mean = *f.find(p + "mean");
    const TensorView& comp = *f.find(p + "components");
    const TensorView& var = *f.find(p + "variances");
    const TensorView& res = *f.find(p + "residual_variances");
    const int r = head_rep_size(kind), k = static_cast<int>(comp.shape[0]);
    std::vector<std::vector<float>> inputs;
    inputs.emplace_back(mean.data, mean.data + r);  // the mean: distance 0
    for (int t = 0; t < 5; ++t) {
      auto x = random_vec(static_cast<std::size_t>(r), rng, -0.1f, 0.1f);
      for (int i = 0; i < r; ++i)
        x[static_cast<std::size_t>(i)] +=
            mean.data[i] + 0.02f * static_cast<float>(t) * comp.data[i];  // along component 0
      inputs.push_back(x);
    }
    for (const auto& x : inputs) {
      std::vector<double> dd(static_cast<std::size_t>(r)), e(static_cast<std::size_t>(r));
      for (int i = 0; i < r; ++i) {
        dd[static_cast<std::size_t>(i)] =
            static_cast<double>(x[static_cast<std::size_t>(i)]) - static_cast<double>(mean.data[i]);
        e[static_cast<std::size_t>(i)] = dd[static_cast<std::size_t>(i)];
      }
      double q = 0.0;
      for (int j = 0; j < k; ++j) {
        const float* c = comp.data + static_cast<std::size_t>(j) * static_cast<std::size_t>(r);
        double pj = 0.0;
        for (int i = 0; i < r; ++i)
          pj += static_cast<double>(c[i]) * dd[static_cast<std::size_t>(i)];
        q += pj * pj / static_cast<double>(var.data[j]);
        for (int i = 0; i < r; ++i)
          e[static_cast<std::size_t>(i)] -= pj * static_cast<double>(c[i]);
      }
      for (int i = 0; i < r; ++i) {
        q += e[static_cast<std::size_t>(i)] * e[static_cast<std::size_t>(i)] /
             static_cast<double>(res.data[i]);
      }
      const double ref = std::sqrt(q);
      for (const Model& m : models) {
        float got = -1.0f;
        REQUIRE(QueryEngine(m).novelty(kind, x.data(), got).ok());
        INFO(isa_name(m.kernels().isa)
             << " " << head_set_name(kind) << " ref " << ref << " got " << got);
        // The mean itself: d = 0 exactly, so the score is 0 exactly.
        if (ref == 0.0) {
          REQUIRE(got == 0.0f);
        } else {
          REQUIRE(std::abs(static_cast<double>(got) - ref) <= 1e-5 * ref);
        }
      }
    }
  }
}
