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
    REQUIRE(sup.state() == State::kReady);
  }
  void to_active() {
    to_ready();
    in.human.engage = false;
    step();
    in.human.engage = true;
    step();
    REQUIRE(sup.state() == State::kActive);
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
  CHECK(t.state == State::kWaitingForSensors);
  CHECK(t.state_changed);
  CHECK(t.transition.code == ReasonCode::kBooted);
  r.steps(20);
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK(r.enables == 0);
  CHECK(r.motions == 0);
  const Detection d = r.sup.detect(r.in);
  CHECK(d.not_ready.code == ReasonCode::kFeedbackLost);
  CHECK(d.not_ready.view() == "no vehicle feedback yet");
}

TEST_CASE("Supervisor: a required sensor missing keeps it waiting; an optional one does not") {
  Rig r;
  r.imu_live = false;  // required
  r.steps(5);
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK(r.sup.detect(r.in).not_ready.code == ReasonCode::kImuStale);
  CHECK(r.enables == 0);
  Rig g;
  g.gps_live = false;
  g.camera_live = false;  // optional
  g.steps(2);
  CHECK(g.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: 0x421 once when healthy, then 0x111 every tick, zero until engaged") {
  Rig r;
  r.step();
  auto t = r.step();
  CHECK(t.state == State::kReady);
  CHECK(t.transition.code == ReasonCode::kSensorsOk);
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
  CHECK((r.last.flags & flag_bit(Flag::kVehicleNotCanMode)) != 0);
  CHECK(r.sup.state() == State::kWaitingForSensors);  // cannot be ready without CAN mode
}

TEST_CASE("Supervisor: engage needs a rising edge") {
  Rig r;
  r.in.human.engage = true;  // held from the start: no edge
  r.to_ready();
  r.steps(20);
  CHECK(r.sup.state() == State::kReady);
  r.in.human.engage = false;
  r.step();
  CHECK(r.sup.state() == State::kReady);
  r.in.human.engage = true;
  auto t = r.step();
  CHECK(t.state == State::kActive);
  CHECK(t.transition.code == ReasonCode::kEngageEdge);
}

TEST_CASE("Supervisor: active passes the human command through the envelope") {
  Rig r;
  r.to_active();
  r.drive(1.5);
  CHECK(r.last.motion.speed_mps == Approx(1.5));
  r.in.human.speed_mps = 3.0;
  r.steps(30);
  CHECK(r.last.motion.speed_mps == Approx(2.0));
  CHECK(r.last.clamps.contains(ReasonCode::kClampSpeed));
}

TEST_CASE("Supervisor: human input stale -> controlled stop -> ready, re-engage needs a new edge") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.human_live = false;
  r.steps(5);  // 100 ms timeout: the 6th tick after the last sample is stale
  CHECK(r.sup.state() == State::kActive);
  auto t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kHumanStale);
  CHECK(t.motion.speed_mps < 1.0);
  r.steps(20);
  CHECK(r.sup.state() == State::kReady);
  CHECK(r.sup.last_transition().code == ReasonCode::kStopComplete);
  CHECK(r.last.motion.speed_mps == 0.0);
  // The human comes back with engage still held: no edge, stays READY.
  r.human_live = true;
  r.steps(10);
  CHECK(r.sup.state() == State::kReady);
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;
  r.step();
  CHECK(r.sup.state() == State::kActive);
}

TEST_CASE("Supervisor: releasing engage stops under control") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.human.engage = false;
  auto t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kDisengage);
  // Ramps down at the stop deceleration (5 m/s2 = 0.1 per frame), never jumps.
  CHECK(t.motion.speed_mps == Approx(0.9));
  r.steps(15);
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: controlled stop waits for the measured standstill") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.follow = false;  // the vehicle keeps rolling
  r.in.human.engage = false;
  r.steps(40);
  CHECK(r.sup.state() == State::kControlledStop);
  CHECK(r.last.motion.speed_mps == 0.0);
  r.in.vehicle.linear_velocity_mps = 0.01;
  r.step();
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: IMU stale degrades VSI -> VS with a tighter cap, and recovers") {
  Rig r;
  r.to_active();
  r.drive(1.8);
  r.imu_live = false;  // 50 ms timeout: stale on the 3rd tick (60 ms)
  r.steps(2);
  CHECK(r.sup.state() == State::kActive);
  auto t = r.step();
  CHECK(t.state == State::kDegraded);
  CHECK(t.transition.code == ReasonCode::kImuStale);
  CHECK(t.representation == Representation::kVs);
  CHECK(t.speed_cap_mps == Approx(1.0));
  r.steps(30);
  CHECK(r.last.motion.speed_mps == Approx(1.0));
  CHECK(r.last.clamps.contains(ReasonCode::kClampSpeedCap));
  r.imu_live = true;
  t = r.step();
  CHECK(t.state == State::kActive);
  CHECK(t.transition.code == ReasonCode::kRecovered);
  CHECK(t.representation == Representation::kVsi);
}

