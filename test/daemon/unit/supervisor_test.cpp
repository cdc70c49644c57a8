// Supervisor state machine with simulated time (ManualClock): every transition and every
// stale/fault case. No threads, no sleeps.
#include <catch2/catch.hpp>

#include <chrono>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/supervisor.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {

SupervisorConfig config() {
  SupervisorConfig c;
  c.limits.max_speed_fwd_mps = 2.0;
  c.limits.max_speed_rev_mps = 0.5;
  c.limits.max_accel_mps2 = 5.0;
  c.limits.max_decel_mps2 = 5.0;
  c.limits.max_jerk_mps3 = 1000.0;
  c.limits.stop_decel_mps2 = 5.0;
  c.imu = {true, true, 50ms};
  c.gps = {true, false, 500ms};
  c.camera = {true, false, 300ms};
  c.imu_stale_cap_mps = 1.0;
  c.camera_stale_cap_mps = 0.8;
  return c;
}

// A simulated vehicle + sensors + human around one Supervisor.
struct Rig {
  ManualClock clock;
  Supervisor sup;
  SupervisorInputs in;
  bool human_live = true, imu_live = true, gps_live = true, camera_live = true, vehicle_live = true;
  bool follow = true;  // the simulated vehicle does what 0x111 says
  int enables = 0, motions = 0;
  TickResult last;

  explicit Rig(const SupervisorConfig& c = config()) : sup(c) {
    in.human.engage = false;
    in.vehicle.control_mode = 0;
  }
  TickResult step() {
    clock.advance(20ms);
    const MonoTime now = clock.now();
    in.now = now;
    if (human_live) in.human.t = now, ++in.human.seq;
    if (imu_live) in.sensors.imu = now;
    if (gps_live) in.sensors.gps = now;
    if (camera_live) in.sensors.camera = now;
    if (vehicle_live) in.vehicle.motion_t = in.vehicle.system_t = now;
    last = sup.tick(in);
    if (last.send_enable) ++enables, in.vehicle.control_mode = 1;
    if (last.send_motion) {
      ++motions;
      if (follow) in.vehicle.linear_velocity_mps = last.motion.speed_mps;
    }
    return last;
  }
  void steps(int n) {
    for (int i = 0; i < n; ++i)
      step();
  }
  void to_ready() {
    step();  // boot -> waiting
    step();  // waiting -> ready
    REQUIRE(sup.state() == State::Ready);
  }
  void to_active() {
    to_ready();
    in.human.engage = false;
    step();
    in.human.engage = true;
    step();
    REQUIRE(sup.state() == State::Active);
  }
  void drive(double v) {
    in.human.speed_mps = v;
    steps(30);
  }
};

}  // namespace

TEST_CASE("Supervisor: silent at boot and while waiting for sensors") {
  Rig r;
  r.vehicle_live = false;
  auto t = r.step();
  CHECK(t.state == State::WaitingForSensors);
  CHECK(t.state_changed);
  CHECK(t.transition.code == ReasonCode::Booted);
  r.steps(20);
  CHECK(r.sup.state() == State::WaitingForSensors);
  CHECK(r.enables == 0);
  CHECK(r.motions == 0);
  const Detection d = r.sup.detect(r.in);
  CHECK(d.not_ready.code == ReasonCode::FeedbackLost);
  CHECK(d.not_ready.view() == "no vehicle feedback yet");
}

TEST_CASE("Supervisor: a required sensor missing keeps it waiting; an optional one does not") {
  Rig r;
  r.imu_live = false;  // required
  r.steps(5);
  CHECK(r.sup.state() == State::WaitingForSensors);
  CHECK(r.sup.detect(r.in).not_ready.code == ReasonCode::ImuStale);
  CHECK(r.enables == 0);
  Rig g;
  g.gps_live = false;
  g.camera_live = false;  // optional
  g.steps(2);
  CHECK(g.sup.state() == State::Ready);
}

TEST_CASE("Supervisor: 0x421 once when healthy, then 0x111 every tick, zero until engaged") {
  Rig r;
  r.step();
  auto t = r.step();
  CHECK(t.state == State::Ready);
  CHECK(t.transition.code == ReasonCode::SensorsOk);
  CHECK(t.send_enable);
  CHECK(t.send_motion);
  CHECK(t.motion == Command{});
  r.in.human.speed_mps = 1.0;  // not engaged: ignored
  r.steps(50);
  CHECK(r.enables == 1);
  CHECK(r.motions == 51);
  CHECK(r.last.motion.speed_mps == 0.0);
}

