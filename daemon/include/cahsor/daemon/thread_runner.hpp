#pragma once
// The one loop every daemon thread runs around its module's step() (daemon/README.md "Threads and
// data flow"): until stop, step the module, then mark progress in the thread's health slot, publish
// its overruns, lateness and allocation count since the loop started, and apply the test-only stall
// hook. The composition root (daemon.cpp) only makes modules and hands their step() to a runner;
// the modules know nothing of threads, health or stop flags, so tests drive them directly.
//
// Time is injected: a Clock to read it and a Pacer to wait on it (SteadyPacer sleeps on
// CLOCK_MONOTONIC; tests use a pacer that advances a ManualClock).
//
// Test-only fault hook, compiled only with CMake CAHSOR_TEST_HOOKS=ON (never in a shipped
// binary): CAHSOR_TEST_STALL=<thread>:<ms> makes that thread stop making progress <ms> after
// start (it keeps sleeping until stop, so the watchdog path is exercised exactly as a hang);
// CAHSOR_TEST_STALL=<thread>:@<file> once <file> exists, so a test stalls it at a point of its
// own script (autonomy engaged, say) instead of at a time a loaded machine may not have reached.

#include <pthread.h>

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/serial/serial_port.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/health.hpp"

namespace cahsor::daemon {

// How a module waits. Also a serial Sleeper, so the serial links wait on the same time source.
class Pacer : public bridge::serial::Sleeper {
 public:
  virtual void sleep_until(MonoTime t) = 0;
};

// CLOCK_MONOTONIC (SteadyClock's time base), absolute deadlines, restarted on EINTR.
class SteadyPacer final : public Pacer {
 public:
  void sleep_until(MonoTime t) override;
  void sleep_for(Duration d) override;
  static SteadyPacer& instance();
};

// CAHSOR_TEST_STALL=<thread>:<ms> or <thread>:@<file>; empty (never armed) in builds without
// CAHSOR_TEST_HOOKS.
struct StallHook {
  std::string thread;
  Duration after{};
  std::string when_exists;  // non-empty: stall once this file exists (after is then unused)
  static StallHook from_environment();
};

// What one step() tells the runner.
struct LoopStep {
  bool progressed = true;      // false: nothing was done (no loop counted, no progress)
  std::uint64_t overruns = 0;  // the module's cumulative overruns, for health
  std::int64_t late_ns = 0;    // how late this iteration woke, for health's worst lateness
};

struct LoopOptions {
  const char* name = "";          // the health slot's name, and the stall hook's
  bool count_allocations = true;  // false for threads that allocate by design (LCM encoding)
  Duration pace{};                // > 0: wait this long before every step
};

class ThreadRunner {
 public:
  // `start`: the daemon's start, from which the stall hook counts.
  ThreadRunner(const Clock& clock, Pacer& pacer, MonoTime start, StallHook stall = {});
  ~ThreadRunner();
  ThreadRunner(const ThreadRunner&) = delete;
  ThreadRunner& operator=(const ThreadRunner&) = delete;

  bool running() const { return running_.load(std::memory_order_relaxed); }
  void request_stop() { running_.store(false); }

  // Runs `step` (LoopStep()) on the calling thread until request_stop(). Returns true when the
  // stall hook hung this thread (it then made no progress until stop).
  template <class Step>
  bool loop(ThreadSlot& slot, const LoopOptions& o, Step&& step) {
    const std::uint64_t base = thread_allocations();
    // Counted from here: zero until the first step says otherwise (-1 = not counted).
    if (o.count_allocations) slot.allocations.store(0, std::memory_order_relaxed);
    while (running()) {
      if (o.pace > Duration::zero()) pacer_.sleep_until(clock_.now() + o.pace);
      const LoopStep s = step();
      if (!s.progressed) continue;
      const MonoTime now = clock_.now();
      slot.late(s.late_ns);
      slot.progress(now);
      slot.overruns.store(s.overruns, std::memory_order_relaxed);
      if (o.count_allocations)
        slot.allocations.store(static_cast<std::int64_t>(thread_allocations() - base),
                               std::memory_order_relaxed);
      if (stall(o.name, now)) return true;
    }
    return false;
  }

  // Starts a named pthread (name cut to 15 characters) with that stack size running `body`;
  // throws std::runtime_error naming the thread when it cannot.
  void spawn(const std::string& name, std::size_t stack, std::function<void()> body);
  // Joins every thread spawn() started (after request_stop()).
  void join();

 private:
  // A thread that should stall now sleeps without progress until stop, and says that it did.
  bool stall(const char* name, MonoTime now);

  struct Thread {
    std::string name;
    std::function<void()> body;
  };
  const Clock& clock_;
  Pacer& pacer_;
  MonoTime start_;
  StallHook stall_;
  std::atomic<bool> running_{true};
  std::vector<pthread_t> threads_;
  std::vector<std::unique_ptr<Thread>> args_;
};

}  // namespace cahsor::daemon