TEST_CASE("Supervisor: camera stale degrades VSI -> I; both stale -> no representation") {
  Rig r;
  r.to_active();
  r.camera_live = false;
  r.steps(16);
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.last.representation == Representation::kI);
  CHECK(r.last.speed_cap_mps == Approx(0.8));
  r.imu_live = false;
  r.steps(4);
  CHECK(r.last.representation == Representation::kNone);
  CHECK(r.last.speed_cap_mps == Approx(0.5));
}

TEST_CASE("Supervisor: GPS stale only warns in shared control") {
  Rig r;
  r.to_active();
  r.gps_live = false;
  r.steps(30);
  CHECK(r.sup.state() == State::kActive);
  CHECK((r.last.flags & flag_bit(Flag::kGpsStale)) != 0);
  CHECK(r.last.action == Action::kWarn);
  CHECK(r.last.active.contains(ReasonCode::kGpsStale));
}

TEST_CASE("Supervisor: vehicle fault bits -> fault, stop, report; clears after the hold") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;  // steering motor driver comm fault
  auto t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.code == ReasonCode::kVehicleFault);
  CHECK(t.transition.view() == "vehicle state 0, error code 0x0008");
  CHECK(t.motion.speed_mps == Approx(0.9));  // controlled ramp to zero
  r.steps(60);
  CHECK(r.sup.state() == State::kFault);
  CHECK(r.last.motion.speed_mps == 0.0);
  r.in.vehicle.error_code = 0;
  r.step();  // clearing starts
  r.steps(49);
  CHECK(r.sup.state() == State::kFault);
  r.step();
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK(r.sup.last_transition().code == ReasonCode::kRecovered);
  r.step();
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: error bits outside the fault mask are not a fault") {
  Rig r;
  r.to_active();
  r.in.vehicle.error_code = 0x1000;  // host comm timeout (Hunter 2.0), expected before we send
  r.steps(5);
  CHECK(r.sup.state() == State::kActive);
}

TEST_CASE("Supervisor: e-stop and vehicle exception state are faults") {
  Rig r;
  r.to_active();
  r.in.vehicle.vehicle_state = 1;
  CHECK(r.step().state == State::kFault);
  CHECK((r.last.flags & flag_bit(Flag::kVehicleEstop)) != 0);
  Rig x;
  x.to_active();
  x.in.vehicle.vehicle_state = 2;
  CHECK(x.step().state == State::kFault);
  CHECK((x.last.flags & flag_bit(Flag::kVehicleFault)) != 0);
}

TEST_CASE("Supervisor: lost vehicle feedback -> fault") {
  Rig r;
  r.to_active();
  r.drive(0.5);
  r.vehicle_live = false;
  r.steps(5);
  CHECK(r.sup.state() == State::kActive);
  auto t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.code == ReasonCode::kFeedbackLost);
}

TEST_CASE("Supervisor: bus-off -> fault; error-passive -> controlled stop") {
  Rig r;
  r.to_active();
  r.in.bus_state = 3;
  auto t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.code == ReasonCode::kBusOff);
  Rig p;
  p.to_active();
  p.in.bus_state = 2;
  t = p.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kBusErrorPassive);
  p.steps(5);
  CHECK(p.sup.state() == State::kWaitingForSensors);  // stopped, but not ready while passive
  p.in.bus_state = 0;
  p.step();
  CHECK(p.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: CAN transmit down -> fault") {
  Rig r;
  r.to_active();
  r.in.tx_down = true;
  CHECK(r.step().state == State::kFault);
  CHECK(r.last.transition.code == ReasonCode::kCanTxDown);
}

