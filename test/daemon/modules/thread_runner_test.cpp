// The one thread loop (ThreadRunner::loop) on a ManualClock: what every thread's health slot gets
// per iteration (progress, loops, overruns, lateness, allocations), pacing, stop, and the
// test-only stall hook.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "cahsor/daemon/thread_runner.hpp"
#include "manual_pacer.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {

struct Bench {
  ManualClock clock;
  test::ManualPacer pacer{clock};
  HealthRegistry reg;
  ThreadSlot* slot = reg.add("worker", true);
  MonoTime start = clock.now();
};

}  // namespace

TEST_CASE("ThreadRunner: each step that progressed is a loop with its time, overruns, lateness") {
  Bench b;
  ThreadRunner r(b.clock, b.pacer, b.start);
  int n = 0;
  const bool hung = r.loop(*b.slot, {"worker"}, [&] {
    b.clock.advance(10ms);
    ++n;
    if (n == 5) r.request_stop();
    LoopStep s;
    s.progressed = n != 3;  // the third found nothing to do
    s.overruns = static_cast<std::uint64_t>(n);
    s.late_ns = n == 2 ? 700 : 100;
    return s;
  });
  CHECK_FALSE(hung);
  CHECK(n == 5);
  CHECK(b.slot->loops.load() == 4);
  CHECK(b.slot->last_progress_ns.load() == to_ns(b.start + 50ms));
  CHECK(b.slot->overruns.load() == 5);
  CHECK(b.slot->max_late_ns.load() == 700);
  CHECK(b.slot->allocations.load() == 0);
}

TEST_CASE("ThreadRunner: allocations are counted from the loop's start, or not at all") {
  Bench b;
  ThreadRunner r(b.clock, b.pacer, b.start);
  auto before = std::make_unique<int>(1);  // before the loop: not counted
  int n = 0;
  r.loop(*b.slot, {"worker"}, [&] {
    if (++n == 3) r.request_stop();
    before = std::make_unique<int>(n);
    return LoopStep{};
  });
  CHECK(b.slot->allocations.load() == 3);

  ThreadSlot* quiet = b.reg.add("telemetry", false);
  ThreadRunner r2(b.clock, b.pacer, b.start);
  r2.loop(*quiet, {"telemetry", false}, [&] {
    r2.request_stop();
    before = std::make_unique<int>(0);
    return LoopStep{};
  });
  CHECK(quiet->loops.load() == 1);
  CHECK(quiet->allocations.load() == -1);  // "not counted" in thread_health_t
}

TEST_CASE("ThreadRunner: a paced loop waits its period before every step") {
  Bench b;
  ThreadRunner r(b.clock, b.pacer, b.start);
  std::vector<MonoTime> at;
  r.loop(*b.slot, {"worker", true, 20ms}, [&] {
    at.push_back(b.clock.now());
    if (at.size() == 3) r.request_stop();
    return LoopStep{};
  });
  REQUIRE(at.size() == 3);
  CHECK(at[0] == b.start + 20ms);
  CHECK(at[2] == b.start + 60ms);
}

TEST_CASE("ThreadRunner: a stopped runner does not step") {
  Bench b;
  ThreadRunner r(b.clock, b.pacer, b.start);
  r.request_stop();
  int n = 0;
  r.loop(*b.slot, {"worker"}, [&] {
    ++n;
    return LoopStep{};
  });
  CHECK(n == 0);
  CHECK(b.slot->loops.load() == 0);
  CHECK(b.slot->allocations.load() == 0);  // counted from the loop's start, none yet
}

TEST_CASE("ThreadRunner: spawned threads run their body and are joined") {
  ThreadRunner r(SteadyClock::instance(), SteadyPacer::instance(), SteadyClock::instance().now());
  std::atomic<int> ran{0};
  r.spawn("cahsor-test-a-very-long-name", 256 * 1024, [&] { ran.fetch_add(1); });
  r.spawn("cahsor-test-b", 256 * 1024, [&] { ran.fetch_add(1); });
  r.join();
  CHECK(ran.load() == 2);
}

#ifdef CAHSOR_TEST_HOOKS
namespace {
// Stops the runner after a number of waits (the stalled thread only waits).
struct StoppingPacer final : Pacer {
  ManualClock& clock;
  ThreadRunner* runner = nullptr;
  int waits = 0, stop_after = 0;
  explicit StoppingPacer(ManualClock& c) : clock(c) {}
  void sleep_until(MonoTime t) override {
    clock.set(t);
    if (++waits == stop_after) runner->request_stop();
  }
  void sleep_for(Duration d) override { sleep_until(clock.now() + d); }
};
}  // namespace

TEST_CASE("ThreadRunner: the stall hook hangs the named thread without progress until stop") {
  ManualClock clock;
  StoppingPacer pacer(clock);
  HealthRegistry reg;
  ThreadSlot* slot = reg.add("control", true);
  const MonoTime start = clock.now();
  ThreadRunner r(clock, pacer, start, StallHook{"control", 100ms, ""});
  pacer.runner = &r;
  pacer.stop_after = 4;
  int steps = 0;
  const bool hung = r.loop(*slot, {"control"}, [&] {
    clock.advance(40ms);
    ++steps;
    return LoopStep{};
  });
  CHECK(hung);
  CHECK(steps == 3);  // at 40, 80, 120 ms: the third is past 100 ms and stalls
  CHECK(slot->loops.load() == 3);
  CHECK(slot->last_progress_ns.load() == to_ns(start + 120ms));
  CHECK(pacer.waits == 4);  // then it slept 50 ms at a time until stop

  // Another thread's name is not stalled.
  ThreadRunner r2(clock, pacer, start, StallHook{"imu", 0ms, ""});
  int n = 0;
  CHECK_FALSE(r2.loop(*slot, {"control"}, [&] {
    if (++n == 2) r2.request_stop();
    return LoopStep{};
  }));
}

TEST_CASE("ThreadRunner: the stall hook's file trigger stalls once the file exists") {
  const std::string file = "/tmp/cahsor-thread-runner-stall-" + std::to_string(::getpid());
  std::remove(file.c_str());
  ::setenv("CAHSOR_TEST_STALL", ("planner:@" + file).c_str(), 1);
  const StallHook hook = StallHook::from_environment();
  ::unsetenv("CAHSOR_TEST_STALL");
  CHECK(hook.thread == "planner");
  CHECK(hook.when_exists == file);

  ManualClock clock;
  StoppingPacer pacer(clock);
  HealthRegistry reg;
  ThreadSlot* slot = reg.add("planner", false);
  ThreadRunner r(clock, pacer, clock.now(), hook);
  pacer.runner = &r;
  pacer.stop_after = 3;
  int steps = 0;
  const bool hung = r.loop(*slot, {"planner"}, [&] {
    clock.advance(1s);  // time alone never stalls it
    if (++steps == 5) std::ofstream(file) << "stall";
    return LoopStep{};
  });
  std::remove(file.c_str());
  CHECK(hung);
  CHECK(steps == 5);  // the step that made the file is the last
  CHECK(slot->loops.load() == 5);
}
#endif
