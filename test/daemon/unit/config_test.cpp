// Configuration: the shipped profiles load; every kind of mistake stops with file, line, key.
#include <catch2/catch.hpp>

#include <cstdio>
#include <string>

#include "cahsor/daemon/config.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;

namespace {
const std::string kMinimal = R"(can:
  uri: udp:20001:127.0.0.1:20000
human:
  source: rc
imu:
  device: /tmp/imu
gps:
  enabled: false
limits:
  max_speed_fwd_mps: 1.0
  max_speed_rev_mps: 0.5
  max_steer_rad: 0.3
  max_accel_mps2: 1.0
  max_decel_mps2: 2.0
  max_jerk_mps3: 10
  max_steer_rate_radps: 1.0
  stop_decel_mps2: 2.0
)";

std::string error_of(const std::string& text, const std::vector<std::string>& ov = {}) {
  try {
    parse_config(text, "test.yaml", ov);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}
std::string replace(std::string s, const std::string& a, const std::string& b) {
  const auto p = s.find(a);
  REQUIRE(p != std::string::npos);
  return s.replace(p, a.size(), b);
}
}  // namespace

TEST_CASE("Config: the shipped profiles load and validate") {
  for (const char* name : {"vehicle", "sim", "bench"}) {
    INFO(name);
    const DaemonConfig c = load_config(std::string(CAHSOR_CONFIG_DIR) + "/" + name + ".yaml");
    CHECK(c.control.rate_hz == 50.0);
    CHECK(c.supervisor.control_period_s == Approx(0.02));
    CHECK(c.supervisor.limits.max_speed_fwd_mps > 0.0);
    CHECK(c.supervisor.limits.max_steer_rad <= 0.4);
  }
  const DaemonConfig v = load_config(std::string(CAHSOR_CONFIG_DIR) + "/vehicle.yaml");
  CHECK(v.can_uri == "socketcan:can0");
  CHECK(v.imu.device == "/dev/ttyUSB0");
  CHECK(v.gps.device == "/dev/ttyACM0");
  CHECK(v.supervisor.fault_mask == 0x07FB);
  CHECK(v.human.source == HumanSource::kRc);
  const DaemonConfig s = load_config(std::string(CAHSOR_CONFIG_DIR) + "/sim.yaml");
  CHECK_THAT(s.can_uri, Equals("udp:20001:127.0.0.1:20000"));
  CHECK(s.control.realtime_priority == 0);
  const DaemonConfig b = load_config(std::string(CAHSOR_CONFIG_DIR) + "/bench.yaml");
  CHECK_FALSE(b.gps.enabled);
  CHECK_FALSE(b.supervisor.gps.enabled);
  CHECK(b.human.source == HumanSource::kGamepad);
}

TEST_CASE("Config: a minimal file fills the documented defaults") {
  const DaemonConfig c = parse_config(kMinimal, "test.yaml");
  CHECK(c.supervisor.human_timeout == std::chrono::milliseconds{100});
  CHECK(c.supervisor.imu.timeout == std::chrono::milliseconds{50});
  CHECK(c.supervisor.imu.required);
  CHECK_FALSE(c.supervisor.camera.enabled);
  CHECK(c.telemetry.lcm_url == "udpm://239.255.76.67:7667?ttl=0");
}

TEST_CASE("Config: perception's representation keys and the vehicle geometry") {
  const DaemonConfig d = parse_config(kMinimal, "test.yaml");
  CHECK(d.perception.predict_ahead_s == 0.4);  // the training conventions (representation_test)
  CHECK(d.perception.history_frames == 40);
  CHECK(d.geometry.wheelbase_m == 0.55);
  const DaemonConfig c =
      parse_config(kMinimal +
                       "perception:\n  predict_ahead_s: 0.3\n  history_frames: 12\n"
                       "vehicle:\n  wheelbase_m: 0.6\n",
                   "test.yaml");
  CHECK(c.perception.predict_ahead_s == 0.3);
  CHECK(c.perception.history_frames == 12);
  CHECK(c.perception.min_visible == 0.9);
  CHECK(c.geometry.wheelbase_m == 0.6);
  CHECK(c.geometry.track_m == 0.48);
  CHECK_THAT(error_of(kMinimal + "perception:\n  min_visible: 0\n"),
             Contains("perception.min_visible: 0 is out of range"));
}

