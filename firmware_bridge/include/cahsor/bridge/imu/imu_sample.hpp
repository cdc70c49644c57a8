#pragma once
// One IMU sample per output period, grouped from the WitMotion packets of that period, and the
// fixed mounting rotation that expresses it in the vehicle frame (x forward, y left, z up).
//
// ImuSample is trivially copyable (plain arrays, no Eigen members) so it can sit in a seqlock
// mailbox or an SPSC ring; eigen() helpers below give Eigen views when math is needed.

#include <array>
#include <cstdint>
#include <type_traits>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"

namespace cahsor::bridge::imu {

// Bits of ImuSample::present.
namespace field {
inline constexpr std::uint32_t kAccel = 1u << 0;
inline constexpr std::uint32_t kGyro = 1u << 1;
inline constexpr std::uint32_t kAttitude = 1u << 2;  // roll/pitch/yaw
inline constexpr std::uint32_t kQuaternion = 1u << 3;
inline constexpr std::uint32_t kMag = 1u << 4;
inline constexpr std::uint32_t kTemperature = 1u << 5;
inline constexpr std::uint32_t kDeviceTime = 1u << 6;
}  // namespace field

struct ImuSample {
  MonoTime rx_time{};                  // reception time of the first packet of this period
  std::uint64_t seq = 0;               // counts samples emitted by one assembler
  std::uint32_t present = 0;           // field:: bits actually received this period
  std::array<double, 3> accel_mps2{};  // specific force (at rest: +9.81 on the up axis)
  std::array<double, 3> gyro_rads{};
  // Attitude of the frame the sample is expressed in relative to the IMU's level/yaw reference:
  // Z-Y-X Euler angles (R = Rz(yaw) Ry(pitch) Rx(roll)) and the same as a quaternion.
  double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
  std::array<double, 4> quat_wxyz{1, 0, 0, 0};  // from 0x59 if present, else from roll/pitch/yaw
  std::array<std::int16_t, 3> mag_raw{};        // raw LSB, sensor axes (not rotated)
  double temperature_c = 0;
  witmotion::DeviceTime device_time{};
};
static_assert(std::is_trivially_copyable_v<ImuSample>);

inline Eigen::Map<const Eigen::Vector3d> eigen(const std::array<double, 3>& a) {
  return Eigen::Map<const Eigen::Vector3d>(a.data());
}
inline Eigen::Quaterniond quaternion(const ImuSample& s) {
  return Eigen::Quaterniond(s.quat_wxyz[0], s.quat_wxyz[1], s.quat_wxyz[2], s.quat_wxyz[3]);
}
Eigen::Quaterniond quaternion_from_rpy(double roll, double pitch, double yaw);
void rpy_from_quaternion(const Eigen::Quaterniond& q, double& roll, double& pitch, double& yaw);

// The IMU's orientation on the vehicle: R_vs maps a vector in sensor axes to vehicle axes.
// Given as Z-Y-X Euler angles of the sensor frame relative to the vehicle frame.
struct MountingConfig {
  double roll_rad = 0, pitch_rad = 0, yaw_rad = 0;
};

class Mounting {
 public:
  Mounting() = default;
  explicit Mounting(const MountingConfig& c);
  // accel/gyro: v_v = R_vs v_s. Attitude: R_wv = R_ws R_vs^T (the world frame of the sensor's
  // attitude is kept). mag_raw stays in sensor axes (raw integers).
  ImuSample to_vehicle(const ImuSample& sensor_frame) const;
  const Eigen::Matrix3d& r_vs() const { return r_vs_; }

 private:
  Eigen::Matrix3d r_vs_ = Eigen::Matrix3d::Identity();
  Eigen::Quaterniond q_vs_ = Eigen::Quaterniond::Identity();
};

// Groups packets into one sample per output period. A period ends on the configured last packet
// type, or (when not configured) on the type learned as the one that precedes the first repeated
// type; a repeated type also ends a period early (a lost packet never merges two periods).
struct AssemblerConfig {
  witmotion::Scale scale{};
  std::uint8_t last_type = 0;  // 0 = learn it from the stream
};

class SampleListener {
 public:
  virtual ~SampleListener() = default;
  virtual void on_sample(const ImuSample& s) = 0;
};

class ImuAssembler final : public witmotion::PacketListener {
 public:
  explicit ImuAssembler(SampleListener& out, AssemblerConfig config = {});
  void on_packet(const witmotion::Packet& p) override;
  void on_skip(const witmotion::Skip& s) override;
  void flush();  // emit the period in progress, if any (end of a file)
  void reset();  // drop the period in progress (after a reconnect)
  std::uint8_t last_type() const { return last_type_; }
  std::uint64_t skipped_bytes() const { return skipped_bytes_; }

 private:
  void emit();

  SampleListener* out_;
  AssemblerConfig config_;
  std::uint8_t last_type_ = 0;
  std::uint32_t seen_types_ = 0;  // bit (type - 0x50) of the current period
  std::uint8_t prev_type_ = 0;
  ImuSample cur_{};
  std::uint64_t seq_ = 0;
  std::uint64_t skipped_bytes_ = 0;
};

}  // namespace cahsor::bridge::imu
