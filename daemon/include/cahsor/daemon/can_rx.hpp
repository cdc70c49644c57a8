#pragma once
// The CAN receive thread's body. Every frame from the port goes to telemetry raw, is decoded with
// the bridge's codec and folded into the vehicle feedback topic; 0x241 becomes the human command
// (when RC is the human source) and the operator's fault-clear gesture; a frame only a commander
// sends (0x111, 0x421, 0x441) is a foreign commander. The B7 rolling counts of 0x211 and 0x241
// are checked: a frame whose count repeats or jumps is counted and not folded in, so a receiver
// stuck on its last frame goes stale. step() is one loop iteration: the thread runs it, tests
// drive it with an in-memory port.

#include <cstdint>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/can/rolling_count.hpp"
#include "cahsor/bridge/human/rc_mapping.hpp"
#include "cahsor/daemon/channels.hpp"

namespace cahsor::daemon {

struct CanRxConfig {
  bool rc_is_human = true;
  bridge::human::RcMapping rc;
  // The fault-clear gesture: this switch moved into this position (kNone: no gesture).
  bridge::human::RcSwitch fault_clear_switch = bridge::human::RcSwitch::kNone;
  bridge::hunter::SwitchPos fault_clear_position = bridge::hunter::SwitchPos::kUp;
  std::uint8_t count_max_step = 3;
};

class CanRx {
 public:
  CanRx(const CanRxConfig& cfg, bridge::CanPort& port, Channels& ch);
  // Receives at most one frame (waiting up to `timeout`), then drains the port's bus events.
  void step(Duration timeout);
  const VehicleFeedback& feedback() const { return fb_; }

 private:
  // Each returns whether the feedback topic changed.
  bool on_system(const bridge::hunter::SystemState& m, MonoTime t);
  bool on_rc(const bridge::hunter::RcState& m, MonoTime t);
  bool on_foreign(std::uint32_t id, MonoTime t);
  bool fold(const bridge::hunter::HunterMessage& msg, std::uint32_t id, MonoTime t);
  void fault_clear_gesture(const bridge::hunter::RcState& m, MonoTime t);
  static void count_fault(CountHealth& h, bridge::hunter::CountStep s, std::uint8_t count,
                          MonoTime t);

  CanRxConfig cfg_;
  bridge::CanPort& port_;
  Channels& ch_;
  VehicleFeedback fb_{};
  bridge::human::RcSource rc_;
  bridge::hunter::RollingCount system_count_;
  bridge::hunter::RollingCount rc_count_;
  bool gesture_seen_ = false;
  bridge::hunter::SwitchPos gesture_prev_ = bridge::hunter::SwitchPos::kUp;
  std::int64_t gesture_count_ = 0;
};

// What the port saw, logged once its reader stopped (frames the control thread sends after this
// are not in tx).
void log_can_counters(const bridge::CanPort& port);

}  // namespace cahsor::daemon