TEST_CASE("Config: an unknown key names file, line, column and the dotted key") {
  const std::string bad =
      replace(kMinimal, "  max_steer_rad: 0.3\n", "  max_steer_rad: 0.3\n  max_sped: 3\n");
  CHECK_THAT(error_of(bad), Contains("test.yaml:13:3: limits.max_sped: unknown key"));
  CHECK_THAT(error_of(kMinimal + "colour: red\n"), Contains("test.yaml:18:1: colour: unknown key"));
}

TEST_CASE("Config: a wrong type is refused with the key and line") {
  CHECK_THAT(error_of(replace(kMinimal, "max_jerk_mps3: 10", "max_jerk_mps3: fast")),
             Contains("test.yaml:15:18: limits.max_jerk_mps3: 'fast' is not a number"));
  CHECK_THAT(error_of(replace(kMinimal, "  enabled: false", "  enabled: maybe")),
             Contains("test.yaml:8:12: gps.enabled: 'maybe' is not a boolean"));
  CHECK_THAT(error_of(replace(kMinimal, "  source: rc", "  source: [rc]")),
             Contains("human.source: must be a string, not a sequence"));
  CHECK_THAT(error_of(kMinimal + "control:\n  rate_hz: 50\n  cpu: 1.5\n"),
             Contains("control.cpu: '1.5' is not an integer"));
  CHECK_THAT(error_of(kMinimal + "vehicle: 3\n"),
             Contains("test.yaml:18:10: vehicle: must be a mapping"));
}

TEST_CASE("Config: out-of-range values and bad choices are refused") {
  CHECK_THAT(error_of(replace(kMinimal, "max_speed_fwd_mps: 1.0", "max_speed_fwd_mps: 9")),
             Contains("test.yaml:10:22: limits.max_speed_fwd_mps: 9 is out of range [0, 4.8]"));
  CHECK_THAT(error_of(replace(kMinimal, "max_steer_rad: 0.3", "max_steer_rad: -0.1")),
             Contains("limits.max_steer_rad: -0.1 is out of range"));
  CHECK_THAT(error_of(replace(kMinimal, "max_jerk_mps3: 10", "max_jerk_mps3: .nan")),
             Contains("limits.max_jerk_mps3: '.nan' is not finite"));
  CHECK_THAT(error_of(replace(kMinimal, "source: rc", "source: joystick")),
             Contains("human.source: 'joystick' is not one of: rc, gamepad, lcm"));
}

TEST_CASE("Config: missing required keys are named") {
  CHECK_THAT(error_of(replace(kMinimal, "  stop_decel_mps2: 2.0\n", "")),
             Contains("limits.stop_decel_mps2: missing (required)"));
  CHECK_THAT(error_of(replace(kMinimal, "  uri: udp:20001:127.0.0.1:20000\n", "")),
             Contains("can.uri: missing (required)"));
  CHECK_THAT(error_of(replace(kMinimal, "  device: /tmp/imu\n", "")),
             Contains("imu.device: missing (required)"));
  CHECK_THAT(error_of(""), Contains("can.uri: missing"));
}

TEST_CASE("Config: YAML syntax errors carry the position") {
  CHECK_THAT(error_of("can:\n  uri: [a\n"), Contains("test.yaml:"));
}

TEST_CASE("Config: command-line overrides are applied and validated the same way") {
  const DaemonConfig c =
      parse_config(kMinimal, "test.yaml",
                   {"can.uri=udp:0:127.0.0.1:4242", "limits.max_speed_fwd_mps=0.7",
                    "gps.enabled=true", "gps.device=/tmp/gps"});
  CHECK(c.can_uri == "udp:0:127.0.0.1:4242");
  CHECK(c.supervisor.limits.max_speed_fwd_mps == Approx(0.7));
  CHECK(c.gps.enabled);
  CHECK(c.gps.device == "/tmp/gps");
  CHECK_THAT(
      error_of(kMinimal, {"limits.max_speed_fwd_mps=7"}),
      Contains("command line (--set limits.max_speed_fwd_mps=...): limits.max_speed_fwd_mps: 7 is "
               "out of range"));
  CHECK_THAT(error_of(kMinimal, {"limits.bogus=1"}), Contains("limits.bogus: unknown key"));
  CHECK_THAT(error_of(kMinimal, {"novalue"}), Contains("override 'novalue' is not KEY=VALUE"));
}

