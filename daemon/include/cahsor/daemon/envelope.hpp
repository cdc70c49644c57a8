#pragma once
// The classic safety envelope (daemon/README.md "Safety"; panda lateral.h and Autoware
// vehicle_cmd_filter for the shape): absolute speed and steering limits, a speed cap from the
// supervisor, acceleration and jerk limits on the speed, and a steering-rate limit, all per frame
// against the last command sent. A pure function of (limits, last output, input): no I/O, no time
// source, so every boundary is unit-tested.

#include "cahsor/daemon/command_filter.hpp"

namespace cahsor::daemon {

struct EnvelopeLimits {
  double max_speed_fwd_mps = 1.5;
  double max_speed_rev_mps = 0.5;
  double max_steer_rad = 0.38;  // inner-wheel angle (Hunter SE CAN limit ±0.400)
  double max_accel_mps2 = 1.0;  // |v| increasing
  double max_decel_mps2 = 2.0;  // |v| decreasing
  double max_jerk_mps3 = 10.0;  // onset of acceleration; releasing it is never limited
  double max_steer_rate_radps = 1.0;
  double stop_decel_mps2 = 2.5;  // controlled stop
};

class Envelope final : public CommandFilter {
 public:
  explicit Envelope(const EnvelopeLimits& limits) : limits_(limits) {}
  const char* name() const noexcept override { return "envelope"; }
  Command filter(const Command& desired, const FilterContext& ctx,
                 ClampReasons& reasons) noexcept override;
  void reset(const Command& current) noexcept override;

  const EnvelopeLimits& limits() const { return limits_; }
  const Command& last() const { return last_; }
  double last_accel() const { return last_accel_; }

 private:
  EnvelopeLimits limits_;
  Command last_{};
  double last_accel_ = 0.0;
};

}  // namespace cahsor::daemon
