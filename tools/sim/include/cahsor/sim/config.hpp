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
constexpr int kTerrainTypes = 5;
const char* terrain_name(TerrainType t);
TerrainType terrain_from_name(const std::string& s, const std::string& where);

// A closed interval of a physical property; lo == hi is a constant.
struct Range {
  double lo = 0, hi = 0;
  double at(double u) const { return lo + (hi - lo) * u; }  // u in 0..1
};

// One terrain type's physics (config/sim/terrain.yaml). Every property is a range: where a point
// lies inside it follows the visible state of the ground there (wetness, density, dust, stones;
// TerrainField and tools/sim/README.md give the mapping per type).
struct TerrainKind {
  TerrainType type = TerrainType::kPavement;
  bool training = true;                    // false: kept out of the training set (unseen terrain)
  Range friction{1.0, 1.0};                // tyre-ground mu of the slip curve
  Range rolling_resistance{0.015, 0.015};  // coefficient x normal force, against rolling
  Range roughness_rms{0, 0};               // micro-roughness RMS height, m
  Range roughness_wavelength{0.5, 0.5};    // corner wavelength of its spectrum, m
  Range contact_timeconst{0.02, 0.02};     // MuJoCo solref time constant: compliance, s
  Range contact_dampratio{1.0, 1.0};       // MuJoCo solref damping ratio
  Range stone_height{0, 0};                // rocks/gravel: stone height, m (0: no stones)
  Range stone_spacing{1, 1};               // rocks/gravel: mean distance between stones, m
};

using Color = std::array<double, 3>;  // RGB 0..1

// Base colours of a season (config/sim/terrain.yaml seasons:): the same physics looks different
// in another season, which is part of what a "new location" changes.
struct Palette {
  Color pavement{0.46, 0.46, 0.47}, dust{0.70, 0.64, 0.52}, grass{0.22, 0.48, 0.16},
      grass_dry{0.55, 0.55, 0.25}, soil{0.36, 0.27, 0.16}, stone{0.58, 0.58, 0.60},
      gravel{0.58, 0.54, 0.48}, mud{0.33, 0.24, 0.15};
  double tint_variation = 0.06;  // per-cell nuisance tint, fraction
};

struct TerrainParams {
  std::array<TerrainKind, kTerrainTypes> kinds;  // indexed by TerrainType
  std::vector<std::pair<std::string, Palette>> seasons;
  const TerrainKind& kind(TerrainType t) const { return kinds[static_cast<std::size_t>(t)]; }
  const Palette& palette(const std::string& season, const std::string& where) const;
};

struct CourseParams {
  double cell_size = 12.0;          // m
  double hfield_resolution = 0.05;  // m between heightfield samples
  std::vector<std::string> rows;    // rows[0] is the southern row (y = 0); chars map to legend
  std::vector<std::pair<char, TerrainType>> legend;
  std::vector<std::array<double, 2>> waypoints;  // loop course, ENU metres
  std::array<double, 3> start{6.0, 6.0, 0.0};    // x, y, yaw
  double origin_lat = 38.8300000;                // deg, ENU origin for GPS
  double origin_lon = -77.3074000;
  double origin_alt = 92.2;  // m above ellipsoid
  double light_min = 0.7;    // sun intensity range over time
  double light_max = 1.15;
  Range sun_elevation_deg{35, 65};  // drawn once per seed
  std::string season = "spring";
  double physics_dt = 0.0005;  // s
  TerrainParams terrain;       // physics per type and season palettes (terrain.yaml)
  // Which world this is: a set of config/sim/worlds.yaml ("" for a course file's fixed layout).
  // The set's name salts every generated field, so the same seed in two sets is two worlds.
  std::string world_set;
  std::uint64_t world_salt = 0;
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
TerrainParams load_terrain(const std::string& path);
// A course file's layout with the terrain physics of terrain_yaml (empty: the shipped one).
CourseParams load_course(const std::string& path, const std::string& terrain_yaml = "");
SensorParams load_sensors(const std::string& path);

// The directory that holds the shipped YAML files (config/sim in the source tree).
std::string default_config_dir();

}  // namespace cahsor::sim
