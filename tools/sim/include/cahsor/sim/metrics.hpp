#pragma once
// The paper's three physical quantities, from ground truth sampled at the IMU rate:
//   sliding   = |lateral ground velocity| in the body frame, taken at the rear-axle centre where a
//               rolling (non-sliding) Ackermann vehicle has none;
//   roll      = |angular acceleration about body x|, averaged over the last 0.1 s;
//   bumpiness = |jerk along body z|, averaged over the last 0.1 s.
// Pure: fed samples, no clock.

#include <deque>

#include "cahsor/sim/world.hpp"

namespace cahsor::sim {

struct Metrics {
  double t = 0;
  double sliding = 0;
  double roll = 0;
  double bumpiness = 0;
};

class MetricsTracker {
 public:
  explicit MetricsTracker(double window_s = 0.1) : window_(window_s) {}
  // Feed a sample (call at a fixed rate, e.g. 200 Hz).
  Metrics update(const TruthState& s);
  void reset();

 private:
  double window_;
  bool have_prev_ = false;
  double prev_t_ = 0, prev_gx_ = 0, prev_az_ = 0;
  std::deque<std::pair<double, double>> roll_, bump_;  // (t, value)
  double roll_sum_ = 0, bump_sum_ = 0;
};

}  // namespace cahsor::sim