TEST_CASE("Supervisor: 0x421 is repeated while the vehicle is not in CAN mode") {
  Rig r;
  r.to_ready();
  r.in.vehicle.control_mode = 3;  // RC took over
  const int before = r.enables;
  // enable_retry = 1 s = 50 ticks; keep it out of CAN mode by resetting after each enable.
  for (int i = 0; i < 120; ++i) {
    r.step();
    r.in.vehicle.control_mode = 3;
  }
  CHECK(r.enables - before == 2);
  CHECK((r.last.flags & flag_bit(Flag::VehicleNotCanMode)) != 0);
  CHECK(r.sup.state() == State::WaitingForSensors);  // cannot be ready without CAN mode
}

TEST_CASE("Supervisor: engage needs a rising edge") {
  Rig r;
  r.in.human.engage = true;  // held from the start: no edge
  r.to_ready();
  r.steps(20);
  CHECK(r.sup.state() == State::Ready);
  r.in.human.engage = false;
  r.step();
  CHECK(r.sup.state() == State::Ready);
  r.in.human.engage = true;
  auto t = r.step();
  CHECK(t.state == State::Active);
  CHECK(t.transition.code == ReasonCode::EngageEdge);
}

TEST_CASE("Supervisor: active passes the human command through the envelope") {
  Rig r;
  r.to_active();
  r.drive(1.5);
  CHECK(r.last.motion.speed_mps == Approx(1.5));
  r.in.human.speed_mps = 3.0;
  r.steps(30);
  CHECK(r.last.motion.speed_mps == Approx(2.0));
  CHECK(r.last.clamps.contains(ReasonCode::ClampSpeed));
}

TEST_CASE("Supervisor: human input stale -> controlled stop -> ready, re-engage needs a new edge") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.human_live = false;
  r.steps(5);  // 100 ms timeout: the 6th tick after the last sample is stale
  CHECK(r.sup.state() == State::Active);
  auto t = r.step();
  CHECK(t.state == State::ControlledStop);
  CHECK(t.transition.code == ReasonCode::HumanStale);
  CHECK(t.motion.speed_mps < 1.0);
  r.steps(20);
  CHECK(r.sup.state() == State::Ready);
  CHECK(r.sup.last_transition().code == ReasonCode::StopComplete);
  CHECK(r.last.motion.speed_mps == 0.0);
  // The human comes back with engage still held: no edge, stays READY.
  r.human_live = true;
  r.steps(10);
  CHECK(r.sup.state() == State::Ready);
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;
  r.step();
  CHECK(r.sup.state() == State::Active);
}

TEST_CASE("Supervisor: releasing engage stops under control") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.human.engage = false;
  auto t = r.step();
  CHECK(t.state == State::ControlledStop);
  CHECK(t.transition.code == ReasonCode::Disengage);
  // Ramps down at the stop deceleration (5 m/s2 = 0.1 per frame), never jumps.
  CHECK(t.motion.speed_mps == Approx(0.9));
  r.steps(15);
  CHECK(r.sup.state() == State::Ready);
}

TEST_CASE("Supervisor: controlled stop waits for the measured standstill") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.follow = false;  // the vehicle keeps rolling
  r.in.human.engage = false;
  r.steps(40);
  CHECK(r.sup.state() == State::ControlledStop);
  CHECK(r.last.motion.speed_mps == 0.0);
  r.in.vehicle.linear_velocity_mps = 0.01;
  r.step();
  CHECK(r.sup.state() == State::Ready);
}

TEST_CASE("Supervisor: IMU stale degrades VSI -> VS with a tighter cap, and recovers") {
  Rig r;
  r.to_active();
  r.drive(1.8);
  r.imu_live = false;  // 50 ms timeout: stale on the 3rd tick (60 ms)
  r.steps(2);
  CHECK(r.sup.state() == State::Active);
  auto t = r.step();
  CHECK(t.state == State::Degraded);
  CHECK(t.transition.code == ReasonCode::ImuStale);
  CHECK(t.representation == Representation::Vs);
  CHECK(t.speed_cap_mps == Approx(1.0));
  r.steps(30);
  CHECK(r.last.motion.speed_mps == Approx(1.0));
  CHECK(r.last.clamps.contains(ReasonCode::ClampSpeedCap));
  r.imu_live = true;
  t = r.step();
  CHECK(t.state == State::Active);
  CHECK(t.transition.code == ReasonCode::Recovered);
  CHECK(t.representation == Representation::Vsi);
}

