#include "cahsor/sim/ecu.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::sim {

using bridge::CanFrame;
using hunter::HunterCodec;

namespace {
constexpr double kCommandTimeout = 0.5;  // s, 0x111 RX timeout (SE-MAN, H2-XLSX)
constexpr std::uint16_t kStopFaults =
    hunter::kSeErrSteerDriverComm | hunter::kSeErrRearRightDriverComm |
    hunter::kSeErrRearLeftDriverComm | hunter::kSeErrEStop | hunter::kSeErrMotorOverTemp |
    hunter::kSeErrDriverOverCurrent | hunter::kSeErrDriverStatus |
    hunter::kSeErrBatteryUnderVoltage;
std::int8_t stick(double v) {
  return static_cast<std::int8_t>(std::lround(std::clamp(v, -1.0, 1.0) * 100.0));
}
}  // namespace

VehicleEcu::VehicleEcu(World& world, double rc_period_s) : world_(world), rc_period_(rc_period_s) {
  st_.battery_v = world_.vehicle().battery_full_v;
}

void VehicleEcu::enable_can_mode(double t) {
  can_enabled_ = true;
  last_cmd_t_ = std::max(last_cmd_t_, t);
}

void VehicleEcu::command(double speed, double steer, double t) {
  if (!can_enabled_) return;  // standby ignores motion commands
  st_.cmd_speed = std::clamp(speed, -hunter::kMaxSpeedMps, hunter::kMaxSpeedMps);
  st_.cmd_steer = std::clamp(steer, -hunter::kMaxSteerRad, hunter::kMaxSteerRad);
  last_cmd_t_ = t;
  st_.timed_out = false;
}

bool VehicleEcu::on_frame(const CanFrame& frame, double t) {
  const auto r = HunterCodec::decode_frame(frame);
  if (!r.ok()) return false;
  if (const auto* m = std::get_if<hunter::ControlModeCommand>(&*r.message)) {
    if (m->mode == hunter::kControlModeCan) {
      enable_can_mode(t);
    } else if (m->mode == hunter::kControlModeStandby) {
      can_enabled_ = false;
      st_.cmd_speed = st_.cmd_steer = 0;
    } else {
      return false;
    }
    return true;
  }
  if (const auto* m = std::get_if<hunter::MotionCommand>(&*r.message)) {
    if (!can_enabled_) return false;
    command(m->speed_mps, m->steer_rad, t);
    return true;
  }
  if (std::get_if<hunter::FaultClearCommand>(&*r.message) != nullptr) {
    // Clears latched faults that are no longer present; active injected faults stay.
    latched_ &= injected_;
    return true;
  }
  return std::get_if<hunter::LightCommand>(&*r.message) != nullptr;
}

void VehicleEcu::update(double t) {
  const double dt = std::max(0.0, t - last_t_);
  last_t_ = t;
  latched_ |= injected_;
  std::uint16_t err = latched_;
  const bool rc_mode = rc_.connected && rc_.swb == hunter::SwitchPos::kMiddle;
  if (!rc_.connected) err |= hunter::kSeErrRcCommLost;
  double v = 0, steer = 0;
  bool brake = true;
  if (rc_mode) {
    st_.mode = hunter::ControlMode::kRc;
    st_.mode_raw = 0x03;
    const int range = rc_.swc == hunter::SwitchPos::kUp       ? 0
                      : rc_.swc == hunter::SwitchPos::kMiddle ? 1
                                                              : 2;
    const double vmax[3] = {1.5, 3.0, 4.8};
    v = rc_.throttle * vmax[range];
    steer = rc_.steer * hunter::kMaxSteerRad;
    brake = false;
  } else if (can_enabled_ && rc_.connected) {
    st_.timed_out = t - last_cmd_t_ > kCommandTimeout;
    if (st_.timed_out) {
      err |= kErrHostCommTimeout;
      st_.mode = hunter::ControlMode::kStandby;
      st_.mode_raw = 0x00;
    } else {
      st_.mode = hunter::ControlMode::kCan;
      st_.mode_raw = 0x01;
      v = st_.cmd_speed;
      steer = st_.cmd_steer;
      brake = false;
    }
  } else {
    st_.mode = hunter::ControlMode::kStandby;
    st_.mode_raw = 0x00;
  }
  if ((err & kStopFaults) != 0) {
    v = 0;
    brake = true;
  }
  st_.error_code = err;
  st_.vehicle_state_raw = (err & hunter::kSeErrEStop) ? 0x01 : (err != 0 ? 0x02 : 0x00);
  world_.set_targets(v, steer);
  world_.set_brake(brake);

  // Battery: electrical power of both drives plus a constant electronics load.
  const TruthState& s = world_.state();
  const double mech =
      std::abs(s.rear_torque[0] * s.rear_omega[0]) + std::abs(s.rear_torque[1] * s.rear_omega[1]);
  const double amps = 1.2 + mech / 0.8 / std::max(st_.battery_v, 1.0);
  st_.battery_a = amps;
  st_.soc =
      std::max(0.0, st_.soc - amps * dt / 3600.0 / world_.vehicle().battery_capacity_ah * 100.0);
  const double ocv = 24.0 + (world_.vehicle().battery_full_v - 24.0) * st_.soc / 100.0;
  st_.battery_v = ocv - amps * world_.vehicle().battery_internal_ohm;
}

