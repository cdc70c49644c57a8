// QueryPool under ThreadSanitizer (label tsan): repeated batches through two threads, both
// query kinds interleaved, results identical to the single-thread engine every time.
#include <catch2/catch.hpp>

#include <atomic>
#include <random>
#include <string>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"

using namespace cahsor::models;

TEST_CASE("QueryPool: concurrent chunks equal the single-thread engine, repeatedly", "[tsan]") {
  const Model m = Model::load(std::string(CAHSOR_MODELS_GOLDEN_DIR) + "/weights_seed7.cahw");
  const QueryEngine e(m);
  const int np = 4, nq = 200;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> patches(static_cast<std::size_t>(np) * kPatchFloats);
  for (auto& x : patches)
    x = u(rng);
  Workspace ws(m, np);
  PatchCache cache(np);
  e.encode_patches(patches.data(), np, 0, cache, ws);
  std::vector<Query> q(nq);
  std::vector<float> cmd(2 * nq), rep(1024);
  const CommandHistory hist{{{2.0f, 0.1f}, {1.9f, 0.1f}, {1.8f, 0.05f}}};
  for (int i = 0; i < nq; ++i) {
    q[static_cast<std::size_t>(i)] =
        Query{i % np, 4.0f * u(rng), u(rng) - 0.5f, 4.0f * u(rng), 0.0f, hist};
    cmd[2 * i] = q[static_cast<std::size_t>(i)].v;
    cmd[2 * i + 1] = q[static_cast<std::size_t>(i)].steer;
  }
  for (auto& x : rep)
    x = 0.05f * (u(rng) - 0.5f);
  QueryWorkspace qws(16);
  FixedRep fixed;
  std::vector<float> ref_vs(3 * nq), ref_fx(3 * nq), out(3 * nq);
  REQUIRE(e.query_vs(cache, q.data(), nq, ref_vs.data(), qws).ok());
  REQUIRE(e.query_fixed(HeadSet::kVsi, rep.data(), hist, cmd.data(), nq, ref_fx.data(), qws, fixed)
              .ok());
  // The observer hears each worker on that worker's thread (the daemon's health slots).
  struct Counts final : PoolObserver {
    std::atomic<int> started{0}, batches{0}, other{0};
    void worker_started(int w) override { (w == 1 ? started : other).fetch_add(1); }
    void batch_done(int w) override { (w == 1 ? batches : other).fetch_add(1); }
  } seen;
  {
    QueryPool pool(e, 2, 16, {}, &seen);
    for (int round = 0; round < 20; ++round) {
      REQUIRE(pool.query_vs(cache, q.data(), nq, out.data()).ok());
      REQUIRE(out == ref_vs);
      REQUIRE(pool.query_fixed(HeadSet::kVsi, rep.data(), hist, cmd.data(), nq, out.data()).ok());
      REQUIRE(out == ref_fx);
    }
  }
  CHECK(seen.started == 1);
  CHECK(seen.batches == 40);  // every batch wakes every worker, chunks left for it or not
  CHECK(seen.other == 0);     // the caller's thread (0) is not a worker
}