TEST_CASE("Supervisor: a stalled critical thread -> controlled stop") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.stalled_threads = 0x4;
  auto t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kThreadStall);
  r.steps(20);
  CHECK(r.last.motion.speed_mps == 0.0);
  CHECK(r.sup.state() == State::kWaitingForSensors);
}

TEST_CASE("Supervisor: the most severe action wins") {
  Rig r;
  r.to_active();
  r.imu_live = false;    // speed limit
  r.human_live = false;  // controlled stop
  r.in.bus_state = 3;    // fault
  r.steps(6);
  CHECK(r.sup.state() == State::kFault);
  CHECK(r.last.action == Action::kFault);
  CHECK(r.last.active.contains(ReasonCode::kImuStale));
  CHECK(r.last.active.contains(ReasonCode::kHumanStale));
  CHECK(r.last.active.contains(ReasonCode::kBusOff));
}

TEST_CASE("Supervisor: ready falls back to waiting when a required sensor goes stale") {
  Rig r;
  r.to_ready();
  r.imu_live = false;
  r.steps(2);
  CHECK(r.sup.state() == State::kReady);
  auto t = r.step();
  CHECK(t.state == State::kWaitingForSensors);
  CHECK(t.transition.code == ReasonCode::kImuStale);
  CHECK(t.send_motion);  // still holding the vehicle with zero commands
  CHECK(t.motion.speed_mps == 0.0);
}

TEST_CASE("Supervisor: the policy table") {
  const SupervisorConfig c = config();
  CHECK(Supervisor::action_for(Flag::kHumanStale, c) == Action::kControlledStop);
  CHECK(Supervisor::action_for(Flag::kImuStale, c) == Action::kSpeedLimit);
  CHECK(Supervisor::action_for(Flag::kCameraStale, c) == Action::kSpeedLimit);
  CHECK(Supervisor::action_for(Flag::kGpsStale, c) == Action::kWarn);
  CHECK(Supervisor::action_for(Flag::kFeedbackLost, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kVehicleFault, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kVehicleEstop, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kBusOff, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kBusErrorPassive, c) == Action::kControlledStop);
  CHECK(Supervisor::action_for(Flag::kCanTxDown, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kThreadStall, c) == Action::kControlledStop);
  CHECK(Supervisor::action_for(Flag::kVehicleNotCanMode, c) == Action::kControlledStop);
  SupervisorConfig g = c;
  g.gps_stale_cap_mps = 1.2;
  CHECK(Supervisor::action_for(Flag::kGpsStale, g) == Action::kSpeedLimit);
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
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kShutdown);
  r.steps(20);
  CHECK(r.sup.state() == State::kReady);
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;
  r.steps(3);
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: a feedback frame not seen yet keeps it waiting, it is not a fault") {
  Rig r;
  r.vehicle_live = false;
  r.step();
  for (int i = 0; i < 30; ++i) {  // 0x221 arrives, 0x211 not yet
    r.in.vehicle.motion_t = r.clock.now();
    r.step();
  }
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK((r.last.flags & flag_bit(Flag::kFeedbackLost)) == 0);
}

// ---- operator fault clear (0x441) ----
namespace {
// ACTIVE at 1 m/s, then the vehicle latches error 0x0008: FAULT, ramping down.
void latch_fault(Rig& r) {
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;
  r.step();
  REQUIRE(r.sup.state() == State::kFault);
}
TickResult request(Rig& r, FaultClearSource src = FaultClearSource::kLcm) {
  r.in.fault_clear_request = src;
  const TickResult t = r.step();
  r.in.fault_clear_request = FaultClearSource::kNone;
  return t;
}
}  // namespace

TEST_CASE("Supervisor fault clear: refused while the vehicle is still moving") {
  Rig r;
  latch_fault(r);
  const TickResult t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearRefused);
  CHECK_THAT(std::string(t.fault_clear.view()),
             Catch::Matchers::StartsWith("fault clear (LCM) refused: vehicle moving"));
  CHECK(r.sup.state() == State::kFault);
}

