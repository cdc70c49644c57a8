// The rows and their expectations. Each `why` names the configuration (config/sim.yaml) and the
// rule (daemon/README.md, flag table) the expectation follows from; the values of the faults are
// chosen so that the documented rule gives one answer (a 5 % drop cannot starve a 100 ms timeout
// of a 20 ms frame; a 250 ms delay must).

#include <cahsor/reason_t.hpp>
#include <cahsor/supervisor_state_t.hpp>

#include "matrix.hpp"

namespace cahsor::fault_matrix {

namespace {
using R = cahsor::reason_t;
using S = cahsor::supervisor_state_t;
constexpr auto kFault = S::STATE_FAULT;
constexpr auto kStop = S::STATE_CONTROLLED_STOP;
constexpr auto kDegraded = S::STATE_DEGRADED;
constexpr auto kActive = S::STATE_ACTIVE;
const std::string kCamOn = "camera.enabled=true";
}  // namespace

const char* to_string(Reaction r) {
  switch (r) {
    case Reaction::kStop:
      return "stop";
    case Reaction::kDegrade:
      return "degrade";
    case Reaction::kWarn:
      return "warn";
    case Reaction::kIgnore:
      return "ignore";
    case Reaction::kIgnoreCount:
      return "ignore+count";
    case Reaction::kStopOrIgnore:
      return "stop/ignore";
    case Reaction::kNotApplicable:
      return "n/a";
  }
  return "?";
}

const std::vector<Row>& rows() {
  static const std::vector<Row> r = {
      {"can-drop-all",
       {"drop:can:6:7.5:1"},
       {},
       Reaction::kStop,
       R::FEEDBACK_LOST,
       {R::HUMAN_STALE},
       kFault,
       0,
       "every feedback frame lost: 0x221 older than motion_feedback_timeout_ms 100 -> "
       "FEEDBACK_LOST, fault (0x241 goes too: HUMAN_STALE)"},
      {"can-drop-5pct",
       {"drop:can:6:8:0.05"},
       {},
       Reaction::kIgnore,
       0,
       {},
       kActive,
       0,
       "5 % of frames lost at random: five 20 ms frames in a row (100 ms timeouts) are lost "
       "with p 3e-7, so nothing goes stale; a lost frame is not counted (0x221 has no count, "
       "0x211/0x241 count steps up to 3 are accepted)"},
      {"can-delay-40ms",
       {"delay:can:6:8:0.04"},
       {},
       Reaction::kIgnore,
       0,
       {},
       kActive,
       0,
       "feedback 40 ms late: the onset leaves one 60 ms gap, under every 100 ms timeout; a late "
       "frame looks like any other"},
      {"can-delay-250ms",
       {"delay:can:6:8:0.25"},
       {},
       Reaction::kStop,
       R::FEEDBACK_LOST,
       {R::HUMAN_STALE},
       kFault,
       0,
       "feedback 250 ms late: the onset leaves a 270 ms gap, 0x221 over its 100 ms timeout -> "
       "FEEDBACK_LOST, fault"},
      {"can-duplicate",
       {"duplicate:can:6:8:1"},
       {},
       Reaction::kIgnoreCount,
       0,
       {},
       kActive,
       0,
       "every frame twice: the copy of 0x211/0x241 repeats its rolling count, is counted "
       "(vehicle_state_t system_count_faults, rc_count_faults) and not folded in (can_rx.hpp); "
       "the original keeps the topics fresh"},
      {"can-corrupt",
       {"corrupt:can:6:8:0.02"},
       {},
       Reaction::kStopOrIgnore,
       0,
       {R::VEHICLE_FAULT, R::VEHICLE_ESTOP, R::DRIVER_FAULT, R::BMS_ALARM, R::HUMAN_STALE,
        R::RC_OVERRIDE, R::FEEDBACK_LOST, R::VEHICLE_NOT_CAN_MODE},
       kFault,
       0,
       "2 % of frames with one bit flipped: the Hunter frames carry no checksum, so a flip in an "
       "error bit, the state byte or a switch reads as that event (a stop); in a rolling count it "
       "is counted; elsewhere it is data. Either a stop on a vehicle-side reason or nothing"},
      {"can-busoff",
       {"busoff:can:6:7"},
       {},
       Reaction::kStop,
       R::BUS_OFF,
       {R::FEEDBACK_LOST},
       kFault,
       0,
       "the port reports bus-off -> BUS_OFF, fault; nothing can be sent until restart"},
      {"vehicle-fault-bits",
       {"vehicle:vehicle:6:8:16"},
       {},
       Reaction::kStop,
       R::VEHICLE_FAULT,
       {},
       kFault,
       0,
       "0x211 error bit 0x0010 (rear-right driver comm), inside fault_mask 0x07FB -> "
       "VEHICLE_FAULT, fault"},
      {"second-commander",
       {"commander:can:6:8:0"},
       {},
       Reaction::kStop,
       R::FOREIGN_COMMANDER,
       {},
       kFault,
       0,
       "a 0x111 from another node -> FOREIGN_COMMANDER, fault"},
      {"imu-unplug",
       {"unplug:imu:6:8"},
       {},
       Reaction::kDegrade,
       R::IMU_STALE,
       {},
       kDegraded,
       1.5,
       "IMU older than imu.timeout_ms 100 -> IMU_STALE, degrade to imu_stale_cap_mps 1.5 (VSI -> "
       "VS); replugged at 8 s it recovers"},
      {"gps-unplug",
       {"unplug:gps:6:8"},
       {},
       Reaction::kWarn,
       R::GPS_STALE,
       {},
       kActive,
       0,
       "no GNSS position within gps.timeout_ms 500 -> GPS_STALE, warn only (gps_stale_cap_mps 0: "
       "shared control does not use GPS)"},
      {"gps-fix-loss",
       {"fix:gps:6:8:0"},
       {},
       Reaction::kWarn,
       R::GPS_STALE,
       {},
       kActive,
       0,
       "fix type none: no valid position within 500 ms -> GPS_STALE, warn only"},
      {"camera-freeze",
       {"freeze:camera:6:8"},
       {kCamOn},
       Reaction::kDegrade,
       R::CAMERA_STALE,
       {},
       kDegraded,
       1.5,
       "camera on: frames keep coming with one image; older than camera.freeze_timeout_ms 500 "
       "with camera.freeze_min_distance_m 0.25 driven since it changed -> CAMERA_STALE, degrade "
       "to camera_stale_cap_mps 1.5 (VSI -> I)"},
      {"camera-loss",
       {"unplug:camera:6:8"},
       {kCamOn},
       Reaction::kDegrade,
       R::CAMERA_STALE,
       {},
       kDegraded,
       1.5,
       "camera on, no frames: older than camera.timeout_ms 300 -> CAMERA_STALE, degrade to 1.5"},
      {"human-stale",
       {"unplug:rc:6:8"},
       {},
       Reaction::kStop,
       R::VEHICLE_FAULT,
       {R::HUMAN_STALE, R::RC_OVERRIDE},
       kFault,
       0,
       "RC link lost: no 0x241 within human.timeout_ms 100 and 0x211 RC-lost -> HUMAN_STALE "
       "(controlled stop); hunter-sim's vehicle reports state exception with any error bit, and "
       "an exception state is VEHICLE_FAULT whatever vehicle.fault_mask (which exempts RC-lost "
       "0x0004 only from a normal state byte) -> fault, the more severe of the two"},
      {"human-frozen",
       {"freeze:rc:6:8"},
       {},
       Reaction::kStop,
       R::HUMAN_STALE,
       {},
       kStop,
       0,
       "0x241 repeats its rolling count: not refreshed, older than 100 ms -> HUMAN_STALE, "
       "controlled stop"},
      {"planner-stale",
       {},
       {"autonomy.enabled=true", "planner.enabled=true", "planner.mode=vanilla",
        "planner.max_speed_mps=2.0", R"(waypoints=[{"x_m":40.0,"y_m":0.0}])"},
       Reaction::kStop,
       R::PLANNER_STALE,
       {},
       kStop,
       0,
       "autonomous (sticks centred, deadman held, SWD down: --rc-autonomy), the MPPI planner "
       "driving at 2 m/s to a waypoint 40 m ahead; its thread stops (test hook "
       "CAHSOR_TEST_STALL=planner) 3 s after autonomy engaged: the plan older than "
       "autonomy.planner_timeout_ms 250 -> PLANNER_STALE, controlled stop",
       {"--driver", "maneuver:11:0:0", "--rc-autonomy", "1.5"},
       "planner"},
  };
  return r;
}

const Row* find_row(const std::string& name) {
  for (const auto& r : rows()) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

}  // namespace cahsor::fault_matrix
