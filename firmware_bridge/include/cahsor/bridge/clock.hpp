#pragma once
// Time is injected everywhere (daemon/README.md, "Time and I/O are injected"). Every sample
// carries a MonoTime taken at reception on CLOCK_MONOTONIC; staleness is judged by comparing
// MonoTimes. Production code uses SteadyClock; unit tests drive a ManualClock so that timeouts are
// exact.

#include <atomic>
#include <chrono>
#include <cstdint>

namespace cahsor {

using MonoTime = std::chrono::steady_clock::time_point;  // CLOCK_MONOTONIC on Linux
using Duration = std::chrono::nanoseconds;

class Clock {
 public:
  virtual ~Clock() = default;
  virtual MonoTime now() const = 0;
};

class SteadyClock final : public Clock {
 public:
  MonoTime now() const override { return std::chrono::steady_clock::now(); }
  static const SteadyClock& instance() {
    static const SteadyClock clock;
    return clock;
  }
};

// A clock that only moves when told to. Thread-safe so a test thread can advance it while the
// code under test reads it.
class ManualClock final : public Clock {
 public:
  explicit ManualClock(MonoTime start = MonoTime{std::chrono::seconds{1000}}) : ns_(count(start)) {}
  MonoTime now() const override { return MonoTime{Duration{ns_.load(std::memory_order_acquire)}}; }
  void advance(Duration d) { ns_.fetch_add(d.count(), std::memory_order_acq_rel); }
  void set(MonoTime t) { ns_.store(count(t), std::memory_order_release); }

 private:
  static std::int64_t count(MonoTime t) { return t.time_since_epoch().count(); }
  std::atomic<std::int64_t> ns_;
};

// Nanoseconds since the monotonic epoch, for wire formats and logs.
inline std::int64_t to_ns(MonoTime t) {
  return t.time_since_epoch().count();
}
inline MonoTime from_ns(std::int64_t ns) {
  return MonoTime{Duration{ns}};
}
// MonoTime{} stands for "never received".
inline bool never(MonoTime t) {
  return t == MonoTime{};
}
// A duration in milliseconds, for messages.
inline double to_ms(Duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

}  // namespace cahsor
