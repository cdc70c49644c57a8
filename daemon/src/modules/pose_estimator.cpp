#include "cahsor/daemon/pose_estimator.hpp"

#include <cmath>

namespace cahsor::daemon {

namespace gps = bridge::gps;

double ackermann_yaw_rate(double v_mps, double steer_inner_rad, double wheelbase_m,
                          double track_m) {
  const double t = std::tan(steer_inner_rad);
  if (t == 0.0) return 0.0;
  // v / R with R = L / |tan δ| + W / 2, signed by the steering direction.
  return v_mps * t / (wheelbase_m + 0.5 * track_m * std::abs(t));
}

PoseEstimator::PoseEstimator(const PoseEstimatorConfig& cfg, Channels& ch) : cfg_(cfg), ch_(ch) {}

bool PoseEstimator::fresh(MonoTime t, MonoTime now, Duration timeout) const {
  return t != MonoTime{} && now - t <= timeout && t <= now;
}

// True when the fix gave the course over ground.
bool PoseEstimator::take_gnss(const gps::GnssFix& f, MonoTime now, bool new_fix) {
  if (!f.position_valid || !fresh(f.rx_time, now, cfg_.gps_timeout)) {
    p_.gnss = false;
    return false;
  }
  if (new_fix) {
    const gps::Geodetic g{f.lat_deg, f.lon_deg, f.height_valid ? f.height_ellipsoid_m : 0.0};
    if (!enu_) {
      enu_.emplace(g);  // the origin: the first valid fix
      p_.origin_set = true;
      p_.origin_lat_deg = g.lat_deg;
      p_.origin_lon_deg = g.lon_deg;
      p_.origin_height_m = g.height_m;
    }
    const auto e = enu_->to_enu(g);
    p_.x_m = e[0];
    p_.y_m = e[1];
  }
  p_.gnss = true;
  if (f.vehicle_heading_valid) {  // dual antenna / RELPOSNED: the heading itself
    p_.yaw_rad = gps::yaw_enu_from_heading_ned(f.vehicle_heading_rad);
    heading_aligned_ = true;
  }
  if (!f.velocity_valid) return false;
  ground_enu_ = gps::enu_from_ned(f.vel_ned_mps);
  ground_enu_[2] = 0.0;
  if (std::hypot(ground_enu_[0], ground_enu_[1]) < cfg_.course_min_speed_mps) return false;
  p_.course_rad = std::atan2(ground_enu_[1], ground_enu_[0]);
  return true;
}

// Driving forward and straight, the heading of motion is the vehicle heading: the first such
// course sets it, later ones pull it back from the gyro's drift.
void PoseEstimator::align_heading(double dt) {
  if (!heading_aligned_) {
    p_.yaw_rad = p_.course_rad;
    heading_aligned_ = true;
    return;
  }
  const double err = gps::wrap_pi(p_.course_rad - p_.yaw_rad);
  p_.yaw_rad = gps::wrap_pi(p_.yaw_rad + err * std::min(1.0, cfg_.heading_gain_per_s * dt));
}

void PoseEstimator::step(MonoTime now) {
  const double dt =
      last_ == MonoTime{}
          ? 0.0
          : std::chrono::duration<double>(std::min<Duration>(now - last_, cfg_.max_dt)).count();
  last_ = now;

  VehicleFeedback v;
  const bool wheels = ch_.vehicle.read(v) != 0 && fresh(v.motion_t, now, cfg_.vehicle_timeout);
  const double speed = wheels ? v.linear_velocity_mps : 0.0;
  double yaw_rate =
      wheels ? ackermann_yaw_rate(speed, v.steering_angle_rad, cfg_.wheelbase_m, cfg_.track_m)
             : 0.0;
  const ImuWindow& w = imu_;
  if (ch_.imu_window.read(imu_) != 0 && w.count > 0 && fresh(w.stamp, now, cfg_.imu_timeout)) {
    // The newest sample (the window holds count samples, oldest first).
    yaw_rate = static_cast<double>(w.gyro_rads[w.count - 1][2]);
    p_.roll_rad = static_cast<double>(w.roll_rad);
    p_.pitch_rad = static_cast<double>(w.pitch_rad);
  }
  p_.yaw_rate_rads = yaw_rate;
  p_.yaw_rad = gps::wrap_pi(p_.yaw_rad + yaw_rate * dt);
  // Wheel odometry: along the heading, no side slip observable.
  p_.vx_mps = speed;
  p_.vy_mps = 0.0;
  p_.course_rad = speed < 0 ? gps::wrap_pi(p_.yaw_rad + M_PI) : p_.yaw_rad;

  gps::GnssFix f;
  const std::uint64_t ver = ch_.gps_fix.read(f);
  const bool new_fix = ver != fix_version_;
  fix_version_ = ver;
  bool course = false;
  if (ver != 0) course = take_gnss(f, now, new_fix);
  const bool straight = std::abs(yaw_rate) < cfg_.straight_yaw_rate_rads;
  if (course && straight && speed > cfg_.course_min_speed_mps) align_heading(dt);
  if (course) {
    // The velocity over ground in the body frame: vy is the side slip.
    const auto body = gps::vehicle_velocity(ground_enu_, p_.yaw_rad);
    p_.vx_mps = body[0];
    p_.vy_mps = body[1];
  }
  if (!new_fix || !p_.gnss) {
    // Dead reckoning along the course at the speed over ground.
    const double ground = std::hypot(p_.vx_mps, p_.vy_mps);
    p_.x_m += ground * std::cos(p_.course_rad) * dt;
    p_.y_m += ground * std::sin(p_.course_rad) * dt;
  }
  p_.valid = wheels || p_.gnss;
  p_.stamp = now;
  ++p_.seq;
  ch_.pose.write(p_);
}

}  // namespace cahsor::daemon
