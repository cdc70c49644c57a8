#pragma once
// cahsord's configuration: one YAML file (config/vehicle.yaml, sim.yaml, bench.yaml), validated
// at start against exactly what the code reads. An unknown key, a missing required key, a wrong
// type or an out-of-range value throws ConfigError whose message names the file, line, column and
// the dotted key, e.g.
//   config/vehicle.yaml:31:3: limits.max_speed_fwd_mps: 9 is out of range [0, 4.8]
// Command-line overrides (`--set limits.max_speed_fwd_mps=1.0`, and shorthands like --can) are
// applied to the YAML tree before validation, so they are checked the same way.

#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cahsor/bridge/human/rc_mapping.hpp"
#include "cahsor/daemon/inputs.hpp"
#include "cahsor/daemon/supervisor.hpp"

namespace cahsor::daemon {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ControlConfig {
  double rate_hz = 50.0;       // 10..200: a period well inside the vehicle's 500 ms timeout
  int realtime_priority = 80;  // SCHED_FIFO priority of the control thread; 0 = do not ask
  bool lock_memory = true;     // mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;                // pin the control thread to this CPU; -1 = no pinning
  // SIGTERM/SIGINT: the controlled stop to measured standstill may take this long; then a zero
  // 0x111 goes out and the daemon exits.
  Duration shutdown_timeout{std::chrono::seconds{3}};
};

struct HumanConfig {
  HumanSource source = HumanSource::kRc;
  std::string gamepad_device = "/dev/input/js0";
  // The gamepad reports on change; its source republishes the held state at this period so a
  // still stick with the deadman held stays fresh.
  Duration gamepad_republish{std::chrono::milliseconds{20}};
  std::string lcm_channel = "CAHSOR_TELEOP";
  double lcm_max_speed_mps = 1.5;
  bridge::human::RcMapping rc;      // rc.autonomy_*: from autonomy.rc_switch / rc_position
  int gamepad_autonomy_button = 5;  // autonomy.gamepad_button; -1: none (autonomy off)
};

// Operator messages on LCM (teleop, fault clear) are authenticated: HMAC-SHA256 with the key in
// this file (32 random bytes, readable by its owner only; `cahsor-auth keygen` writes one).
struct AuthConfig {
  std::string key_file;  // "" = no key: LCM teleop and LCM fault clear cannot be enabled
};

struct SerialSensorConfig {
  bool enabled = true;
  std::string device;
  int baud = 115200;
};

// How the IMU is mounted: roll/pitch/yaw (rad) of the sensor axes in the vehicle frame
// (x forward, y left, z up). Samples are rotated into the vehicle frame before anyone sees them.
struct ImuMountingConfig {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

// The camera's pinhole calibration and mounting (camera.calibration). The pose is given the way
// it is measured on the vehicle: the optical centre in the vehicle frame (x forward, y left, z up,
// origin on the ground under the rear axle centre) and the downward tilt of the optical axis.
struct CameraCalibrationConfig {
  int width = 0, height = 0;  // the image size the intrinsics belong to; frames are resized to it
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;  // OpenCV plumb-bob distortion
  double x_m = 0, y_m = 0, z_m = 0;
  double pitch_deg = 0;  // + = looking down
  double yaw_deg = 0;    // + = looking left
};

struct CameraConfig {
  bool enabled = false;
  std::string source = "lcm";  // lcm (images on an LCM channel) | video (V4L2 device / file)
  std::string device;          // video: /dev/video0 or a file
  std::string channel = "CAHSOR_CAMERA";
  // video: frames republished as JPEG image_t on `channel` at most this often (0 = never), at the
  // calibration's size, so that a drive's recording carries the views the dataset builder cuts.
  double record_hz = 0.0;
  // video: every frame passes through JPEG at this quality before perception (and these bytes are
  // what record_hz republishes), so that live pixels are the recorded ones the heads were trained
  // on; 0 for an LCM camera, whose frames are the recording's own.
  int jpeg_quality = 0;
  CameraCalibrationConfig calibration;
};

// The vehicle's Ackermann geometry (perception's odometry and prediction). Defaults: the Hunter SE
// (features::kHunterWheelbaseM / kHunterTrackM).
struct VehicleGeometryConfig {
  double wheelbase_m = 0.55;
  double track_m = 0.48;
};

// The perception thread's deterministic part: ground patches cut from each camera frame through
// the calibration (perception.hpp). The grid is rows x cols patch centres on the ground ahead:
// row r at x = grid_near_m + r * grid_row_step_m, column c at
// y = ((cols - 1) / 2 - c) * grid_col_step_m (column 0 is the leftmost); each patch covers
// patch_length_m (along x) x patch_width_m (along y). The shared-control patch is the footprint
// centred vehicle_patch_ahead_m ahead of the rear axle on the centre line.
struct PerceptionConfig {
  int grid_rows = 15;
  int grid_cols = 51;
  double grid_near_m = 1.5;
  double grid_row_step_m = 0.25;
  double grid_col_step_m = 0.1;
  double patch_length_m = 1.0;  // the original CAHSOR footprint: 1.00 m x 0.66 m
  double patch_width_m = 0.66;
  // The representation (representation.hpp): the footprint the vehicle occupies at t + Δ, cut
  // from the newest frame that sees enough of it. Defaults: the conventions the shipped weights
  // were trained with (features::training, tools/dataset: sampling.horizon_s,
  // footprint_centre_x_m, views.min_visible / history_s / max_distance_m); a weight file trained
  // with other dataset parameters needs the same values here.
  double predict_ahead_s = 0.4;         // Δ
  double footprint_centre_x_m = 0.275;  // ahead of the rear axle
  double min_visible = 0.9;             // fraction of the footprint's pixels inside the frame
  double history_s = 4.0;               // frames taken in [t - history_s, t] are candidates
  double max_view_distance_m = 4.0;     // camera to footprint centre
  int history_frames = 40;              // frames kept, spread over history_s
  double vehicle_patch_ahead_m = 1.5;
};

// The learned model (models/FORMAT.md), loaded once at start for the learned filter.
struct ModelConfig {
  // The .cahw weight file; a relative path is resolved against the configuration file's folder.
  std::string weights;
  // A variant-"random" file (test weights) is refused unless this test key says otherwise.
  bool allow_random = false;
};

// The shared-control filter (daemon/src/learned/shared_control_filter.hpp). A limit or novelty
// threshold of 0 (the default) takes the weight file's value (labels.default_thresholds,
// novelty_<kind>.default_threshold).
struct FilterConfig {
  bool enabled = false;  // false: the envelope only
  int speed_candidates = 41;
  int steer_candidates = 25;  // odd; speed x steer candidates >= 1000
  double steer_span_rad = 0.2;
  double max_sliding_mps = 0.0;
  double max_roll_radps2 = 0.0;
  double max_bumpiness_mps3 = 0.0;
  double novelty_vs = 0.0, novelty_i = 0.0, novelty_vsi = 0.0;
  Duration representation_timeout{std::chrono::milliseconds{500}};
};

// The MPPI planner of autonomous mode (daemon/include/cahsor/daemon/planner/): Ackermann
// rollouts scored by the learned VS heads on a world-fixed cache of ground cells. The steering
// limit and slew come from limits.max_steer_rad / limits.max_steer_rate_radps.
enum class PlannerMode : std::uint8_t {
  kCahsor,   // the learned heads gate every rollout step (the paper's "MPPI with CAHSOR")
  kVanilla,  // no model at all: kinematic rollouts, goal and speed costs only
};
// What a rollout step on ground the cache has no encoding for (never seen, or seen too coarsely)
// costs: a penalty per step that grows with speed, or the step is infeasible.
enum class UnknownTerrain : std::uint8_t { kPenalty, kInfeasible };

struct PlannerConfig {
  bool enabled = false;  // start the planner thread (autonomous mode needs it)
  PlannerMode mode = PlannerMode::kCahsor;
  double rate_hz = 10.0;
  // A pose estimate older than this is no basis for a plan: nothing is written (the safety core
  // then sees the plan go stale and stops the vehicle).
  Duration pose_timeout{std::chrono::milliseconds{200}};
  int samples = 550;  // the paper's 550 action samples x 8 steps
  int steps = 8;
  double step_s = 0.15;  // the original planner's rollout step (8 x 0.15 s = 1.2 s)
  double max_speed_mps = 4.8;
  double min_speed_mps = 0.0;
  double sigma_speed_mps = 0.6;  // sampling noise per step
  double sigma_steer_rad = 0.12;
  double temperature = 0.5;     // MPPI lambda, in cost units
  double goal_weight = 1.0;     // per metre of distance to the waypoint, per step
  double speed_weight = 1.0;    // reward per step at max_speed_mps
  double smooth_weight = 0.5;   // per (m/s)^2 and rad^2 of change between steps
  double unknown_weight = 1.0;  // per step on unknown ground at max_speed_mps (kPenalty)
  // Per step and radian by which the heading misses the waypoint's bearing beyond
  // heading_free_rad (Nav2 MPPI's path-angle critic). Facing away, every forward move first
  // lengthens the distance, so the distance and speed terms alone make creeping the cheapest plan,
  // and on mud a creeping command does not move the vehicle at all: this term pays for turning.
  double heading_weight = 2.0;
  double heading_free_rad = 0.785;
  // Within approach_radius_m of a waypoint the speed is at most approach_speed_mps (the original
  // planner's 2.3 m and 3.0 m/s): a turn at a waypoint is not taken at full speed.
  double approach_radius_m = 2.3;
  double approach_speed_mps = 3.0;
  // Lateral acceleration a sampled command may ask for (steering limited to v²·κ ≤ this; 0 = no
  // bound): the kinematic rollouts know no friction, and full lock at speed spins the vehicle.
  double max_lateral_accel_mps2 = 3.0;
  // A sampled speed is at most the measured speed plus this (0 = no bound): the drive is a speed
  // loop on the rear wheels, and a command far above the speed the vehicle makes spins them (on
  // grass or mud the rear then slides out and the vehicle turns donuts at full command).
  double max_speed_lead_mps = 1.0;
  // No rollout feasible at the sampled speeds: score the same steering samples again at this
  // speed (0 = stop instead). See mppi.hpp.
  double creep_speed_mps = 1.0;
  UnknownTerrain unknown = UnknownTerrain::kPenalty;
  // Ground novel to the model (a cell whose ψVS, at the speed the vehicle had when the frame
  // was taken, has a novelty above novelty_threshold; 0 = the weight file's VS default): no
  // head judges a step there, a step starting or ending there that commands more than
  // novel_speed_mps is infeasible, and the step costs as on unknown ground (mode cahsor; 0 =
  // off, the heads judge novel ground like any other). The creep pass then runs at most this
  // fast (planner/mppi.hpp).
  double novel_speed_mps = 0.0;
  double novelty_threshold = 0.0;
  // Thresholds of the learned heads; 0 = the weight file's defaults (its label quantiles).
  double max_sliding_mps = 0.0;
  double max_roll_radps2 = 0.0;
  double max_bumpiness_mps3 = 0.0;
  double wheelbase_m = 0.55;  // Hunter SE
  double track_m = 0.48;
  double speed_tau_s = 0.35;       // first-order lag of the speed loop
  double waypoint_radius_m = 1.0;  // a waypoint counts as reached this close
  double stop_decel_mps2 = 1.0;    // speed cap sqrt(2 a d) on the way to the last waypoint
  bool loop = false;               // after the last waypoint, start again at the first
  std::uint32_t seed = 1;          // the sampling noise (deterministic per seed)
  int threads = 2;                 // QueryPool threads (this planner thread + workers)
  std::vector<int> cpus;           // their CPUs; empty = every online CPU but control.cpu
  // course_request_t on this LCM channel, authenticated, replaces the course; "" = not accepted.
  std::string course_channel;
  // World-fixed cache of ground cells (planner/terrain_map.hpp).
  double cell_m = 0.25;
  int cache_cells = 64;             // cells per side of the ring (64 x 0.25 m = 16 m)
  double min_visible = 0.9;         // a view with less of its footprint in frame is unknown
  double min_patch_pixels = 256.0;  // ... or one covering fewer image pixels (too coarse)
  int max_new_cells = 128;          // cells encoded per frame at most (the rest next frame)
};

// A waypoint of the course: local ENU (x_m, y_m) or geodetic (lat_deg, lon_deg, converted with
// the pose estimate's ENU origin once it has one).
struct Waypoint {
  bool geodetic = false;
  double x_m = 0.0, y_m = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0;
};

struct TelemetryConfig {
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  Duration health_period{std::chrono::seconds{1}};
  Duration supervisor_period{std::chrono::milliseconds{100}};
  bool raw_can = true;
  bool raw_serial = true;
};

// Operator fault clear (0x441, vehicle_protocols.hpp): how an operator asks for it.
struct FaultClearRequestConfig {
  // fault_clear_request_t, authenticated; "" (the default) = not accepted on LCM.
  std::string lcm_channel;
  bridge::human::RcSwitch rc_switch = bridge::human::RcSwitch::kNone;      // the gesture's switch
  bridge::hunter::SwitchPos rc_position = bridge::hunter::SwitchPos::kUp;  // moved into this
};

struct WatchdogConfig {
  // A critical thread with no progress for this long is stalled: controlled stop, and the
  // systemd watchdog is no longer fed.
  Duration stall_timeout{std::chrono::milliseconds{200}};
};

struct DaemonConfig {
  std::string file;  // where it was loaded from
  std::string can_uri;
  ControlConfig control;
  VehicleGeometryConfig geometry;  // section vehicle: wheelbase_m, track_m
  HumanConfig human;
  SerialSensorConfig imu;
  ImuMountingConfig imu_mounting;
  SerialSensorConfig gps;
  CameraConfig camera;
  PerceptionConfig perception;
  ModelConfig model;
  FilterConfig filter;
  TelemetryConfig telemetry;
  AuthConfig auth;
  FaultClearRequestConfig fault_clear;
  WatchdogConfig watchdog;
  PlannerConfig planner;
  std::vector<Waypoint> waypoints;
  SupervisorConfig supervisor;  // limits, timeouts, degradations (sections limits/vehicle/...)
  std::uint8_t rolling_count_max_step = 3;  // 0x211 / 0x241 B7: largest advance accepted
};

// `overrides` are "dotted.key=value" pairs; the value is parsed as YAML (a number, bool, string).
DaemonConfig load_config(const std::string& path, const std::vector<std::string>& overrides = {});
// Same, from text (tests); `name` is used in messages.
DaemonConfig parse_config(std::string_view yaml_text, const std::string& name,
                          const std::vector<std::string>& overrides = {});

}  // namespace cahsor::daemon