void VehicleEcu::feedback(double t, std::vector<CanFrame>& out) {
  const TruthState& s = world_.state();
  const VehicleParams& vp = world_.vehicle();
  auto push = [&](const auto& msg) { out.push_back(HunterCodec::encode(msg).frame); };
  constexpr double kEps = 1e-9;
  if (t + kEps >= next_20_) {
    next_20_ = std::max(next_20_ + 0.02, t);
    hunter::MotionState ms;
    ms.speed_mps = s.speed;
    ms.steer_rad = s.steer_inner;
    push(ms);
    const double to_rpm = vp.gear_ratio * 60.0 / (2 * M_PI);
    const double steer_rpm = 0.0;
    hunter::ActuatorHs hs;
    hs.motor = hunter::kMotorSteering;
    hs.speed_rpm = static_cast<std::int16_t>(steer_rpm);
    hs.current_a = std::abs(s.steer_torque) / vp.motor_torque_constant / vp.gear_ratio;
    push(hs);
    hs.motor = hunter::kMotorRearRight;
    hs.speed_rpm = static_cast<std::int16_t>(std::lround(s.rear_omega[1] * to_rpm));
    hs.current_a = s.rear_torque[1] / vp.gear_ratio / vp.motor_torque_constant;
    hs.position_pulses = static_cast<std::int32_t>(
        std::lround(s.odometer[1] / (2 * M_PI * vp.wheel_radius) * 4096.0));
    push(hs);
    hs.motor = hunter::kMotorRearLeft;
    hs.speed_rpm = static_cast<std::int16_t>(std::lround(s.rear_omega[0] * to_rpm));
    hs.current_a = s.rear_torque[0] / vp.gear_ratio / vp.motor_torque_constant;
    hs.position_pulses = static_cast<std::int32_t>(
        std::lround(s.odometer[0] / (2 * M_PI * vp.wheel_radius) * 4096.0));
    push(hs);
    hunter::Odometry od;
    od.left_m = s.odometer[0];
    od.right_m = s.odometer[1];
    push(od);
  }
  if (t + kEps >= next_100_) {
    next_100_ = std::max(next_100_ + 0.1, t);
    hunter::SystemState ss;
    // The codec takes the enums and keeps a raw byte only where it agrees with them.
    ss.vehicle_state = st_.vehicle_state_raw == 0x01   ? hunter::VehicleState::kEStop
                       : st_.vehicle_state_raw == 0x02 ? hunter::VehicleState::kException
                                                       : hunter::VehicleState::kNormal;
    ss.vehicle_state_raw = st_.vehicle_state_raw;
    ss.control_mode = st_.mode;
    ss.control_mode_raw = st_.mode_raw;
    ss.battery_voltage_v = st_.battery_v;
    ss.error_code = st_.error_code;
    ss.count = count_211_++;
    push(ss);
    for (std::uint8_t m = 1; m <= 3; ++m) {
      hunter::ActuatorLs ls;
      ls.motor = m;
      ls.driver_voltage_v = st_.battery_v;
      ls.driver_temp_c =
          static_cast<std::int16_t>(35 + (st_.error_code & hunter::kSeErrMotorOverTemp ? 50 : 0));
      ls.motor_temp_c =
          static_cast<std::int8_t>(40 + (st_.error_code & hunter::kSeErrMotorOverTemp ? 60 : 0));
      std::uint8_t ds = hunter::kDriverEnableBit;
      if ((m == 1 && (st_.error_code & hunter::kSeErrSteerDriverComm)) ||
          (m == 2 && (st_.error_code & hunter::kSeErrRearRightDriverComm)) ||
          (m == 3 && (st_.error_code & hunter::kSeErrRearLeftDriverComm))) {
        ds |= hunter::kDriverError;
      }
      if (st_.error_code & hunter::kSeErrMotorOverTemp) ds |= hunter::kDriverMotorOverTemp;
      if (st_.error_code & hunter::kSeErrDriverOverCurrent) ds |= hunter::kDriverOverCurrent;
      ls.driver_state = ds;
      push(ls);
    }
  }
  if (t + kEps >= next_500_) {
    next_500_ = std::max(next_500_ + 0.5, t);
    hunter::BmsBasic b;
    b.soc_pct = static_cast<std::uint8_t>(std::lround(st_.soc));
    b.soh_pct = 100;
    b.voltage_v = st_.battery_v;
    b.current_a = st_.battery_a;
    b.temperature_c = 27.0;
    push(b);
    hunter::BmsStatus bs;
    if (st_.error_code & hunter::kSeErrBatteryUnderVoltage) bs.alarm1 |= hunter::kBms1UnderVoltage;
    push(bs);
  }
  if (rc_.connected && t + kEps >= next_rc_) {
    next_rc_ = std::max(next_rc_ + rc_period_, t);
    hunter::RcState rc;
    rc.swa = rc_.swa;
    rc.swb = rc_.swb;
    rc.swc = rc_.swc;
    rc.swd = rc_.swd;
    rc.left_v = stick(rc_.throttle);
    rc.right_h = stick(-rc_.steer);  // stick right = steer right
    rc.count = count_241_++;
    push(rc);
  }
}

}  // namespace cahsor::sim
