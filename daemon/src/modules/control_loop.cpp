#include "cahsor/daemon/control_loop.hpp"

#include <pthread.h>
#include <sched.h>

#include <cstring>

#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

void apply_realtime(const ControlConfig& c, ThreadSlot& slot) {
  if (c.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(c.cpu), &set);
    const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (rc != 0) log_warn("control: CPU %d affinity refused: %s", c.cpu, std::strerror(rc));
  }
  if (c.realtime_priority <= 0) {
    log_info("control: SCHED_OTHER (control.realtime_priority = 0)");
    return;
  }
  sched_param sp{};
  sp.sched_priority = c.realtime_priority;
  const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
  if (rc == 0) {
    slot.realtime.store(true);
    log_info("control: SCHED_FIFO priority %d", sp.sched_priority);
  } else {
    log_warn(
        "control: SCHED_FIFO priority %d not permitted (%s); running SCHED_OTHER, "
        "deadlines are best effort",
        sp.sched_priority, std::strerror(rc));
  }
}

ControlLoop::ControlLoop(ControlCore& core, double rate_hz, const Clock& clock, Pacer& pacer)
    : core_(core),
      clock_(clock),
      pacer_(pacer),
      period_(std::chrono::duration_cast<Duration>(std::chrono::duration<double>(1.0 / rate_hz))),
      sched_(clock.now() + period_, period_) {}

LoopStep ControlLoop::step() {
  pacer_.sleep_until(sched_.next());
  const MonoTime wake = clock_.now();
  LoopStep s;
  s.late_ns = to_ns(wake) - to_ns(sched_.next());
  core_.tick(wake, clock_);
  sched_.advance(clock_.now());
  s.overruns = sched_.overruns();
  return s;
}

void ControlLoop::finish(bool hung) {
  if (hung)
    log_error("control: hung; no final frame");
  else if (core_.send_final_zero(clock_.now()))
    log_info("control: final zero 0x111 sent");
  else if (core_.supervisor().can_enabled())
    log_error("control: final zero 0x111 not sent (%llu refused, %llu failed)",
              static_cast<unsigned long long>(core_.counters().tx_refused),
              static_cast<unsigned long long>(core_.counters().send_failed));
}

}  // namespace cahsor::daemon
