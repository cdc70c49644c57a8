// After start-up nothing allocates: every network call and both query paths run with a global
// operator new that counts (this binary's only definition of it).
// This file replaces the global operator new/delete with malloc/free; GCC 12 cannot see that
// the pair matches once std::allocator is inlined and warns (-Wmismatched-new-delete).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>
#include <string>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"

#include "skip.hpp"

namespace {
std::atomic<long> g_news{0};
}

// Under AddressSanitizer the runtime's own operator new takes some allocations and its
// new/free bookkeeping then rejects this replacement: the count runs in unsanitized builds
// (RelWithDebInfo, the NEON stage) and the test reports Skipped in sanitized ones.
#if !defined(CAHSOR_SANITIZED)
void* operator new(std::size_t n) {
  g_news.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
#endif

using namespace cahsor::models;

TEST_CASE("no allocation after start-up: networks, patch cache, query paths, novelty", "[alloc]") {
#if defined(CAHSOR_SANITIZED)
  CAHSOR_SKIP("CAHSOR_REQUIRE_ALLOC_COUNT", "allocation counting needs an unsanitized build");
#endif
  const Model m = Model::load(std::string(CAHSOR_MODELS_GOLDEN_DIR) + "/weights_seed7.cahw",
                              kernels_for(default_isa()));
  const QueryEngine e(m);
  const int np = 8, nq = 300;
  Workspace ws(m, np);
  PatchCache cache(np);
  QueryWorkspace qws(64);
  QueryPool pool(e, 2, 64);
  FixedRep fixed;
  std::vector<float> patches(static_cast<std::size_t>(np) * kPatchFloats, 0.25f), out(np * 1024);
  std::vector<float> imu(2400, 0.1f), rep(1024, 0.03f), cmd(kCmdRaw * nq, 1.0f), res(3 * nq);
  const CommandHistory hist{{{2.0f, 0.1f}, {1.9f, 0.1f}, {1.8f, 0.05f}}};
  std::vector<Query> q(nq, Query{3, 2.0f, 0.1f, 2.0f, 0.05f, hist});
  std::vector<float> speed(2 * np, 1.0f);

  const long before = g_news.load();
  m.vision(patches.data(), np, out.data(), ws);
  m.vs(patches.data(), speed.data(), np, out.data(), ws);
  m.inertia(imu.data(), imu.data() + 1200, 1, out.data(), ws);
  m.heads(HeadSet::kVsi, rep.data(), cmd.data(), 1, out.data(), ws);
  e.encode_patches(patches.data(), np, 0, cache, ws);
  // Catch's assertions may allocate: collect the results and assert after counting.
  bool ok = e.query_vs(cache, q.data(), nq, res.data(), qws).ok();
  ok = ok &&
       e.query_fixed(HeadSet::kVsi, rep.data(), hist, cmd.data(), nq, res.data(), qws, fixed).ok();
  ok =
      ok && e.prepare_rep(HeadSet::kVsi, rep.data(), fixed).ok() && e.set_history(hist, fixed).ok();
  e.fixed_chunk(fixed, cmd.data(), 64, res.data(), qws);
  ok = ok && pool.query_vs(cache, q.data(), nq, res.data()).ok();
  ok = ok && pool.query_fixed(HeadSet::kVs, rep.data(), hist, cmd.data(), nq, res.data()).ok();
  float dist = 0.0f;
  for (HeadSet kind : kHeadSets)
    ok = ok && e.novelty(kind, rep.data(), dist).ok();
  const long after = g_news.load();
  REQUIRE(ok);
  REQUIRE(after - before == 0);
}
