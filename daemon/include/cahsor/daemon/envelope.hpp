#pragma once
// The classic safety envelope (daemon/README.md "Safety"; panda lateral.h and Autoware
// vehicle_cmd_filter for the shape): absolute speed and steering limits, a speed cap from the
// supervisor, acceleration and jerk limits on the speed, and a steering-rate limit, all per frame
// against the last command that went out. A pure function of (limits, last output, input): no
// I/O, no time source.
//
// filter() only proposes the next command; commit() says it was written to the bus. A frame that
// did not go out (queue full, refused by the final check) leaves the envelope where the vehicle
// last heard it, so the next frame is limited against what the vehicle really received.

#include "cahsor/daemon/command_filter.hpp"

namespace cahsor::daemon {

struct EnvelopeLimits {
  double max_speed_fwd_mps = 1.5;
  double max_speed_rev_mps = 0.5;
  double max_steer_rad = 0.38;  // inner-wheel angle (Hunter SE CAN limit +-0.400)
  double max_accel_mps2 = 1.0;  // |v| increasing
  double max_decel_mps2 = 2.0;  // |v| decreasing
  double max_jerk_mps3 = 10.0;  // onset of acceleration; releasing it is never limited
  double max_steer_rate_radps = 1.0;
  double stop_decel_mps2 = 2.5;  // controlled stop: the ramp's deceleration, exactly
  // A stop ramp restarts from the measured speed when that is closer to zero than the last
  // command by more than this (the vehicle is slower than commanded: never ramp down from a
  // speed it does not have).
  double ramp_resync_mps = 0.2;
};

class Envelope final : public CommandFilter {
 public:
  explicit Envelope(const EnvelopeLimits& limits) : limits_(limits) {}
  const char* name() const noexcept override { return "envelope"; }
  // The admissible command closest to `desired` from the last committed one. ctx.stopping: the
  // target is standstill at stop_decel with the wheel held. A period that is not a positive
  // finite number holds the last command (reason CLAMP_BAD_PERIOD).
  Command filter(const Command& desired, const FilterContext& ctx,
                 ClampReasons& reasons) noexcept override;
  // Continue from `current` (what the vehicle does): speed, steering, zero acceleration.
  void reset(const Command& current) noexcept override;
  // The proposed command was written: it becomes the base of the next frame.
  void commit() noexcept;
  // Before a stop frame: when `measured_mps` is closer to zero than the last command by more
  // than ramp_resync_mps (or on the other side of zero), the ramp continues from it. Never raises
  // the command. Returns true when it moved the base.
  bool resync_stop(double measured_mps) noexcept;

  const EnvelopeLimits& limits() const { return limits_; }
  const Command& last() const { return last_; }
  double last_accel() const { return last_accel_; }

 private:
  EnvelopeLimits limits_;
  Command last_{};
  double last_accel_ = 0.0;
  Command proposed_{};
  double proposed_accel_ = 0.0;
};

}  // namespace cahsor::daemon