TEST_CASE("Supervisor: camera stale degrades VSI -> I; both stale -> no representation") {
  Rig r;
  r.to_active();
  r.camera_live = false;
  r.steps(16);
  CHECK(r.sup.state() == State::Degraded);
  CHECK(r.last.representation == Representation::I);
  CHECK(r.last.speed_cap_mps == Approx(0.8));
  r.imu_live = false;
  r.steps(4);
  CHECK(r.last.representation == Representation::None);
  CHECK(r.last.speed_cap_mps == Approx(0.5));
}

TEST_CASE("Supervisor: GPS stale only warns in shared control") {
  Rig r;
  r.to_active();
  r.gps_live = false;
  r.steps(30);
  CHECK(r.sup.state() == State::Active);
  CHECK((r.last.flags & flag_bit(Flag::GpsStale)) != 0);
  CHECK(r.last.action == Action::Warn);
  CHECK(r.last.active.contains(ReasonCode::GpsStale));
}

TEST_CASE("Supervisor: vehicle fault bits -> fault, stop, report; clears after the hold") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;  // steering motor driver comm fault
  auto t = r.step();
  CHECK(t.state == State::Fault);
  CHECK(t.transition.code == ReasonCode::VehicleFault);
  CHECK(t.transition.view() == "vehicle state 0, error code 0x0008");
  CHECK(t.motion.speed_mps == Approx(0.9));  // controlled ramp to zero
  r.steps(60);
  CHECK(r.sup.state() == State::Fault);
  CHECK(r.last.motion.speed_mps == 0.0);
  r.in.vehicle.error_code = 0;
  r.step();  // clearing starts
  r.steps(49);
  CHECK(r.sup.state() == State::Fault);
  r.step();
  CHECK(r.sup.state() == State::WaitingForSensors);
  CHECK(r.sup.last_transition().code == ReasonCode::Recovered);
  r.step();
  CHECK(r.sup.state() == State::Ready);
}

TEST_CASE("Supervisor: error bits outside the fault mask are not a fault") {
  Rig r;
  r.to_active();
  r.in.vehicle.error_code = 0x1000;  // host comm timeout (Hunter 2.0), expected before we send
  r.steps(5);
  CHECK(r.sup.state() == State::Active);
}

TEST_CASE("Supervisor: e-stop and vehicle exception state are faults") {
  Rig r;
  r.to_active();
  r.in.vehicle.vehicle_state = 1;
  CHECK(r.step().state == State::Fault);
  CHECK((r.last.flags & flag_bit(Flag::VehicleEstop)) != 0);
  Rig x;
  x.to_active();
  x.in.vehicle.vehicle_state = 2;
  CHECK(x.step().state == State::Fault);
  CHECK((x.last.flags & flag_bit(Flag::VehicleFault)) != 0);
}

TEST_CASE("Supervisor: lost vehicle feedback -> fault") {
  Rig r;
  r.to_active();
  r.drive(0.5);
  r.vehicle_live = false;
  r.steps(5);
  CHECK(r.sup.state() == State::Active);
  auto t = r.step();
  CHECK(t.state == State::Fault);
  CHECK(t.transition.code == ReasonCode::FeedbackLost);
}

TEST_CASE("Supervisor: bus-off -> fault; error-passive -> controlled stop") {
  Rig r;
  r.to_active();
  r.in.bus_state = 3;
  auto t = r.step();
  CHECK(t.state == State::Fault);
  CHECK(t.transition.code == ReasonCode::BusOff);
  Rig p;
  p.to_active();
  p.in.bus_state = 2;
  t = p.step();
  CHECK(t.state == State::ControlledStop);
  CHECK(t.transition.code == ReasonCode::BusErrorPassive);
  p.steps(5);
  CHECK(p.sup.state() == State::WaitingForSensors);  // stopped, but not ready while passive
  p.in.bus_state = 0;
  p.step();
  CHECK(p.sup.state() == State::Ready);
}

TEST_CASE("Supervisor: CAN transmit down -> fault") {
  Rig r;
  r.to_active();
  r.in.tx_down = true;
  CHECK(r.step().state == State::Fault);
  CHECK(r.last.transition.code == ReasonCode::CanTxDown);
}

