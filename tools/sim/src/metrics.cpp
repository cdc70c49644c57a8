#include "cahsor/sim/metrics.hpp"

#include <cmath>

namespace cahsor::sim {

void MetricsTracker::reset() {
  have_prev_ = false;
  roll_.clear();
  bump_.clear();
  roll_sum_ = bump_sum_ = 0;
}

Metrics MetricsTracker::update(const TruthState& s) {
  Metrics m;
  m.t = s.t;
  m.sliding = std::abs(s.rear_axle_vel_body.y);
  if (have_prev_ && s.t > prev_t_) {
    const double dt = s.t - prev_t_;
    const double ang_acc = std::abs(s.gyro.x - prev_gx_) / dt;
    const double jerk = std::abs(s.accel.z - prev_az_) / dt;
    roll_.emplace_back(s.t, ang_acc);
    bump_.emplace_back(s.t, jerk);
    roll_sum_ += ang_acc;
    bump_sum_ += jerk;
    while (!roll_.empty() && roll_.front().first <= s.t - window_) {
      roll_sum_ -= roll_.front().second;
      roll_.pop_front();
    }
    while (!bump_.empty() && bump_.front().first <= s.t - window_) {
      bump_sum_ -= bump_.front().second;
      bump_.pop_front();
    }
  }
  have_prev_ = true;
  prev_t_ = s.t;
  prev_gx_ = s.gyro.x;
  prev_az_ = s.accel.z;
  m.roll = roll_.empty() ? 0.0 : roll_sum_ / static_cast<double>(roll_.size());
  m.bumpiness = bump_.empty() ? 0.0 : bump_sum_ / static_cast<double>(bump_.size());
  return m;
}

}  // namespace cahsor::sim