TEST_CASE("Config: hexadecimal masks") {
  const DaemonConfig c = parse_config(kMinimal + "vehicle:\n  fault_mask: 0x00FF\n", "test.yaml");
  CHECK(c.supervisor.fault_mask == 0x00FF);
}

TEST_CASE("Config: the IMU mounting rotation is read, defaults to identity, and is range-checked") {
  CHECK(parse_config(kMinimal, "test.yaml", {}).imu_mounting.yaw_rad == 0.0);
  const std::string mounted = replace(kMinimal, "  device: /tmp/imu\n",
                                      "  device: /tmp/imu\n  mounting:\n    roll_rad: 3.14159\n"
                                      "    yaw_rad: -1.5707963\n");
  const DaemonConfig c = parse_config(mounted, "test.yaml", {});
  CHECK(c.imu_mounting.roll_rad == Approx(3.14159));
  CHECK(c.imu_mounting.pitch_rad == 0.0);
  CHECK(c.imu_mounting.yaw_rad == Approx(-1.5707963));
  CHECK_THAT(error_of(replace(mounted, "yaw_rad: -1.5707963", "yaw_rad: 4")),
             Contains("imu.mounting.yaw_rad"));
  CHECK_THAT(error_of(replace(mounted, "yaw_rad: -1.5707963", "yawrad: 0")),
             Contains("imu.mounting.yawrad"));
}

TEST_CASE("Config: an enabled camera needs its calibration; perception grid is validated") {
  const std::string cam = kMinimal + "camera:\n  enabled: true\n";
  CHECK_THAT(error_of(cam), Contains("camera.calibration.width: missing (required)"));
  const std::string calibrated = cam +
                                 "  calibration:\n    width: 160\n    height: 120\n"
                                 "    fx: 80\n    fy: 80\n    cx: 79.5\n    cy: 59.5\n"
                                 "    x_m: 0.6\n    z_m: 0.58\n    pitch_deg: 30\n";
  const DaemonConfig c = parse_config(calibrated, "test.yaml");
  CHECK(c.camera.enabled);
  CHECK(c.camera.calibration.width == 160);
  CHECK(c.camera.calibration.pitch_deg == 30.0);
  CHECK(c.perception.grid_rows == 15);  // defaults: the 15 x 51 MPPI grid
  CHECK(c.perception.grid_cols == 51);
  CHECK_THAT(error_of(calibrated + "perception:\n  grid_cols: 0\n"),
             Contains("test.yaml:31:14: perception.grid_cols: 0 is out of range [1, 128]"));
  CHECK_THAT(error_of(calibrated, {"camera.calibration.lens=3"}),
             Contains("camera.calibration.lens: unknown key"));
  // Off: the calibration may be left out.
  CHECK_FALSE(parse_config(kMinimal, "test.yaml").camera.enabled);
}

TEST_CASE("Config: fault clear sources; LCM ones are off by default and need the key") {
  const DaemonConfig d = parse_config(kMinimal, "test.yaml");
  CHECK(d.fault_clear.lcm_channel.empty());  // defect 6: off by default
  CHECK(d.fault_clear.rc_switch == bridge::human::RcSwitch::kNone);
  CHECK(d.supervisor.fault_clear.code == 0x00);
  const DaemonConfig c = parse_config(
      kMinimal + "fault_clear:\n  rc_switch: swd\n  rc_position: down\n  code: 0xFF\n", "t.yaml");
  CHECK(c.fault_clear.rc_switch == bridge::human::RcSwitch::kSwd);
  CHECK(c.fault_clear.rc_position == bridge::hunter::SwitchPos::kDown);
  CHECK(c.supervisor.fault_clear.code == 0xFF);
  // The engage (deadman) switch cannot double as the gesture.
  CHECK_THAT(error_of(kMinimal + "fault_clear:\n  rc_switch: swa\n"),
             Contains("fault_clear.rc_switch: is the engage switch"));
  CHECK_THAT(error_of(kMinimal + "fault_clear:\n  rc_position: sideways\n"),
             Contains("fault_clear.rc_position: 'sideways' is not one of: up, middle, down"));
  // On LCM only with an operator key.
  CHECK_THAT(error_of(kMinimal + "fault_clear:\n  lcm_channel: CAHSOR_FAULT_CLEAR\n"),
             Contains("fault_clear.lcm_channel: fault clear over LCM needs auth.key_file"));
  const DaemonConfig k = parse_config(kMinimal +
                                          "auth:\n  key_file: /etc/cahsord/operator.key\n"
                                          "fault_clear:\n  lcm_channel: CAHSOR_FAULT_CLEAR\n",
                                      "t.yaml");
  CHECK(k.fault_clear.lcm_channel == "CAHSOR_FAULT_CLEAR");
  CHECK(k.auth.key_file == "/etc/cahsord/operator.key");
}