TEST_CASE("Supervisor: a stalled critical thread -> controlled stop") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.stalled_threads = 0x4;
  auto t = r.step();
  CHECK(t.state == State::ControlledStop);
  CHECK(t.transition.code == ReasonCode::ThreadStall);
  r.steps(20);
  CHECK(r.last.motion.speed_mps == 0.0);
  CHECK(r.sup.state() == State::WaitingForSensors);
}

TEST_CASE("Supervisor: the most severe action wins") {
  Rig r;
  r.to_active();
  r.imu_live = false;    // speed limit
  r.human_live = false;  // controlled stop
  r.in.bus_state = 3;    // fault
  r.steps(6);
  CHECK(r.sup.state() == State::Fault);
  CHECK(r.last.action == Action::Fault);
  CHECK(r.last.active.contains(ReasonCode::ImuStale));
  CHECK(r.last.active.contains(ReasonCode::HumanStale));
  CHECK(r.last.active.contains(ReasonCode::BusOff));
}

TEST_CASE("Supervisor: ready falls back to waiting when a required sensor goes stale") {
  Rig r;
  r.to_ready();
  r.imu_live = false;
  r.steps(2);
  CHECK(r.sup.state() == State::Ready);
  auto t = r.step();
  CHECK(t.state == State::WaitingForSensors);
  CHECK(t.transition.code == ReasonCode::ImuStale);
  CHECK(t.send_motion);  // still holding the vehicle with zero commands
  CHECK(t.motion.speed_mps == 0.0);
}

TEST_CASE("Supervisor: the policy table") {
  const SupervisorConfig c = config();
  CHECK(Supervisor::action_for(Flag::HumanStale, c) == Action::ControlledStop);
  CHECK(Supervisor::action_for(Flag::ImuStale, c) == Action::SpeedLimit);
  CHECK(Supervisor::action_for(Flag::CameraStale, c) == Action::SpeedLimit);
  CHECK(Supervisor::action_for(Flag::GpsStale, c) == Action::Warn);
  CHECK(Supervisor::action_for(Flag::FeedbackLost, c) == Action::Fault);
  CHECK(Supervisor::action_for(Flag::VehicleFault, c) == Action::Fault);
  CHECK(Supervisor::action_for(Flag::VehicleEstop, c) == Action::Fault);
  CHECK(Supervisor::action_for(Flag::BusOff, c) == Action::Fault);
  CHECK(Supervisor::action_for(Flag::BusErrorPassive, c) == Action::ControlledStop);
  CHECK(Supervisor::action_for(Flag::CanTxDown, c) == Action::Fault);
  CHECK(Supervisor::action_for(Flag::ThreadStall, c) == Action::ControlledStop);
  CHECK(Supervisor::action_for(Flag::VehicleNotCanMode, c) == Action::ControlledStop);
  SupervisorConfig g = c;
  g.gps_stale_cap_mps = 1.2;
  CHECK(Supervisor::action_for(Flag::GpsStale, g) == Action::SpeedLimit);
}

TEST_CASE("Supervisor: a CommandFilter runs before the envelope") {
  struct Halve final : CommandFilter {
    int resets = 0;
    const char* name() const noexcept override { return "halve"; }
    Command filter(const Command& d, const FilterContext&, ClampReasons&) noexcept override {
      return {d.speed_mps / 2, d.steering_rad};
    }
    void reset(const Command&) noexcept override { ++resets; }
  } halve;
  CommandFilter* const chain[] = {&halve};
  Rig r;
  r.sup.set_filters(chain);
  r.to_active();
  CHECK(halve.resets == 1);
  r.drive(1.6);
  CHECK(r.last.motion.speed_mps == Approx(0.8));
}

TEST_CASE("Supervisor: shutdown stops under control and never engages") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.shutdown = true;
  auto t = r.step();
  CHECK(t.state == State::ControlledStop);
  CHECK(t.transition.code == ReasonCode::Shutdown);
  r.steps(20);
  CHECK(r.sup.state() == State::Ready);
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;
  r.steps(3);
  CHECK(r.sup.state() == State::Ready);
}

TEST_CASE("Supervisor: a feedback frame not seen yet keeps it waiting, it is not a fault") {
  Rig r;
  r.vehicle_live = false;
  r.step();
  for (int i = 0; i < 30; ++i) {  // 0x221 arrives, 0x211 not yet
    r.in.vehicle.motion_t = r.clock.now();
    r.step();
  }
  CHECK(r.sup.state() == State::WaitingForSensors);
  CHECK((r.last.flags & flag_bit(Flag::FeedbackLost)) == 0);
}
