#include "cahsor/daemon/planner_loop.hpp"

#include <cstring>
#include <exception>

#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

PlannerLoop::PlannerLoop(planner::PlannerModule& planner, double rate_hz, const Clock& clock,
                         Pacer& pacer)
    : planner_(planner),
      clock_(clock),
      pacer_(pacer),
      period_(std::chrono::duration_cast<Duration>(std::chrono::duration<double>(1.0 / rate_hz))),
      sched_(clock.now() + period_, period_) {
  const std::vector<int>& cpus = planner.cpus();
  if (cpus.empty()) {
    log_info("planner: not pinned (one CPU)");
    return;
  }
  const int rc = planner::pin_current_thread(cpus[0]);
  if (rc != 0) log_warn("planner: CPU %d affinity refused: %s", cpus[0], std::strerror(rc));
  std::string list;
  for (int c : cpus) {
    if (!list.empty()) list += ',';
    list += std::to_string(c);
  }
  log_info("planner: threads on CPUs %s", list.c_str());
}

PlannerLoop::~PlannerLoop() {
  const planner::NoveltyHistogram& h = planner_.stats().novelty;
  if (h.count() == 0) return;
  log_info(
      "planner: psi_VS novelty of %llu encoded cells: q50 %.3g, q90 %.3g, q95 %.3g, q99 %.3g "
      "(threshold %.3g: %llu novel)",
      static_cast<unsigned long long>(h.count()), static_cast<double>(h.quantile(0.5)),
      static_cast<double>(h.quantile(0.9)), static_cast<double>(h.quantile(0.95)),
      static_cast<double>(h.quantile(0.99)), static_cast<double>(planner_.novelty_threshold()),
      static_cast<unsigned long long>(planner_.stats().cells_novel));
}

LoopStep PlannerLoop::step() {
  pacer_.sleep_until(sched_.next());
  const MonoTime wake = clock_.now();
  LoopStep s;
  s.late_ns = to_ns(wake) - to_ns(sched_.next());
  if (!failed_) {
    try {
      planner_.step();
    } catch (const std::exception& e) {
      // Nothing more is planned: the plan goes stale, the safety core stops the vehicle.
      log_error("planner: %s; planning stopped", e.what());
      failed_ = true;
    }
  }
  sched_.advance(clock_.now());
  s.overruns = sched_.overruns();
  s.progressed = !failed_;
  return s;
}

}  // namespace cahsor::daemon