TEST_CASE("Config: LCM teleop needs the operator key") {
  CHECK_THAT(error_of(kMinimal, {"human.source=lcm"}),
             Contains("human.source: lcm teleop needs auth.key_file"));
  CHECK(parse_config(kMinimal, "t.yaml", {"human.source=lcm", "auth.key_file=/k"}).human.source ==
        HumanSource::kLcm);
}

TEST_CASE("Defect 11 / 5: bounds that keep the daemon inside the vehicle's own timeout") {
  // A control period longer than the vehicle's 500 ms command timeout (and anything near it).
  CHECK_THAT(error_of(kMinimal + "control:\n  rate_hz: 1\n"),
             Contains("control.rate_hz: 1 is out of range [10, 200]"));
  CHECK(parse_config(kMinimal + "control:\n  rate_hz: 10\n", "t").control.rate_hz == 10.0);
  // A standstill that can never be reached.
  CHECK_THAT(error_of(kMinimal, {"limits.standstill_mps=0"}),
             Contains("limits.standstill_mps: 0 is out of range [0.005, 0.5]"));
  // A human timeout near or beyond the vehicle's 500 ms.
  CHECK_THAT(error_of(kMinimal, {"human.timeout_ms=2000"}),
             Contains("human.timeout_ms: 2000 is out of range [20, 250]"));
  CHECK_THAT(error_of(kMinimal, {"human.timeout_ms=50", "human.gamepad_republish_ms=60"}),
             Contains("human.gamepad_republish_ms: must be shorter than human.timeout_ms"));
  // Republishing camera frames is for a V4L2 / file camera; an LCM camera is on the bus already.
  CHECK_THAT(error_of(kMinimal, {"camera.record_hz=5"}),
             Contains("camera.record_hz: only for camera.source video"));
  CHECK_THAT(error_of(kMinimal, {"camera.source=video", "camera.record_hz=31"}),
             Contains("camera.record_hz: 31 is out of range [0, 30]"));
  CHECK(
      parse_config(kMinimal, "t", {"camera.source=video", "camera.record_hz=5"}).camera.record_hz ==
      5.0);
  // A video camera's frames pass through JPEG (default quality 90); an LCM camera's do not.
  CHECK(parse_config(kMinimal, "t", {"camera.source=video"}).camera.jpeg_quality == 90);
  CHECK(parse_config(kMinimal, "t", {"camera.source=video", "camera.jpeg_quality=75"})
            .camera.jpeg_quality == 75);
  CHECK(parse_config(kMinimal, "t").camera.jpeg_quality == 0);
  CHECK_THAT(error_of(kMinimal, {"camera.jpeg_quality=80"}),
             Contains("camera.jpeg_quality: only for camera.source video"));
  CHECK_THAT(error_of(kMinimal, {"camera.source=video", "camera.jpeg_quality=0"}),
             Contains("camera.jpeg_quality: 0 is out of range [1, 100]"));
  // The camera-freeze check: on by default, 0 ms turns it off, never under a frame's timeout.
  const DaemonConfig fz = parse_config(
      kMinimal, "t", {"camera.freeze_timeout_ms=800", "camera.freeze_min_distance_m=1.2"});
  CHECK(fz.supervisor.camera_freeze.timeout == std::chrono::milliseconds{800});
  CHECK(fz.supervisor.camera_freeze.min_distance_m == 1.2);
  CHECK(parse_config(kMinimal, "t", {"camera.freeze_timeout_ms=0"})
            .supervisor.camera_freeze.timeout == Duration::zero());
  CHECK_THAT(error_of(kMinimal, {"camera.freeze_timeout_ms=200"}),
             Contains("camera.freeze_timeout_ms: must be 0 (off) or at least camera.timeout_ms"));
  CHECK_THAT(error_of(kMinimal, {"camera.freeze_min_distance_m=0"}),
             Contains("camera.freeze_min_distance_m: 0 is out of range [0.05, 10]"));
  const DaemonConfig d = parse_config(kMinimal, "t");
  CHECK(d.camera.record_hz == 0.0);
  CHECK(d.supervisor.camera_freeze.timeout == std::chrono::milliseconds{500});
  CHECK(d.supervisor.camera_freeze.min_distance_m == 0.25);
  CHECK(d.control.shutdown_timeout == std::chrono::seconds{3});
  CHECK(d.human.gamepad_republish == std::chrono::milliseconds{20});
  CHECK(d.rolling_count_max_step == 3);
  CHECK(d.supervisor.tx_block_limit == 5);
  CHECK(d.supervisor.driver_fault_action == Action::kControlledStop);
  CHECK(d.supervisor.human_source == HumanSource::kRc);
}

