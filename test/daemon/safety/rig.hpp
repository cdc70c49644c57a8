#pragma once
// A Supervisor with a simulated Hunter around it, on a manual clock (no threads, no sleeps): the
// vehicle starts in standby, enters CAN mode on 0x421 (unless told to stay in standby), obeys
// 0x111 only in CAN mode, and follows the command with a first-order lag (speed) and a rate
// (steering), so stop and engage ramps are checked against a vehicle that is late, as a real
// one is. Every frame the supervisor asks for "goes out" unless the test blocks the port.

#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/supervisor.hpp"

namespace cahsor::daemon::test {

using namespace std::chrono_literals;
using bridge::hunter::ControlMode;

inline SupervisorConfig config() {
  SupervisorConfig c;
  c.limits.max_speed_fwd_mps = 2.0;
  c.limits.max_speed_rev_mps = 0.5;
  c.limits.max_steer_rad = 0.38;
  c.limits.max_accel_mps2 = 5.0;
  c.limits.max_decel_mps2 = 2.5;  // deliberately not the stop deceleration
  c.limits.max_jerk_mps3 = 1000.0;
  c.limits.max_steer_rate_radps = 1.0;
  c.limits.stop_decel_mps2 = 5.0;
  c.limits.ramp_resync_mps = 0.2;
  c.imu = {true, true, 50ms};
  c.gps = {true, false, 500ms};
  c.camera = {true, false, 300ms};
  c.imu_stale_cap_mps = 1.0;
  c.camera_stale_cap_mps = 0.8;
  c.human_source = HumanSource::kRc;
  return c;
}

struct SimVehicle {
  double v = 0.0, steer = 0.0;
  Command cmd{};
  ControlMode mode = ControlMode::kStandby;
  bool accepts_enable = true;  // false: stays in standby whatever the daemon sends
  bool follow = true;          // false: the speed is held (rolling on, or stuck)
  double tau_s = 0.1;          // speed lag
  double steer_rate = 2.0;     // rad/s of the steering actuator
  int enables = 0, motions = 0;
  void on_enable() {
    ++enables;
    if (accepts_enable && mode == ControlMode::kStandby) mode = ControlMode::kCan;
  }
  void on_motion(const Command& c) {
    ++motions;
    if (mode == ControlMode::kCan) cmd = c;
  }
  // In standby the vehicle brakes to a stop and holds its wheel; in CAN or RC mode it follows
  // its command. follow = false: speed and wheel held (rolling on, or stuck).
  void advance(double dt) {
    if (!follow) return;
    const Command target = mode == ControlMode::kStandby ? Command{0.0, steer} : cmd;
    v += (target.speed_mps - v) * std::min(1.0, dt / tau_s);
    steer += std::clamp(target.steer_rad - steer, -steer_rate * dt, steer_rate * dt);
  }
};

struct Rig {
  ManualClock clock;
  Supervisor sup;
  SupervisorInputs in;
  SimVehicle car;
  bool human_live = true, imu_live = true, gps_live = true, camera_live = true;
  bool camera_frozen = false;  // frames keep coming with the image of the last unfrozen one
  bool planner_live = true;    // the planner's request is refreshed every tick
  bool vehicle_live = true;    // 0x221 (and, with system_live, 0x211) keep arriving
  bool system_live = true;     // 0x211 keeps arriving (when vehicle_live)
  bool port_blocked = false;   // the transmit queue is full: nothing goes out
  bool novelty_high = false;   // the filter finds the terrain novel (in.novelty_high_t each tick)
  TickResult last;
  std::vector<Command> sent;  // every 0x111 that went out
  int enables_sent = 0, fault_clears_sent = 0;

  explicit Rig(const SupervisorConfig& c = config()) : sup(c) { in.human.engage = false; }

  TickResult step() {
    clock.advance(20ms);
    const MonoTime now = clock.now();
    in.now = now;
    if (human_live) in.human.stamp = now;
    if (planner_live) in.planner.stamp = now;
    if (imu_live) in.sensors.imu = now;
    if (gps_live) in.sensors.gps = now;
    if (camera_live) in.sensors.camera = now;
    // As ControlCore::camera_moved_m: metres driven since the image last changed.
    if (camera_live && !camera_frozen) {
      in.sensors.camera_changed = now;
      in.camera_moved_m = 0.0;
    } else if (vehicle_live && std::fabs(car.v) >= sup.config().standstill_mps) {
      in.camera_moved_m += std::fabs(car.v) * 0.02;
    }
    if (novelty_high) in.novelty_high_t = now;
    if (vehicle_live) {
      in.vehicle.motion_t = now;
      if (system_live) in.vehicle.system_t = now;
      in.vehicle.linear_velocity_mps = car.v;
      in.vehicle.steering_angle_rad = car.steer;
      in.vehicle.control_mode = car.mode;
      in.vehicle.control_mode_raw = car.mode == ControlMode::kCan  ? 0x01
                                    : car.mode == ControlMode::kRc ? 0x03
                                                                   : 0x00;
    }
    last = sup.tick(in);
    TxReport rep;
    rep.enable = last.send_enable && !port_blocked;
    rep.motion = last.send_motion && !port_blocked;
    rep.fault_clear = last.send_fault_clear && !port_blocked;
    sup.on_transmit(now, rep);
    if (rep.enable) ++enables_sent, car.on_enable();
    if (rep.fault_clear) ++fault_clears_sent;
    if (rep.motion) {
      sent.push_back(last.motion);
      car.on_motion(last.motion);
    }
    car.advance(0.02);
    return last;
  }
  void steps(int n) {
    for (int i = 0; i < n; ++i)
      step();
  }
  // Steps until `pred` holds (at most n ticks); returns whether it did.
  template <class P>
  bool until(P pred, int n = 500) {
    for (int i = 0; i < n; ++i) {
      if (pred()) return true;
      step();
    }
    return pred();
  }
  void to_ready() {
    step();  // boot -> waiting
    step();  // waiting -> ready, first 0x421
    REQUIRE(sup.state() == State::kReady);
    step();  // the vehicle reports CAN mode
  }
  void engage() {
    in.human.engage = false;
    step();
    in.human.engage = true;
    step();
  }
  void to_active() {
    to_ready();
    engage();
    REQUIRE(sup.state() == State::kActive);
  }
  void drive(double v, int ticks = 40) {
    in.human.command.speed_mps = v;
    steps(ticks);
  }
  bool engaged() const { return sup.engaged(); }
};

}  // namespace cahsor::daemon::test
