#pragma once
// Sensor models over the ground truth, and their wire formats (through the sensors engineer's pure
// encoders): WitMotion 11-byte packets, u-blox NAV-PVT + NMEA GGA/RMC, and a pinhole camera that
// projects the ground texture through the vehicle's real pose. Each model owns a seeded RNG, so
// a seed reproduces every byte.

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/bridge/gps/ubx.hpp"
#include "cahsor/sim/config.hpp"
#include "cahsor/sim/terrain.hpp"
#include "cahsor/sim/world.hpp"

namespace cahsor::sim {

struct ImuReading {
  double t = 0;
  Vec3 accel, gyro;                     // body frame, m/s², rad/s (noisy)
  double roll = 0, pitch = 0, yaw = 0;  // rad (noisy)
  std::array<double, 4> quat{1, 0, 0, 0};
  double temperature_c = 25.0;
};

class ImuModel {
 public:
  ImuModel(const ImuNoise& n, std::uint64_t seed);
  ImuReading sample(const TruthState& s);
  // One sample as the WitMotion stream: 0x51 accel, 0x52 gyro, 0x53 angle, 0x59 quaternion.
  static std::vector<std::uint8_t> encode(const ImuReading& r);

 private:
  ImuNoise n_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> g_{0.0, 1.0};
  Vec3 ab_, gb_;
  double last_t_ = -1;
};

enum class FixState : std::uint8_t { kNone, kAutonomous, kRtkFloat, kRtkFixed };

struct GpsReading {
  double t = 0;  // time of the solution (the message leaves latency_s later)
  FixState fix = FixState::kRtkFixed;
  std::array<double, 3> enu{0, 0, 0};
  double lat_deg = 0, lon_deg = 0, height_m = 0;
  std::array<double, 3> vel_enu{0, 0, 0};
  double h_acc = 0, v_acc = 0;
  int num_sv = 24;
};

class GpsModel {
 public:
  GpsModel(const GpsNoise& n, const CourseParams& course, std::uint64_t seed);
  // Called every physics tick with the truth; returns readings whose *release* time has come.
  std::vector<GpsReading> update(const TruthState& s);
  void force_fix(std::optional<FixState> f) { forced_ = f; }
  const bridge::gps::LocalEnuFrame& frame() const { return frame_; }
  static bridge::gps::ubx::NavPvt to_nav_pvt(const GpsReading& r);
  static std::vector<std::uint8_t> encode(const GpsReading& r, bool nmea);

 private:
  GpsNoise n_;
  bridge::gps::LocalEnuFrame frame_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> g_{0.0, 1.0};
  std::uniform_real_distribution<double> u_{0.0, 1.0};
  FixState fix_ = FixState::kRtkFixed;
  std::optional<FixState> forced_;
  double next_t_ = 0;
  std::deque<GpsReading> pending_;
  std::array<double, 3> walk_{0, 0, 0};  // slowly varying error (multipath)
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> bgr;  // row-major BGR8
};

class Camera {
 public:
  Camera(const CameraParams& p, const Terrain& terrain);
  // Pinhole: each pixel's ray leaves the camera at its true pose (roll and pitch included) and
  // meets the ground plane z = 0; the texture there is the pixel colour. Above the horizon: sky.
  Image render(const TruthState& s, double t) const;
  // Where pixel (u, v)'s ray meets the ground plane; nothing above the horizon.
  std::optional<std::array<double, 2>> ground_point(const TruthState& s, int u, int v) const;
  static std::vector<std::uint8_t> jpeg(const Image& img, int quality);
  const CameraParams& params() const { return p_; }

 private:
  struct Pose {
    double R[3][3];    // world <- body
    double origin[3];  // camera centre, world
    double f, ct, st;  // focal length (px), cos / sin of the down-tilt
  };
  Pose pose(const TruthState& s) const;
  bool hit(const Pose& c, int u, int v, double& gx, double& gy) const;
  CameraParams p_;
  const Terrain& terrain_;
};

// Gregorian UTC of the simulated epoch (2024-05-10 14:30:00 UTC) plus t seconds.
struct UtcStamp {
  int year, month, day, hour, minute;
  double second;
  std::uint32_t itow_ms;
  std::int64_t unix_ns;
};
UtcStamp sim_utc(double t);

}  // namespace cahsor::sim
