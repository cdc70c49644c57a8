#pragma once
// One control period, as the control thread (and the latency benchmark) runs it: read the
// mailboxes, step the supervisor, write 0x421/0x111 on the CAN port, hand a record to telemetry.
// Real-time safe after construction: no allocation, no lock, no blocking call but the CAN send.

#include <cstdint>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/supervisor.hpp"

namespace cahsor::daemon {

struct ControlCounters {
  std::uint64_t ticks = 0;
  std::uint64_t enable_frames = 0;
  std::uint64_t fault_clear_frames = 0;  // 0x441
  std::uint64_t motion_frames = 0;
  std::uint64_t send_would_block = 0;
  std::uint64_t send_failed = 0;
  std::uint64_t records_dropped = 0;
  std::uint64_t first_motion_tick = 0;  // the tick (1-based) that wrote the first 0x111; 0 = none
};

class ControlCore {
 public:
  ControlCore(const SupervisorConfig& cfg, bridge::CanPort& port, Channels& ch);
  // Runs one period at `now`; returns the time the 0x111 was handed to the port (MonoTime{} if
  // none was sent).
  MonoTime tick(MonoTime now, const Clock& clock);
  Supervisor& supervisor() { return sup_; }
  const ControlCounters& counters() const { return counters_; }

 private:
  bridge::SendResult send(const bridge::CanFrame& f, MonoTime t);

  Supervisor sup_;
  bridge::CanPort& port_;
  Channels& ch_;
  ControlCounters counters_;
  bool tx_down_ = false;
  std::uint64_t tick_ = 0;
  std::uint64_t fault_clear_lcm_seen_ = 0, fault_clear_rc_seen_ = 0;  // request mailbox versions
  TickRecord rec_{};  // reused: a TickRecord is large
};

}  // namespace cahsor::daemon
