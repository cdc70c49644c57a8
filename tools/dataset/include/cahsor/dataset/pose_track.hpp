#pragma once
// The vehicle's pose over a whole log, offline (forward Kalman filters and Rauch-Tung-Striebel
// smoothers on a 200 Hz grid), from the recorded sensors only:
//   heading (ENU yaw of the vehicle's x axis, the vehicle heading: where it points) and the gyro
//     bias: integrates the IMU yaw rate (body rates through the IMU's roll and pitch); corrected by
//     the GNSS course over ground of the rear-axle centre, but only when the wheels roll without
//     sliding (wheel speed and GNSS speed agree, the yaw rate is the Ackermann one of the wheel
//     speed and steering of 0x221): there heading of motion and vehicle heading coincide, and
//     nowhere else (a sliding vehicle's motion is not where it points); at standstill the yaw
//     rate is zero (bias update).
//   position and velocity of the rear-axle centre (the vehicle frame's origin) in the local ENU
//     frame: predicted with the accelerometer (specific force turned into the level frame by the
//     IMU's roll and pitch, then by the heading, moved from the IMU to the rear axle), corrected
//     by the GNSS position and velocity moved from the antenna to the rear axle through the
//     heading and the yaw rate, and by the wheel speed along the heading.
//   roll and pitch: the IMU's own attitude, interpolated.
// A GNSS position that jumps farther than the motion allows (the vehicle was carried), and a
// rollover (the IMU tilted past rollover_tilt_rad; whoever puts it back on its wheels moves and
// turns it) start a new segment: filters restart, and nothing (a patch view) is related across
// segments. While rolled over there is no pose.

#include <array>
#include <cstdint>
#include <vector>

#include "cahsor/dataset/recording.hpp"
#include "cahsor/features/footprint.hpp"

namespace cahsor::dataset {

struct PoseOptions {
  double grid_hz = 200.0;
  double wheelbase_m = features::kHunterWheelbaseM;
  double track_m = features::kHunterTrackM;
  std::array<double, 3> gps_antenna_m{0.275, 0.0, 0.0};  // in the vehicle frame
  std::array<double, 3> imu_position_m{0.275, 0.0, 0.0};
  double cog_min_speed_mps = 1.0;  // course over ground below this: too noisy to correct heading
  double cog_max_lateral_accel_mps2 = 0.5;  // above: the tyres slip sideways to turn
  double max_heading_sigma_rad = 0.05;      // a pose with a less certain heading is not valid
  double jump_m = 1.0;               // GNSS jump beyond motion + this (and 5 h_acc): new segment
  double rollover_tilt_rad = 0.785;  // tilted beyond this: rolled over (no pose, new segment)
  // This many course-over-ground updates in a row refused as far off the heading: the heading
  // is wrong (the vehicle was turned by hand), start it afresh.
  int cog_refusals_to_reset = 10;
};

struct Pose {
  double x = 0, y = 0;    // rear-axle centre, local ENU, m
  double yaw = 0;         // vehicle heading, ENU, rad (continuous, not wrapped)
  double vx = 0, vy = 0;  // rear-axle centre velocity, ENU, m/s
  double yaw_rate = 0;    // about the vertical, bias removed, rad/s
  double roll = 0, pitch = 0;
  double yaw_sigma = 1e9;  // smoothed heading standard deviation, rad
  std::int32_t segment = -1;
  bool valid = false;  // inside a segment with a GNSS position and a known heading
  // Velocity in the vehicle's own (yaw-only) frame: forward and left.
  double v_forward() const;
  double v_left() const;
};

struct PoseStats {
  std::size_t grid_points = 0, segments = 0;
  std::size_t cog_updates = 0, cog_rejected_slip = 0, zero_rate_updates = 0;
  std::size_t gps_position_updates = 0, gps_velocity_updates = 0, wheel_updates = 0;
  std::size_t heading_resets = 0;  // heading started afresh after refused updates
  double gyro_bias_radps = 0;      // the smoothed bias at the end of the log
};

class PoseTrack {
 public:
  static PoseTrack estimate(const Recording& rec, const PoseOptions& options);
  // Interpolated (linear; heading as a continuous angle) at time t. Outside the grid: invalid.
  Pose at(double t) const;
  double t0() const { return t0_; }
  double t1() const {
    return t0_ + dt_ * static_cast<double>(grid_.empty() ? 0 : grid_.size() - 1);
  }
  const PoseStats& stats() const { return stats_; }
  // Grid access (tests).
  const std::vector<Pose>& grid() const { return grid_; }
  double dt() const { return dt_; }

 private:
  double t0_ = 0, dt_ = 0.005;
  std::vector<Pose> grid_;
  PoseStats stats_;
};

}  // namespace cahsor::dataset