TEST_CASE("Config: driver and BMS actions, rolling count tolerance") {
  const DaemonConfig c = parse_config(kMinimal +
                                          "vehicle:\n  driver_fault_action: speed_limit\n"
                                          "  bms_alarm_action: fault\n"
                                          "  rolling_count_max_step: 1\n",
                                      "t");
  CHECK(c.supervisor.driver_fault_action == Action::kSpeedLimit);
  CHECK(c.supervisor.bms_alarm_action == Action::kFault);
  CHECK(c.rolling_count_max_step == 1);
  CHECK_THAT(error_of(kMinimal + "vehicle:\n  bms_alarm_action: ignore\n"),
             Contains("vehicle.bms_alarm_action: 'ignore' is not one of: fault, controlled_stop, "
                      "speed_limit"));
  CHECK_THAT(error_of(kMinimal + "vehicle:\n  rolling_count_max_step: 0\n"),
             Contains("vehicle.rolling_count_max_step: 0 is out of range [1, 16]"));
}

TEST_CASE("Config: model.weights and filter.* (the shared-control filter)") {
  const DaemonConfig d = parse_config(kMinimal, "test.yaml");
  CHECK_FALSE(d.filter.enabled);  // envelope only unless asked
  CHECK(d.model.weights.empty());
  CHECK_FALSE(d.model.allow_random);
  CHECK(d.filter.speed_candidates * d.filter.steer_candidates >= 1000);
  CHECK(d.filter.max_roll_radps2 == 0.0);  // 0: the weight file's default
  CHECK(d.filter.representation_timeout == std::chrono::milliseconds{500});

  // Enabled needs the weight file.
  CHECK_THAT(error_of(kMinimal + "filter:\n  enabled: true\n"),
             Contains("model.weights: missing (required)"));
  const std::string on = kMinimal +
                         "filter:\n  enabled: true\n  limits:\n    roll_radps2: 12.5\n"
                         "  novelty_thresholds:\n    vsi: 40\nmodel:\n  weights: w/m.cahw\n";
  // Relative to the configuration file's folder.
  const DaemonConfig c = parse_config(on, "/etc/cahsord/vehicle.yaml");
  CHECK(c.filter.enabled);
  CHECK(c.model.weights == "/etc/cahsord/w/m.cahw");
  CHECK(c.filter.max_roll_radps2 == 12.5);
  CHECK(c.filter.novelty_vsi == 40.0);
  CHECK(parse_config(on, "test.yaml").model.weights == "w/m.cahw");
  CHECK(parse_config(replace(on, "w/m.cahw", "/abs/m.cahw"), "/etc/x.yaml").model.weights ==
        "/abs/m.cahw");

  CHECK_THAT(error_of(on, {"filter.steer_candidates=24"}), Contains("must be odd"));
  CHECK_THAT(error_of(on, {"filter.speed_candidates=10"}), Contains("at least 1000 candidates"));
  CHECK_THAT(error_of(on, {"filter.limits.roll_radps2=-1"}),
             Contains("filter.limits.roll_radps2: -1 is out of range"));
  CHECK_THAT(error_of(on, {"filter.limits.slide=1"}), Contains("filter.limits.slide: unknown key"));
  CHECK_THAT(error_of(on, {"model.allow_random=maybe"}), Contains("is not a boolean"));
}

TEST_CASE("Config: the repository profiles point at the shipped weight file") {
  for (const char* name : {"vehicle", "sim", "bench"}) {
    INFO(name);
    const DaemonConfig c = load_config(std::string(CAHSOR_CONFIG_DIR) + "/" + name + ".yaml");
    CHECK_THAT(c.model.weights, Contains("models/weights/cahsor_tron.cahw"));
    CHECK_FALSE(c.model.allow_random);
    std::FILE* f = std::fopen(c.model.weights.c_str(), "rb");
    CHECK(f != nullptr);  // resolvable from the clone, whatever the working directory
    if (f != nullptr) std::fclose(f);
  }
}

