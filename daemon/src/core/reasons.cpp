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
    case ReasonCode::None:
      return "none";
    case ReasonCode::ClampSpeed:
      return "clamp_speed";
    case ReasonCode::ClampSpeedCap:
      return "clamp_speed_cap";
    case ReasonCode::ClampAccel:
      return "clamp_accel";
    case ReasonCode::ClampJerk:
      return "clamp_jerk";
    case ReasonCode::ClampSteer:
      return "clamp_steer";
    case ReasonCode::ClampSteerRate:
      return "clamp_steer_rate";
    case ReasonCode::ClampNotFinite:
      return "clamp_not_finite";
    case ReasonCode::HumanStale:
      return "human_stale";
    case ReasonCode::ImuStale:
      return "imu_stale";
    case ReasonCode::GpsStale:
      return "gps_stale";
    case ReasonCode::CameraStale:
      return "camera_stale";
    case ReasonCode::FeedbackLost:
      return "feedback_lost";
    case ReasonCode::VehicleFault:
      return "vehicle_fault";
    case ReasonCode::VehicleEstop:
      return "vehicle_estop";
    case ReasonCode::BusOff:
      return "bus_off";
    case ReasonCode::BusErrorPassive:
      return "bus_error_passive";
    case ReasonCode::CanTxDown:
      return "can_tx_down";
    case ReasonCode::ThreadStall:
      return "thread_stall";
    case ReasonCode::VehicleNotCanMode:
      return "vehicle_not_can_mode";
    case ReasonCode::RcOverride:
      return "rc_override";
    case ReasonCode::Booted:
      return "booted";
    case ReasonCode::SensorsOk:
      return "sensors_ok";
    case ReasonCode::EngageEdge:
      return "engage_edge";
    case ReasonCode::Disengage:
      return "disengage";
    case ReasonCode::StopComplete:
      return "stop_complete";
    case ReasonCode::Recovered:
      return "recovered";
    case ReasonCode::Shutdown:
      return "shutdown";
    case ReasonCode::FaultClearSent:
      return "fault_clear_sent";
    case ReasonCode::FaultClearRefused:
      return "fault_clear_refused";
    case ReasonCode::FaultClearFailed:
      return "fault_clear_failed";
    case ReasonCode::FaultClearDone:
      return "fault_clear_done";
  }
  return "?";
}

}  // namespace cahsor::daemon
