#pragma once
// One control period, as the control thread (and the latency benchmark) runs it: read the
// topics, step the supervisor, pass every frame it asks for through the final transmit check
// (tx_check.hpp), write what passes on the CAN port, tell the supervisor what went out, and hand a
// record to telemetry. Real-time safe after construction: no allocation, no lock, no blocking
// call but the CAN send.

#include <cstdint>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/supervisor.hpp"
#include "cahsor/daemon/tx_check.hpp"

namespace cahsor::daemon {

struct ControlCounters {
  std::uint64_t ticks = 0;
  std::uint64_t enable_frames = 0;
  std::uint64_t fault_clear_frames = 0;  // 0x441
  std::uint64_t motion_frames = 0;
  std::uint64_t send_would_block = 0;
  std::uint64_t send_failed = 0;
  std::uint64_t tx_refused = 0;  // frames the final check kept off the bus
  std::uint64_t records_dropped = 0;
  std::uint64_t mailbox_contended = 0;  // topic reads that gave up (last good value kept)
  std::uint64_t first_motion_tick = 0;  // the tick (1-based) that wrote the first 0x111; 0 = none
};

class ControlCore {
 public:
  ControlCore(const SupervisorConfig& cfg, bridge::CanPort& port, Channels& ch);
  // Runs one period at `now`; returns the time the 0x111 was handed to the port (MonoTime{} if
  // none was sent).
  MonoTime tick(MonoTime now, const Clock& clock);
  // The daemon's last frame on the way out: a zero 0x111 with the wheel held, through the final
  // check (silent if the daemon never talked). Returns whether it went out.
  bool send_final_zero(MonoTime now);
  Supervisor& supervisor() { return sup_; }
  // The learned filter among the supervisor's filters, read back after every tick (nullptr: none).
  void set_filter_report(const FilterReport* report) { report_ = report; }
  const ControlCounters& counters() const { return counters_; }

 private:
  SupervisorInputs read_inputs(MonoTime now);
  double camera_moved_m(MonoTime now, MonoTime changed);
  // The final check, then the port. True when the frame went out.
  bool transmit(const bridge::CanFrame& f, MonoTime now, const TxContext& ctx);

  Supervisor sup_;
  TxCheck tx_check_;
  bridge::CanPort& port_;
  Channels& ch_;
  ControlCounters counters_;
  TxHealth tx_;
  Reason refused_now_{};  // this tick's refusal, for telemetry
  // Last good topic values: a read that gives up keeps them.
  HumanCommand human_{};
  VehicleFeedback vehicle_{};
  RepresentationTopic representation_{};  // last good copy of ch.representation
  std::uint64_t representation_version_ = 0;
  const FilterReport* report_ = nullptr;
  MonoTime novelty_high_t_{};  // the last tick the filter reported novelty above its threshold
  // The camera-freeze distance: metres driven since the image last changed (camera_moved_m).
  MonoTime camera_changed_seen_{};
  double moved_m_ = 0.0;
  MonoTime last_tick_{};
  PlanCommand plan_{};
  std::uint64_t tick_ = 0;
  std::uint64_t fault_clear_lcm_seen_ = 0, fault_clear_rc_seen_ = 0;  // request mailbox versions
  TickRecord rec_{};  // reused: a TickRecord is large
};

}  // namespace cahsor::daemon
