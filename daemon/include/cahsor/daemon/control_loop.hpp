#pragma once
// The control thread's body: ControlCore::tick (control_core.hpp) at absolute deadlines of
// control.rate_hz (PeriodicSchedule: an overrun skips to the next period boundary and is counted).
// step() waits for the next deadline on the pacer, ticks at the wake-up time and reports how late
// it woke. finish() is the last frame on the way out. apply_realtime() is the thread's set-up
// (CPU affinity, SCHED_FIFO), called on the control thread itself.

#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/control_core.hpp"
#include "cahsor/daemon/health.hpp"
#include "cahsor/daemon/schedule.hpp"
#include "cahsor/daemon/thread_runner.hpp"

namespace cahsor::daemon {

// Pins the calling thread to control.cpu (>= 0) and raises it to SCHED_FIFO at
// control.realtime_priority (> 0); a refusal is logged and the loop runs best effort. Sets
// slot.realtime when SCHED_FIFO was granted.
void apply_realtime(const ControlConfig& c, ThreadSlot& slot);

class ControlLoop {
 public:
  ControlLoop(ControlCore& core, double rate_hz, const Clock& clock, Pacer& pacer);
  LoopStep step();
  // The daemon's last frame: a zero 0x111 with the wheel held (after the controlled stop main
  // waited for), unless the thread hung (then nothing more goes out). Logged either way.
  void finish(bool hung);

 private:
  ControlCore& core_;
  const Clock& clock_;
  Pacer& pacer_;
  Duration period_;
  PeriodicSchedule sched_;
};

}  // namespace cahsor::daemon