TEST_CASE("Supervisor fault clear: at standstill in FAULT one 0x441, then the answer") {
  Rig r;
  latch_fault(r);
  r.steps(60);  // ramped down to standstill; the vehicle keeps reporting 0x0008 (latched)
  REQUIRE(r.in.vehicle.linear_velocity_mps == 0.0);
  REQUIRE(r.sup.state() == State::kFault);
  r.vehicle_live = false;  // hold the feedback: the answer is the next 0x211
  TickResult t = request(r, FaultClearSource::kRc);
  CHECK(t.send_fault_clear);
  CHECK(t.fault_clear_code == 0x00);
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearSent);
  CHECK(t.fault_clear.view() ==
        "fault clear (RC): 0x441 code 0x00 at standstill, vehicle state 0, error code 0x0008");
  CHECK(t.send_motion);  // zero commands continue
  CHECK(t.motion.speed_mps == 0.0);
  // A second request before the vehicle answered: refused, nothing sent.
  t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearRefused);
  CHECK_THAT(std::string(t.fault_clear.view()), Catch::Matchers::Contains("no answer yet"));
  // The vehicle clears its latch: the next 0x211 says so, and FAULT clears after the hold.
  r.vehicle_live = true;
  r.in.vehicle.error_code = 0;
  t = r.step();
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearDone);
  CHECK_FALSE(t.send_fault_clear);
  r.steps(50);
  CHECK(r.sup.state() == State::kWaitingForSensors);
  r.step();
  CHECK(r.sup.state() == State::kReady);
  // Engaged again only on a new edge (the human still holds engage).
  r.steps(5);
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Supervisor fault clear: the vehicle still reporting the fault afterwards is reported") {
  Rig r;
  latch_fault(r);
  r.steps(60);
  r.vehicle_live = false;
  REQUIRE(request(r).send_fault_clear);
  r.vehicle_live = true;  // answers, bits still set: the cause is still there
  const TickResult t = r.step();
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearFailed);
  CHECK(t.fault_clear.view() ==
        "vehicle still reports state 0, error code 0x0008 after the fault clear");
  r.steps(60);
  CHECK(r.sup.state() == State::kFault);
  // Answered: a new request may go out (no retry wait needed).
  CHECK(request(r).send_fault_clear);
  // Otherwise a retry waits fault_clear_retry (1 s) without an answer.
  r.vehicle_live = false;
  r.steps(40);
  CHECK_FALSE(request(r).send_fault_clear);
  r.steps(10);
  CHECK_FALSE(r.last.send_fault_clear);
}

TEST_CASE("Supervisor fault clear: refused outside FAULT / CONTROLLED_STOP") {
  Rig r;
  r.to_ready();
  r.in.vehicle.error_code = 0x0004;  // RC signal loss: outside the fault mask, latched
  TickResult t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() ==
        "fault clear (LCM) refused: state ready (only in fault or controlled stop)");
  r.to_active();
  t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK_THAT(std::string(t.fault_clear.view()), Catch::Matchers::Contains("state active"));
}

TEST_CASE("Supervisor fault clear: refused while a cause the daemon sees is present") {
  Rig r;
  latch_fault(r);
  r.steps(60);
  r.in.bus_state = 3;  // bus-off
  TickResult t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() ==
        "fault clear (LCM) refused: fault cause still present: CAN bus-off");
  r.in.bus_state = 0;
  r.in.vehicle.vehicle_state = 1;  // e-stop pressed: released by hand, never by a frame
  t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() ==
        "fault clear (LCM) refused: fault cause still present: vehicle reports e-stop");
  r.in.vehicle.vehicle_state = 0;
  r.vehicle_live = false;
  r.steps(30);  // 0x221/0x211 stale
  t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() == "fault clear (LCM) refused: vehicle feedback is not fresh");
}

TEST_CASE("Supervisor fault clear: judged in controlled stop too; nothing to clear is refused") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.human_live = false;  // -> controlled stop, ramping down
  r.steps(10);
  REQUIRE(r.sup.state() == State::kControlledStop);
  TickResult t = request(r);  // a valid state for it, but still moving
  CHECK_THAT(std::string(t.fault_clear.view()), Catch::Matchers::Contains("vehicle moving"));
  // In FAULT at standstill, but the vehicle no longer reports anything latched.
  Rig q;
  latch_fault(q);
  q.steps(60);
  q.in.vehicle.error_code = 0;  // cleared by itself: nothing latched any more
  t = request(q);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() == "fault clear (LCM) refused: vehicle reports no fault to clear");
}
