#include "cahsor/bridge/imu/imu_sample.hpp"

#include <cmath>
#include <numbers>

namespace cahsor::bridge::imu {

Eigen::Quaterniond quaternion_from_rpy(double roll, double pitch, double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

void rpy_from_quaternion(const Eigen::Quaterniond& q_in, double& roll, double& pitch, double& yaw) {
  const Eigen::Quaterniond q = q_in.normalized();
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  roll = std::atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
  const double sp = 2.0 * (w * y - z * x);
  pitch = std::abs(sp) >= 1.0 ? std::copysign(std::numbers::pi / 2.0, sp) : std::asin(sp);
  yaw = std::atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
}

Mounting::Mounting(const MountingConfig& c) {
  q_vs_ = quaternion_from_rpy(c.roll_rad, c.pitch_rad, c.yaw_rad);
  r_vs_ = q_vs_.toRotationMatrix();
}

ImuSample Mounting::to_vehicle(const ImuSample& s) const {
  ImuSample v = s;
  Eigen::Vector3d a = r_vs_ * eigen(s.accel_mps2);
  Eigen::Vector3d w = r_vs_ * eigen(s.gyro_rads);
  v.accel_mps2 = {a.x(), a.y(), a.z()};
  v.gyro_rads = {w.x(), w.y(), w.z()};
  if (s.present & (field::kAttitude | field::kQuaternion)) {
    Eigen::Quaterniond q_wv = (quaternion(s) * q_vs_.conjugate()).normalized();
    if (q_wv.w() < 0) q_wv.coeffs() = -q_wv.coeffs();
    v.quat_wxyz = {q_wv.w(), q_wv.x(), q_wv.y(), q_wv.z()};
    rpy_from_quaternion(q_wv, v.roll_rad, v.pitch_rad, v.yaw_rad);
  }
  return v;
}

ImuAssembler::ImuAssembler(SampleListener& out, AssemblerConfig config)
    : out_(&out), config_(config), last_type_(config.last_type) {}

void ImuAssembler::reset() {
  seen_types_ = 0;
  prev_type_ = 0;
  cur_ = {};
}

void ImuAssembler::on_skip(const witmotion::Skip& s) {
  skipped_bytes_ += s.length;
}

void ImuAssembler::emit() {
  if (seen_types_ == 0) return;
  const bool has_att = cur_.present & field::kAttitude;
  const bool has_q = cur_.present & field::kQuaternion;
  if (has_att && !has_q) {
    Eigen::Quaterniond q = quaternion_from_rpy(cur_.roll_rad, cur_.pitch_rad, cur_.yaw_rad);
    cur_.quat_wxyz = {q.w(), q.x(), q.y(), q.z()};
  } else if (has_q && !has_att) {
    rpy_from_quaternion(quaternion(cur_), cur_.roll_rad, cur_.pitch_rad, cur_.yaw_rad);
  }
  cur_.seq = ++seq_;
  out_->on_sample(cur_);
  seen_types_ = 0;
  cur_ = {};
}

void ImuAssembler::on_packet(const witmotion::Packet& p) {
  namespace wt = witmotion::type;
  const std::uint32_t bit = 1u << (p.type - wt::kFirst);
  if (seen_types_ & bit) {
    // A type repeats: the previous period is over (its last packet was prev_type_).
    if (last_type_ == 0) last_type_ = prev_type_;
    emit();
  }
  if (seen_types_ == 0) {
    cur_ = {};
    cur_.rx_time = p.rx_time;
  }
  seen_types_ |= bit;
  prev_type_ = p.type;
  switch (p.type) {
    case wt::kAccel: {
      auto a = witmotion::decode_accel_mps2(p, config_.scale);
      cur_.accel_mps2 = {a.x, a.y, a.z};
      cur_.temperature_c = witmotion::decode_temperature_c(p);
      cur_.present |= field::kAccel | field::kTemperature;
      break;
    }
    case wt::kGyro: {
      auto w = witmotion::decode_gyro_rads(p, config_.scale);
      cur_.gyro_rads = {w.x, w.y, w.z};
      cur_.present |= field::kGyro;
      break;
    }
    case wt::kAngle: {
      auto r = witmotion::decode_angle_rad(p);
      cur_.roll_rad = r.x;
      cur_.pitch_rad = r.y;
      cur_.yaw_rad = r.z;
      cur_.present |= field::kAttitude;
      break;
    }
    case wt::kMag:
      cur_.mag_raw = witmotion::decode_mag_raw(p);
      if (!(cur_.present & field::kTemperature)) {
        cur_.temperature_c = witmotion::decode_temperature_c(p);
        cur_.present |= field::kTemperature;
      }
      cur_.present |= field::kMag;
      break;
    case wt::kQuaternion: {
      auto q = witmotion::decode_quaternion_wxyz(p);
      double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
      if (n > 0.5) {  // an all-zero quaternion carries no attitude
        cur_.quat_wxyz = {q[0] / n, q[1] / n, q[2] / n, q[3] / n};
        cur_.present |= field::kQuaternion;
      }
      break;
    }
    case wt::kTime:
      cur_.device_time = witmotion::decode_time(p);
      cur_.present |= field::kDeviceTime;
      break;
    default:
      break;  // pressure, GPS, port status: grouped but not decoded
  }
  if (last_type_ != 0 && p.type == last_type_) emit();
}

void ImuAssembler::flush() {
  emit();
}

}  // namespace cahsor::bridge::imu
