#include "cahsor/daemon/reasons.hpp"

#include <cstdarg>
#include <cstdio>

namespace cahsor::daemon {

Reason Reason::make(ReasonCode c, const char* fmt, ...) {
  Reason r;
  r.code = c;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(r.text.data(), r.text.size(), fmt, ap);
  va_end(ap);
  return r;
}

const char* to_string(ReasonCode c) {
  switch (c) {
    case ReasonCode::kNone:
      return "none";
    case ReasonCode::kClampSpeed:
      return "clamp_speed";
    case ReasonCode::kClampSpeedCap:
      return "clamp_speed_cap";
    case ReasonCode::kClampAccel:
      return "clamp_accel";
    case ReasonCode::kClampJerk:
      return "clamp_jerk";
    case ReasonCode::kClampSteer:
      return "clamp_steer";
    case ReasonCode::kClampSteerRate:
      return "clamp_steer_rate";
    case ReasonCode::kClampNotFinite:
      return "clamp_not_finite";
    case ReasonCode::kClampBadPeriod:
      return "clamp_bad_period";
    case ReasonCode::kFilterAdjusted:
      return "filter_adjusted";
    case ReasonCode::kFilterNoFeasible:
      return "filter_no_feasible";
    case ReasonCode::kFilterBypass:
      return "filter_bypass";
    case ReasonCode::kFilterModelFault:
      return "filter_model_fault";
    case ReasonCode::kHumanStale:
      return "human_stale";
    case ReasonCode::kImuStale:
      return "imu_stale";
    case ReasonCode::kGpsStale:
      return "gps_stale";
    case ReasonCode::kCameraStale:
      return "camera_stale";
    case ReasonCode::kFeedbackLost:
      return "feedback_lost";
    case ReasonCode::kVehicleFault:
      return "vehicle_fault";
    case ReasonCode::kVehicleEstop:
      return "vehicle_estop";
    case ReasonCode::kBusOff:
      return "bus_off";
    case ReasonCode::kBusErrorPassive:
      return "bus_error_passive";
    case ReasonCode::kCanTxDown:
      return "can_tx_down";
    case ReasonCode::kThreadStall:
      return "thread_stall";
    case ReasonCode::kVehicleNotCanMode:
      return "vehicle_not_can_mode";
    case ReasonCode::kRcOverride:
      return "rc_override";
    case ReasonCode::kDriverFault:
      return "driver_fault";
    case ReasonCode::kBmsAlarm:
      return "bms_alarm";
    case ReasonCode::kForeignCommander:
      return "foreign_commander";
    case ReasonCode::kCanTxBlocked:
      return "can_tx_blocked";
    case ReasonCode::kTxRefused:
      return "tx_refused";
    case ReasonCode::kFilterFault:
      return "filter_fault";
    case ReasonCode::kUnknownTerrain:
      return "unknown_terrain";
    case ReasonCode::kPlannerStale:
      return "planner_stale";
    case ReasonCode::kBooted:
      return "booted";
    case ReasonCode::kSensorsOk:
      return "sensors_ok";
    case ReasonCode::kEngageEdge:
      return "engage_edge";
    case ReasonCode::kDisengage:
      return "disengage";
    case ReasonCode::kStopComplete:
      return "stop_complete";
    case ReasonCode::kRecovered:
      return "recovered";
    case ReasonCode::kShutdown:
      return "shutdown";
    case ReasonCode::kFaultClearSent:
      return "fault_clear_sent";
    case ReasonCode::kFaultClearRefused:
      return "fault_clear_refused";
    case ReasonCode::kFaultClearFailed:
      return "fault_clear_failed";
    case ReasonCode::kFaultClearDone:
      return "fault_clear_done";
    case ReasonCode::kEngageRefused:
      return "engage_refused";
    case ReasonCode::kAutonomyEngaged:
      return "autonomy_engaged";
    case ReasonCode::kAutonomyRefused:
      return "autonomy_refused";
    case ReasonCode::kHumanTakeover:
      return "human_takeover";
  }
  return "?";
}

}  // namespace cahsor::daemon
