#pragma once
// The pose estimator, the writer of ch.pose (topics.hpp PoseEstimate) and the owner of the local
// ENU origin (the first valid GNSS fix). Each step(now) fuses what is fresh:
//   - wheel odometry (ch.vehicle): the measured speed, and the yaw rate of the Ackermann geometry
//     from the measured inner-wheel steering angle (ackermann_yaw_rate);
//   - the IMU (ch.imu_window): the gyroscope's z rate of the newest sample replaces the Ackermann
//     yaw rate (it sees sliding, the geometry does not); roll and pitch of the newest attitude;
//   - GNSS (ch.gps_fix): each new valid fix sets the position in the local ENU frame; the
//     receiver's velocity gives the velocity over ground, and with it the heading of motion
//     (course) and the body-frame velocity (vy != 0 while sliding).
// Between fixes the position is dead-reckoned along the course. The vehicle heading (yaw)
// integrates the yaw rate; while the vehicle drives straight above course_min_speed_mps, it is
// pulled towards the GNSS course at heading_gain_per_s (no slip is assumed only then), which is
// what anchors it to ENU. Without GNSS the frame is the start pose (x = y = yaw = 0).
// Pure computation on the Channels: no I/O, no allocation, time passed in.

#include <array>
#include <cstdint>
#include <optional>

#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/daemon/channels.hpp"

namespace cahsor::daemon {

struct PoseEstimatorConfig {
  // Ackermann geometry; defaults: the Hunter SE (config/sim/vehicle_hunter_se.yaml).
  double wheelbase_m = 0.55;
  double track_m = 0.48;
  // An input older than this is not used (wheel odometry, IMU window, GNSS fix).
  Duration vehicle_timeout = std::chrono::milliseconds{100};
  Duration imu_timeout = std::chrono::milliseconds{100};
  Duration gps_timeout = std::chrono::milliseconds{500};
  double course_min_speed_mps = 0.5;  // GNSS course trusted above this ground speed
  double straight_yaw_rate_rads = 0.1;
  double heading_gain_per_s = 0.5;
  Duration max_dt = std::chrono::milliseconds{200};  // a longer step integrates only this much
};

// Yaw rate (rad/s, CCW +) of an Ackermann vehicle at speed v (m/s, + forward) with the inner
// front wheel at steer_inner_rad (+ left): the rear axle's centre turns on radius
// wheelbase / tan|δ| + track / 2.
double ackermann_yaw_rate(double v_mps, double steer_inner_rad, double wheelbase_m, double track_m);

class PoseEstimator {
 public:
  PoseEstimator(const PoseEstimatorConfig& cfg, Channels& ch);
  void step(MonoTime now);
  const PoseEstimate& pose() const { return p_; }
  // The local ENU frame, once a valid fix set its origin.
  const std::optional<bridge::gps::LocalEnuFrame>& frame() const { return enu_; }

 private:
  bool fresh(MonoTime t, MonoTime now, Duration timeout) const;
  bool take_gnss(const bridge::gps::GnssFix& f, MonoTime now, bool new_fix);
  void align_heading(double dt);

  PoseEstimatorConfig cfg_;
  Channels& ch_;
  PoseEstimate p_{};
  std::optional<bridge::gps::LocalEnuFrame> enu_;
  std::uint64_t fix_version_ = 0;
  bool heading_aligned_ = false;
  std::array<double, 3> ground_enu_{};  // the last fix's velocity over ground, ENU
  MonoTime last_{};
  ImuWindow imu_{};  // large: a member, not on the stack
};

}  // namespace cahsor::daemon