TEST_CASE("Config: planner defaults are the paper's MPPI; waypoints ENU or geodetic") {
  const DaemonConfig c = parse_config(kMinimal, "test.yaml");
  CHECK_FALSE(c.planner.enabled);
  CHECK(c.planner.mode == PlannerMode::kCahsor);
  CHECK(c.planner.samples == 550);
  CHECK(c.planner.steps == 8);
  CHECK(c.planner.max_speed_mps == 4.8);
  CHECK(c.planner.unknown == UnknownTerrain::kPenalty);
  CHECK(c.planner.novel_speed_mps == 0.0);  // off: the heads judge novel ground too
  CHECK(c.planner.novelty_threshold == 0.0);
  CHECK(c.planner.pose_timeout == std::chrono::milliseconds{200});
  CHECK(c.waypoints.empty());
  const DaemonConfig w = parse_config(kMinimal + R"(planner:
  enabled: true
  mode: vanilla
  max_speed_mps: 3.0
  unknown: infeasible
  novel_speed_mps: 0.8
  novelty_threshold: 40
  threads: 2
  cpus: [1, 1]
waypoints:
  - {x_m: 10, y_m: -2.5}
  - {lat_deg: 30.5, lon_deg: -97.25}
)",
                                      "test.yaml");
  CHECK(w.planner.enabled);
  CHECK(w.planner.mode == PlannerMode::kVanilla);
  CHECK(w.planner.max_speed_mps == 3.0);
  CHECK(w.planner.unknown == UnknownTerrain::kInfeasible);
  CHECK(w.planner.novel_speed_mps == 0.8);
  CHECK(w.planner.novelty_threshold == 40.0);
  CHECK(w.planner.cpus == std::vector<int>{1, 1});
  REQUIRE(w.waypoints.size() == 2);
  CHECK_FALSE(w.waypoints[0].geodetic);
  CHECK(w.waypoints[0].y_m == -2.5);
  CHECK(w.waypoints[1].geodetic);
  CHECK(w.waypoints[1].lon_deg == -97.25);
  const DaemonConfig o = parse_config(kMinimal, "test.yaml", {"planner.max_speed_mps=3.0"});
  CHECK(o.planner.max_speed_mps == 3.0);
}

