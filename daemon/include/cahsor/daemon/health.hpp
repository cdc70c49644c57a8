#pragma once
// Per-thread liveness and load figures, written by each thread (relaxed atomics, no locks) and
// read by the supervisor thread (stall detection, systemd watchdog gate) and the telemetry thread.
// Slots are registered before the threads start; nothing allocates afterwards.

#include <array>
#include <atomic>
#include <cstdint>
#include <string_view>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::daemon {

struct ThreadSlot {
  std::array<char, 24> name{};
  bool critical = false;  // gates the systemd watchdog and raises THREAD_STALL when it stops
  bool started = true;    // false: registered so health reports it, but configured off
  std::atomic<bool> realtime{false};
  std::atomic<std::uint64_t> loops{0};
  std::atomic<std::uint64_t> overruns{0};
  std::atomic<std::int64_t> max_late_ns{0};  // worst wake-up lateness since the last report
  std::atomic<std::int64_t> last_progress_ns{0};
  std::atomic<std::int64_t> allocations{-1};  // since start-up; -1 = not counted yet

  // The owning thread, once per loop iteration.
  void progress(MonoTime now) {
    loops.store(loops.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    last_progress_ns.store(to_ns(now), std::memory_order_release);
  }
  void late(std::int64_t ns) {
    if (ns > max_late_ns.load(std::memory_order_relaxed))
      max_late_ns.store(ns, std::memory_order_relaxed);
  }
  std::string_view view() const { return {name.data()}; }
};

class HealthRegistry {
 public:
  static constexpr std::size_t kMaxThreads = 24;  // the daemon's 13 at most + 7 pool workers
  // Start-up only (before the threads run). Returns nullptr when full. A slot added with
  // started = false is reported (health says it is off) but never watched for progress.
  ThreadSlot* add(std::string_view name, bool critical, bool started = true);
  std::size_t size() const { return size_; }
  ThreadSlot& operator[](std::size_t i) { return slots_[i]; }
  const ThreadSlot& operator[](std::size_t i) const { return slots_[i]; }
  // Bit i set: slot i is critical and has made no progress for longer than `timeout` (a thread
  // that has not started its loop yet counts from `since`).
  std::uint32_t stalled(MonoTime now, Duration timeout, MonoTime since) const;

 private:
  std::array<ThreadSlot, kMaxThreads> slots_{};
  std::size_t size_ = 0;
};

// The systemd watchdog gate: WATCHDOG=1 may be sent only when every critical thread advanced its
// loop counter since the previous check (sd_watchdog_enabled(3): a ping must mean the service is
// healthy, not just that one thread runs). Pure; the supervisor thread owns it.
class ProgressGate {
 public:
  explicit ProgressGate(const HealthRegistry& reg) : reg_(reg) {}
  // Compares with the previous call; true when every critical thread progressed in between.
  // The first call only takes the snapshot and returns false.
  bool check();
  // Names of the critical threads that did not progress at the last check (for STATUS=).
  std::uint32_t stuck_mask() const { return stuck_; }

 private:
  const HealthRegistry& reg_;
  std::array<std::uint64_t, HealthRegistry::kMaxThreads> last_{};
  bool primed_ = false;
  std::uint32_t stuck_ = 0;
};

}  // namespace cahsor::daemon
