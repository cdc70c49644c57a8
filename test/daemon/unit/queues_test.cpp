#include <catch2/catch.hpp>

#include <cstdint>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/mailbox.hpp"
#include "cahsor/daemon/spsc_ring.hpp"

using namespace cahsor::daemon;

TEST_CASE("SpscRing: fills to capacity, refuses and counts the next push, drains in order") {
  SpscRing<int, 4> r;
  for (int i = 0; i < 4; ++i)
    REQUIRE(r.try_push(i));
  CHECK_FALSE(r.try_push(99));
  CHECK(r.counters().dropped == 1);
  CHECK(r.counters().high_water == 0);  // kept by the consumer: nothing popped yet
  CHECK(r.size_approx() == 4);
  for (int i = 0; i < 4; ++i) {
    int v = -1;
    REQUIRE(r.try_pop(v));
    CHECK(v == i);
  }
  CHECK(r.counters().high_water == 4);
  int v = -1;
  CHECK_FALSE(r.try_pop(v));
  CHECK(v == -1);
  // Wrap-around several times with indices past the capacity.
  for (int i = 0; i < 37; ++i) {
    REQUIRE(r.try_push(i));
    REQUIRE(r.try_pop(v));
    CHECK(v == i);
  }
  CHECK(r.counters().pushed == 41);
  CHECK(r.counters().dropped == 1);
  CHECK(r.counters().high_water == 4);  // one in, one out never raised it
  REQUIRE(r.try_push(1));
  REQUIRE(r.try_push(2));
  REQUIRE(r.try_pop(v));
  CHECK(r.counters().high_water == 4);
}

TEST_CASE("Mailbox: version 0 until written, then the latest value and its version") {
  struct V {
    double x;
    int y;
  };
  Mailbox<V> m;
  V out{-1.0, -1};
  CHECK(m.read(out) == 0);
  CHECK(out.x == -1.0);
  m.write({1.5, 2});
  CHECK(m.read(out) == 1);
  CHECK(out.x == 1.5);
  CHECK(out.y == 2);
  m.write({2.5, 3});
  m.write({3.5, 4});
  CHECK(m.read(out) == 3);
  CHECK(out.x == 3.5);
  CHECK(m.version() == 3);
}

#ifdef CAHSOR_TEST_HOOKS
TEST_CASE("Defect 9: a mailbox read gives up after bounded retries and keeps the caller's value") {
  Mailbox<std::uint64_t> box;
  box.write(41);
  std::uint64_t v = 0;
  REQUIRE(box.read(v) == 1);
  box.test_begin_write();  // a writer preempted mid-write (sequence odd)
  v = 7;
  CHECK(box.read(v) == box.kContended);
  CHECK(v == 7);  // untouched: the caller's last good value
  CHECK(box.contended() == 1);
  CHECK(box.read(v) == box.kContended);
  CHECK(box.contended() == 2);
  box.test_end_write();
  CHECK(box.read(v) == 2);  // the interrupted write's version (its payload was not changed)
  CHECK(v == 41);
  CHECK(box.contended() == 2);
}
#endif

TEST_CASE("Queues and mailboxes never allocate on push/pop/read/write") {
  static SpscRing<std::uint64_t, 64> r;
  static Mailbox<std::uint64_t> m;
  const std::uint64_t before = thread_allocations();
  for (std::uint64_t i = 0; i < 1000; ++i) {
    r.try_push(i);
    std::uint64_t v = 0;
    r.try_pop(v);
    m.write(i);
    m.read(v);
  }
  CHECK(thread_allocations() == before);
  // The counter itself works: one new is one allocation.
  auto* p = new int(3);
  CHECK(thread_allocations() == before + 1);
  delete p;
}

#include "cahsor/daemon/schedule.hpp"

TEST_CASE("PeriodicSchedule: absolute deadlines; an overrun jumps ahead and counts misses") {
  using namespace std::chrono_literals;
  const cahsor::MonoTime t0{10s};
  PeriodicSchedule s(t0, 20ms);
  CHECK(s.advance(t0 + 1ms) == 0);
  CHECK(s.next() == t0 + 20ms);
  CHECK(s.advance(t0 + 21ms) == 0);  // woke late but finished before the next deadline
  CHECK(s.next() == t0 + 40ms);
  CHECK(s.advance(t0 + 65ms) == 1);  // the 60 ms deadline passed: skip to 80
  CHECK(s.next() == t0 + 80ms);
  CHECK(s.advance(t0 + 145ms) == 3);  // 100, 120, 140 missed
  CHECK(s.next() == t0 + 160ms);
  CHECK(s.advance(t0 + 180ms) == 1);  // exactly on the next deadline counts as missed
  CHECK(s.next() == t0 + 200ms);
  CHECK(s.overruns() == 5);
}
