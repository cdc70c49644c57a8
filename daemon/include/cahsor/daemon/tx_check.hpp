#pragma once
// The final transmit check (panda's tx hook): the last code every frame passes on its way to the
// CAN port, independent of how the command was made. It decodes the frame's bytes and re-validates
// them against the limits, the supervisor's state, what the vehicle reports and the frames that
// went out before; it keeps its own record of those (never the envelope's). A refused frame is
// not sent; its reason becomes the supervisor's TX_REFUSED flag on the next tick (a fault: the
// pipeline produced something it must not).
//
// What may go out (default deny):
//  - only 0x111, 0x421 and 0x441 as standard data frames with DLC 8 and their reserved bytes 0;
//  - 0x111: speed and steering inside the limits; steering moving at most the steering rate per
//    frame; in BOOT, WAITING_FOR_SENSORS and READY zero speed only; engaged, a moving command only
//    while the vehicle reports CAN mode, its magnitude rising at most max_accel per frame above
//    the larger of the last frame and the measured speed, falling at most max_decel below the
//    smaller of them; in CONTROLLED_STOP and FAULT the magnitude never rises, the wheel is held and
//    it falls at most stop_decel per frame below the smaller of the last frame and the measured
//    speed;
//  - 0x421: CAN command mode only, in READY, after a zero 0x111, at measured standstill, at most
//    once per enable retry period;
//  - 0x441: the configured code only, in FAULT or CONTROLLED_STOP, after a zero 0x111, at
//    measured standstill, at most once per 100 ms (one 0x211 period: one answer per request).
// The limits allow one count of the frame's resolution (1 mm/s, 1 mrad) either way for rounding.

#include "cahsor/bridge/can/can_frame.hpp"
#include "cahsor/daemon/supervisor.hpp"

namespace cahsor::daemon {

struct TxContext {
  MonoTime now{};
  State state = State::kBoot;  // the supervisor's state after this tick's transitions
  const VehicleFeedback* vehicle = nullptr;
};

class TxCheck {
 public:
  explicit TxCheck(const SupervisorConfig& cfg) : cfg_(cfg) {}
  // Code None: the frame may go out. Otherwise TX_REFUSED with the reason. No state change.
  Reason check(const bridge::CanFrame& f, const TxContext& ctx) const;
  // The frame went out (port accepted it).
  void sent(const bridge::CanFrame& f, MonoTime now);

 private:
  struct Facts;
  Facts facts(const TxContext& ctx) const;
  Reason check_motion(const Command& c, const TxContext& ctx) const;
  Reason check_enable(std::uint8_t mode, const TxContext& ctx) const;
  Reason check_fault_clear(std::uint8_t code, const TxContext& ctx) const;

  SupervisorConfig cfg_;
  bool motion_sent_ = false;
  Command last_{};
  MonoTime last_enable_{};
  MonoTime last_fault_clear_{};
};

}  // namespace cahsor::daemon