TEST_CASE("Config: planner and waypoint mistakes are named") {
  CHECK_THAT(error_of(kMinimal + "planner:\n  enabled: true\n"),
             Contains("waypoints: planner.enabled needs at least one waypoint"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  max_speed_mps: 6\n"),
             Contains("test.yaml:19:18: planner.max_speed_mps: 6 is out of range [0.1, 4.8]"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  mode: fast\n"),
             Contains("planner.mode: 'fast' is not one of: cahsor, vanilla"));
  CHECK_THAT(error_of(kMinimal + "waypoints:\n  - {x_m: 1}\n"),
             Contains("waypoints[0].y_m: missing (required)"));
  CHECK_THAT(error_of(kMinimal + "waypoints:\n  - {x_m: 1, y_m: 2, lat_deg: 3}\n"),
             Contains("waypoints[0]: needs x_m, y_m or lat_deg, lon_deg"));
  CHECK_THAT(error_of(kMinimal + "waypoints:\n  - {x_m: 1, y_m: 2, z_m: 3}\n"),
             Contains("waypoints[0].z_m: unknown key"));
  CHECK_THAT(error_of(kMinimal + "waypoints:\n  - {lat_deg: 91, lon_deg: 2}\n"),
             Contains("waypoints[0].lat_deg: 91 is out of range [-90, 90]"));
  CHECK_THAT(error_of(kMinimal + "waypoints: {x_m: 1}\n"),
             Contains("waypoints: must be a sequence, not a mapping"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  cpus: [1]\n"),
             Contains("planner.cpus: needs one CPU per planner.threads"));
  CHECK_THAT(error_of(kMinimal + "control:\n  cpu: 1\nplanner:\n  cpus: [0, 1]\n"),
             Contains("planner.cpus: includes control.cpu"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  cpus: [0, x]\n"),
             Contains("planner.cpus[1]: is not an integer"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  course_channel: CAHSOR_COURSE\n"),
             Contains("planner.course_channel: a course over LCM needs auth.key_file"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  cache_cells: 8\n"),
             Contains("planner.cache_cells: the cache"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  max_speed_mps: 3.0\n  creep_speed_mps: 3.5\n"),
             Contains("planner.creep_speed_mps: must not exceed planner.max_speed_mps"));
  CHECK_THAT(error_of(kMinimal + "planner:\n  max_speed_mps: 3.0\n  novel_speed_mps: 3.5\n"),
             Contains("planner.novel_speed_mps: must not exceed planner.max_speed_mps"));
}

TEST_CASE("Config: autonomy is off by default; enabled, its switch is a control of its own") {
  using bridge::human::RcSwitch;
  const DaemonConfig d = parse_config(kMinimal, "t.yaml");
  CHECK_FALSE(d.supervisor.autonomy_enabled);
  CHECK(d.supervisor.planner_timeout == std::chrono::milliseconds{250});
  CHECK(d.human.rc.autonomy_switch == RcSwitch::kNone);  // off: nothing mapped
  CHECK(d.human.gamepad_autonomy_button == -1);
  CHECK(d.supervisor.unknown_terrain_cap_mps == 0.5);
  CHECK(d.supervisor.unknown_terrain_hold == std::chrono::milliseconds{1000});
  const DaemonConfig c = parse_config(kMinimal +
                                          "autonomy:\n  enabled: true\n  planner_timeout_ms: 300\n"
                                          "degradation:\n  unknown_terrain_cap_mps: 0.9\n"
                                          "  unknown_terrain_hold_ms: 250\n",
                                      "t.yaml");
  CHECK(c.supervisor.autonomy_enabled);
  CHECK(c.supervisor.planner_timeout == std::chrono::milliseconds{300});
  CHECK(c.human.rc.autonomy_switch == RcSwitch::kSwd);
  CHECK(c.human.rc.autonomy_position == bridge::hunter::SwitchPos::kDown);
  CHECK(c.human.gamepad_autonomy_button == 5);
  CHECK(c.supervisor.unknown_terrain_cap_mps == 0.9);
  CHECK(c.supervisor.unknown_terrain_hold == std::chrono::milliseconds{250});
  const DaemonConfig b = parse_config(
      kMinimal + "autonomy:\n  enabled: true\n  rc_switch: swb\n  rc_position: up\n", "t.yaml");
  CHECK(b.human.rc.autonomy_switch == RcSwitch::kSwb);
  CHECK(b.human.rc.autonomy_position == bridge::hunter::SwitchPos::kUp);
  const std::string on = kMinimal + "autonomy:\n  enabled: true\n";
  CHECK_THAT(error_of(on + "  rc_switch: swa\n"),
             Contains("autonomy.rc_switch: is the engage switch"));
  CHECK_THAT(error_of(on + "  rc_switch: swc\n"),
             Contains("autonomy.rc_switch: is the speed range switch"));
  CHECK_THAT(error_of(on + "  rc_switch: none\n"),
             Contains("autonomy.rc_switch: none: RC has no autonomy switch"));
  CHECK_THAT(error_of(on + "fault_clear:\n  rc_switch: swd\n"),
             Contains("autonomy.rc_switch: is the fault-clear switch"));
  // Off, the same switch may serve the fault-clear gesture.
  CHECK_NOTHROW(parse_config(kMinimal + "fault_clear:\n  rc_switch: swd\n", "t.yaml"));
  CHECK_THAT(error_of(on, {"human.source=gamepad", "autonomy.gamepad_button=-1"}),
             Contains("autonomy.gamepad_button: -1: the gamepad has no autonomy button"));
  CHECK_THAT(error_of(on, {"human.source=gamepad", "autonomy.gamepad_button=4"}),
             Contains("autonomy.gamepad_button: is the deadman button"));
  CHECK_NOTHROW(parse_config(on, "t.yaml", {"human.source=gamepad"}));
  CHECK_THAT(error_of(on, {"human.source=lcm", "auth.key_file=/k"}),
             Contains("autonomy.enabled: human.source lcm: teleop_cmd_t has no autonomy switch"));
  CHECK_THAT(error_of(on + "  planner_timeout_ms: 5\n"),
             Contains("autonomy.planner_timeout_ms: 5 is out of range"));
}
