// The numbers telemetry puts on LCM are the safety core's own enums cast (telemetry.cpp): every
// reason code, state, action, representation and command source must equal its reason_t /
// supervisor_state_t constant, or a log would say one thing and mean another.
#include <catch2/catch.hpp>

#include <cahsor/reason_t.hpp>
#include <cahsor/supervisor_state_t.hpp>
#include <string>
#include <utility>

#include "cahsor/daemon/supervisor.hpp"

using namespace cahsor;
using namespace cahsor::daemon;

namespace {
template <class E>
int n(E e) {
  return static_cast<int>(e);
}
}  // namespace

TEST_CASE("LCM codes: every reason code equals its reason_t constant") {
  using R = cahsor::reason_t;
  using C = ReasonCode;
  const std::pair<C, int> codes[] = {
      {C::kNone, R::NONE},
      {C::kClampSpeed, R::CLAMP_SPEED},
      {C::kClampSpeedCap, R::CLAMP_SPEED_CAP},
      {C::kClampAccel, R::CLAMP_ACCEL},
      {C::kClampJerk, R::CLAMP_JERK},
      {C::kClampSteer, R::CLAMP_STEER},
      {C::kClampSteerRate, R::CLAMP_STEER_RATE},
      {C::kClampNotFinite, R::CLAMP_NOT_FINITE},
      {C::kClampBadPeriod, R::CLAMP_BAD_PERIOD},
      {C::kFilterAdjusted, R::FILTER_ADJUSTED},
      {C::kFilterNoFeasible, R::FILTER_NO_FEASIBLE},
      {C::kFilterBypass, R::FILTER_BYPASS},
      {C::kFilterModelFault, R::FILTER_MODEL_FAULT},
      {C::kHumanStale, R::HUMAN_STALE},
      {C::kImuStale, R::IMU_STALE},
      {C::kGpsStale, R::GPS_STALE},
      {C::kCameraStale, R::CAMERA_STALE},
      {C::kFeedbackLost, R::FEEDBACK_LOST},
      {C::kVehicleFault, R::VEHICLE_FAULT},
      {C::kVehicleEstop, R::VEHICLE_ESTOP},
      {C::kBusOff, R::BUS_OFF},
      {C::kBusErrorPassive, R::BUS_ERROR_PASSIVE},
      {C::kCanTxDown, R::CAN_TX_DOWN},
      {C::kThreadStall, R::THREAD_STALL},
      {C::kVehicleNotCanMode, R::VEHICLE_NOT_CAN_MODE},
      {C::kRcOverride, R::RC_OVERRIDE},
      {C::kDriverFault, R::DRIVER_FAULT},
      {C::kBmsAlarm, R::BMS_ALARM},
      {C::kForeignCommander, R::FOREIGN_COMMANDER},
      {C::kCanTxBlocked, R::CAN_TX_BLOCKED},
      {C::kTxRefused, R::TX_REFUSED},
      {C::kFilterFault, R::FILTER_FAULT},
      {C::kUnknownTerrain, R::UNKNOWN_TERRAIN},
      {C::kPlannerStale, R::PLANNER_STALE},
      {C::kBooted, R::BOOTED},
      {C::kSensorsOk, R::SENSORS_OK},
      {C::kEngageEdge, R::ENGAGE_EDGE},
      {C::kDisengage, R::DISENGAGE},
      {C::kStopComplete, R::STOP_COMPLETE},
      {C::kRecovered, R::RECOVERED},
      {C::kShutdown, R::SHUTDOWN},
      {C::kFaultClearSent, R::FAULT_CLEAR_SENT},
      {C::kFaultClearRefused, R::FAULT_CLEAR_REFUSED},
      {C::kFaultClearFailed, R::FAULT_CLEAR_FAILED},
      {C::kFaultClearDone, R::FAULT_CLEAR_DONE},
      {C::kEngageRefused, R::ENGAGE_REFUSED},
      {C::kAutonomyEngaged, R::AUTONOMY_ENGAGED},
      {C::kAutonomyRefused, R::AUTONOMY_REFUSED},
      {C::kHumanTakeover, R::HUMAN_TAKEOVER},
  };
  int named = 0;
  for (const auto& [c, lcm] : codes) {
    INFO(to_string(c));
    CHECK(n(c) == lcm);
    named += std::string(to_string(c)) != "?";
  }
  // The table is complete: as many codes as the safety core names.
  int known = 0;
  for (int c = -1; c <= 100; ++c)
    known += std::string(to_string(static_cast<C>(c))) != "?";
  CHECK(named == known);
  // supervisor_state_t.flags: bit (code - 20), the last flag's bit below 64.
  CHECK(n(flag_reason(Flag::kPlannerStale)) - R::HUMAN_STALE < 64);
}

TEST_CASE("LCM codes: states, actions, representations and sources equal their constants") {
  using S = cahsor::supervisor_state_t;
  CHECK(n(State::kBoot) == S::STATE_BOOT);
  CHECK(n(State::kWaitingForSensors) == S::STATE_WAITING_FOR_SENSORS);
  CHECK(n(State::kReady) == S::STATE_READY);
  CHECK(n(State::kActive) == S::STATE_ACTIVE);
  CHECK(n(State::kDegraded) == S::STATE_DEGRADED);
  CHECK(n(State::kControlledStop) == S::STATE_CONTROLLED_STOP);
  CHECK(n(State::kFault) == S::STATE_FAULT);
  CHECK(n(Action::kNone) == S::ACTION_NONE);
  CHECK(n(Action::kWarn) == S::ACTION_WARN);
  CHECK(n(Action::kSpeedLimit) == S::ACTION_SPEED_LIMIT);
  CHECK(n(Action::kControlledStop) == S::ACTION_CONTROLLED_STOP);
  CHECK(n(Action::kFault) == S::ACTION_FAULT);
  CHECK(n(Representation::kVsi) == S::REPR_VSI);
  CHECK(n(Representation::kVs) == S::REPR_VS);
  CHECK(n(Representation::kI) == S::REPR_I);
  CHECK(n(Representation::kNone) == S::REPR_NONE);
  CHECK(n(CommandSource::kNone) == S::SOURCE_NONE);
  CHECK(n(CommandSource::kHuman) == S::SOURCE_HUMAN);
  CHECK(n(CommandSource::kPlanner) == S::SOURCE_PLANNER);
}
