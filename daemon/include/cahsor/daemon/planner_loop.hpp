#pragma once
// The planner thread's body (autonomous mode): PlannerModule::step() (planner/planner_module.hpp)
// at absolute deadlines of planner.rate_hz (PeriodicSchedule: an overrun skips to the next period
// boundary and is counted), on the planner's own CPU (planner.cpus, else away from control.cpu),
// its QueryPool workers on theirs. step() waits for the next deadline on the pacer and reports
// how late it woke. A model error thrown inside a cycle ends planning (logged once): the plan
// then goes stale and the safety core stops an autonomous vehicle; the control thread never
// waits for any of this. At the end (destructor) it logs the ψVS novelty quantiles of the cells
// the planner judged, when it judged any (planner.novel_speed_mps).

#include <cstdint>

#include "cahsor/daemon/planner/planner_module.hpp"
#include "cahsor/daemon/schedule.hpp"
#include "cahsor/daemon/thread_runner.hpp"

namespace cahsor::daemon {

class PlannerLoop {
 public:
  // Pins the calling thread (the planner thread) to planner.cpus()[0]; a refusal is logged.
  PlannerLoop(planner::PlannerModule& planner, double rate_hz, const Clock& clock, Pacer& pacer);
  ~PlannerLoop();
  PlannerLoop(const PlannerLoop&) = delete;
  PlannerLoop& operator=(const PlannerLoop&) = delete;
  LoopStep step();
  bool failed() const { return failed_; }

 private:
  planner::PlannerModule& planner_;
  const Clock& clock_;
  Pacer& pacer_;
  Duration period_;
  PeriodicSchedule sched_;
  bool failed_ = false;
};

}  // namespace cahsor::daemon
