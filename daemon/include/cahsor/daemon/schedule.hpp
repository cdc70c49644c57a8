#pragma once
// Fixed-rate schedule with absolute deadlines (clock_nanosleep TIMER_ABSTIME in the thread that
// uses it). On an overrun the deadline jumps ahead to the next period boundary in the future and
// the missed periods are counted, instead of running catch-up cycles (as ros2_control's
// controller_manager loop does):
// a late 0x111 is better than a burst of stale ones.

#include <cstdint>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::daemon {

class PeriodicSchedule {
 public:
  PeriodicSchedule(MonoTime first_deadline, Duration period)
      : next_(first_deadline), period_(period) {}
  MonoTime next() const { return next_; }
  Duration period() const { return period_; }
  std::uint64_t overruns() const { return overruns_; }
  // Call after the cycle's work, with the current time. Returns the number of periods missed
  // (0 when the cycle finished before the next deadline).
  std::uint64_t advance(MonoTime now) {
    next_ += period_;
    if (now < next_) return 0;
    const auto missed = static_cast<std::uint64_t>((now - next_) / period_) + 1;
    next_ += period_ * static_cast<std::int64_t>(missed);
    overruns_ += missed;
    return missed;
  }

 private:
  MonoTime next_;
  Duration period_;
  std::uint64_t overruns_ = 0;
};

}  // namespace cahsor::daemon
