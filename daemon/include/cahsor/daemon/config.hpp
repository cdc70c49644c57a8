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
  CameraCalibrationConfig calibration;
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
  double vehicle_patch_ahead_m = 1.5;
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
  HumanConfig human;
  SerialSensorConfig imu;
  ImuMountingConfig imu_mounting;
  SerialSensorConfig gps;
  CameraConfig camera;
  PerceptionConfig perception;
  TelemetryConfig telemetry;
  AuthConfig auth;
  FaultClearRequestConfig fault_clear;
  WatchdogConfig watchdog;
  SupervisorConfig supervisor;  // limits, timeouts, degradations (sections limits/vehicle/...)
  std::uint8_t rolling_count_max_step = 3;  // 0x211 / 0x241 B7: largest advance accepted
};

// `overrides` are "dotted.key=value" pairs; the value is parsed as YAML (a number, bool, string).
DaemonConfig load_config(const std::string& path, const std::vector<std::string>& overrides = {});
// Same, from text (tests); `name` is used in messages.
DaemonConfig parse_config(std::string_view yaml_text, const std::string& name,
                          const std::vector<std::string>& overrides = {});

}  // namespace cahsor::daemon
