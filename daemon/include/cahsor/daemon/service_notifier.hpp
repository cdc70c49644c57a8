#pragma once
// The supervisor thread's body (not the safety Supervisor, which runs in the control thread):
// stall detection and the systemd notify protocol. Each step(now):
//   - the critical threads without progress for watchdog.stall_timeout -> ch.stalled (the control
//     thread's THREAD_STALL input), each new stall logged once;
//   - every check period (a quarter of WATCHDOG_USEC, 250 ms without a watchdog): WATCHDOG=1 only
//     when every critical thread progressed since the last check (ProgressGate) and none stalls;
//   - READY=1 once the supervisor left BOOT / WAITING_FOR_SENSORS with every critical thread
//     progressing; until then EXTEND_TIMEOUT_USEC= while they progress, so a vehicle that powers
//     on late is waited for but a daemon that hangs at start is still killed;
//   - STATUS= on every supervisor state change.
// watchdog_ok() and pings() go to telemetry (thread_health_t).

#include <atomic>
#include <cstdint>
#include <string>

#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/health.hpp"
#include "cahsor/daemon/sd_notify.hpp"

namespace cahsor::daemon {

struct ServiceNotifierConfig {
  Duration stall_timeout{};
  double control_rate_hz = 50.0;  // for STATUS=
  std::string can_uri;            // for STATUS=
};

class ServiceNotifier {
 public:
  // `start`: the daemon's start (a thread that has not progressed yet counts from there).
  ServiceNotifier(const ServiceNotifierConfig& cfg, SdNotifier& sd, Channels& ch, MonoTime start);
  void step(MonoTime now);
  Duration check_period() const { return check_period_; }
  bool watchdog_ok() const { return watchdog_ok_.load(std::memory_order_relaxed); }
  std::uint64_t pings() const { return pings_.load(std::memory_order_relaxed); }
  bool ready_sent() const { return ready_sent_; }

 private:
  void log_new_stalls(std::uint32_t stalled);
  void check(MonoTime now, std::uint32_t stalled);
  bool announce_start();
  void report_state();

  ServiceNotifierConfig cfg_;
  SdNotifier& sd_;
  Channels& ch_;
  MonoTime start_;
  ProgressGate gate_;
  Duration watchdog_;
  Duration check_period_;
  MonoTime next_check_;
  std::int8_t last_state_ = -1;
  std::uint32_t last_stalled_ = 0;
  bool ready_sent_ = false;
  std::atomic<bool> watchdog_ok_{false};
  std::atomic<std::uint64_t> pings_{0};
};

}  // namespace cahsor::daemon
