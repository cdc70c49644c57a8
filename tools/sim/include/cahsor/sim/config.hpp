#pragma once
// Parameters of the simulated world, loaded from YAML (config/sim/*.yaml). Every loader error
// names the file and the key that was wrong (ConfigError).

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace cahsor::sim {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Hunter SE figures (config/sim/vehicle_hunter_se.yaml says where each comes from). Positions are
// in the chassis frame: x forward, y left, z up, origin at the middle of the wheelbase on the
// ground.
struct VehicleParams {
  double mass = 42.0;       // kerb weight, kg
  double wheel_mass = 1.5;  // per wheel incl. hub, kg (part of mass)
  double length = 0.82;     // body, m
  double width = 0.64;      // overall, incl. wheels, m
  double height = 0.31;     // overall, m
  double ground_clearance = 0.12;
  double com_height = 0.20;  // centre of mass above ground, m
  double com_x = 0.0;        // ahead of the wheelbase middle, m
  double wheelbase = 0.55;
  double track = 0.48;
  double wheel_radius = 0.13;
  double max_speed = 4.8;          // m/s (CAN range ±4800 mm/s)
  double max_accel = 3.0;          // speed set-point ramp, m/s²
  double max_decel = 4.0;          // m/s²
  double max_steer_inner = 0.40;   // inner-wheel angle limit, rad (CAN ±400 mrad)
  double steer_rate = 1.5;         // rad/s, steering motor slew
  double wheel_torque_max = 25.0;  // per rear wheel, N·m
  double drive_kv = 6.0;           // wheel speed loop gain, N·m/(rad/s)
  double steer_kp = 100.0;         // steering servo, N·m/rad
  double steer_kd = 1.0;           // N·m·s/rad
  double susp_stiffness = 6000.0;  // N/m per wheel
  double susp_damping = 160.0;     // N·s/m per wheel
  double susp_travel = 0.04;       // ± m
  // Tyre force model (World::step): the wheel-ground contact is frictionless in MuJoCo and the
  // tyre force is -mu N s / sqrt(|s|^2 + v0^2) for slip velocity s, mu from the terrain under the
  // wheel, v0 = max(tyre_slip_min, tyre_slip_ratio |v|): a saturating slip curve.
  double tyre_slip_min = 0.2;           // m/s
  double tyre_slip_ratio = 0.05;        // fraction of the wheel's speed at which grip saturates
  double gear_ratio = 4.0;              // motor : wheel (1:4)
  double motor_torque_constant = 0.12;  // N·m/A at the motor shaft (for 0x251 currents)
  double battery_capacity_ah = 30.0;
  double battery_full_v = 26.8;
  double battery_internal_ohm = 0.05;
};

enum class TerrainType : std::uint8_t { kPavement, kGrass, kRocks, kGravel, kMud };
const char* terrain_name(TerrainType t);
TerrainType terrain_from_name(const std::string& s, const std::string& where);

struct TerrainKind {
  TerrainType type = TerrainType::kPavement;
  double friction = 1.0;              // sliding friction (MuJoCo takes the max with the tyre's)
  double roughness = 0.0;             // fine height noise amplitude, m (heightfield terrains)
  double rock_height = 0.0;           // rock bump height max, m
  double rock_density = 0.0;          // rocks per m²
  double rock_radius = 0.2;           // mean rock radius, m
  double solref_timeconst = 0.02;     // contact softness (mud sinks)
  double rolling_resistance = 0.015;  // coefficient × normal force, against rolling
  bool training = true;               // false: kept out of the training set (unseen terrain)
  std::array<double, 3> color{0.5, 0.5, 0.5};  // base colour, RGB 0..1
  double color_variation = 0.1;                // per-cell tint spread
  double texture_density = 0.5;  // 0..1 (grass blades, gravel stones, pavement cracks)
};

struct CourseParams {
  double cell_size = 12.0;          // m
  double hfield_resolution = 0.05;  // m between heightfield samples
  std::vector<std::string> rows;    // rows[0] is the southern row (y = 0); chars map to legend
  std::vector<std::pair<char, TerrainKind>> legend;
  std::vector<std::array<double, 2>> waypoints;  // loop course, ENU metres
  std::array<double, 3> start{6.0, 6.0, 0.0};    // x, y, yaw
  double origin_lat = 38.8300000;                // deg, ENU origin for GPS
  double origin_lon = -77.3074000;
  double origin_alt = 92.2;  // m above ellipsoid
  double light_min = 0.7;    // sun intensity range over cells / time
  double light_max = 1.15;
  double physics_dt = 0.0005;  // s
};

struct ImuNoise {
  double accel_noise = 0.02;        // m/s² per sample (white, 200 Hz)
  double gyro_noise = 0.003;        // rad/s per sample
  double accel_bias = 0.05;         // m/s², constant turn-on bias σ
  double gyro_bias = 0.002;         // rad/s
  double accel_bias_walk = 0.0005;  // m/s²/√s
  double gyro_bias_walk = 0.0001;   // rad/s/√s
  double angle_noise_deg = 0.05;
  double rate_hz = 200.0;
};

struct GpsNoise {
  double rate_hz = 10.0;
  double latency_s = 0.05;
  double rtk_fixed_sigma = 0.015;  // m horizontal
  double rtk_float_sigma = 0.25;
  double autonomous_sigma = 1.5;
  double vel_sigma = 0.03;        // m/s
  double fix_change_rate = 0.01;  // per second: chance to drop from fixed to float
  double float_recover_s = 8.0;   // mean time back to fixed
  bool nmea = true;               // also emit GGA/RMC
};

struct CameraParams {
  int width = 160;
  int height = 120;
  double hfov_deg = 90.0;
  double rate_hz = 10.0;
  std::array<double, 3> mount{0.35, 0.0, 0.45};  // chassis frame, m
  double pitch_deg = 30.0;                       // downward tilt
  int jpeg_quality = 80;
};

struct SensorParams {
  ImuNoise imu;
  GpsNoise gps;
  CameraParams camera;
};

struct SimConfig {
  VehicleParams vehicle;
  CourseParams course;
  SensorParams sensors;
  std::uint64_t seed = 1;
};

// Each loader reads one YAML file; a missing key keeps the default, a key of the wrong type or an
// unknown key throws ConfigError naming the file and key.
VehicleParams load_vehicle(const std::string& path);
CourseParams load_course(const std::string& path);
SensorParams load_sensors(const std::string& path);

// The directory that holds the shipped YAML files (config/sim in the source tree).
std::string default_config_dir();

}  // namespace cahsor::sim
