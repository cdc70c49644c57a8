// Supervisor state machine with simulated time and a lagging simulated vehicle (rig.hpp): every
// transition, every stale/fault case, and the defects of the safety review (each case named
// after the scenario it reproduces). No threads, no sleeps.
#include <catch2/catch.hpp>

#include <string>

#include "rig.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace cahsor::daemon::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

TEST_CASE("Supervisor: silent at boot and while waiting for sensors") {
  Rig r;
  r.vehicle_live = false;
  auto t = r.step();
  CHECK(t.state == State::kWaitingForSensors);
  CHECK(t.state_changed);
  CHECK(t.transition.code == ReasonCode::kBooted);
  r.steps(20);
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK(r.enables_sent == 0);
  CHECK(r.sent.empty());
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
  CHECK(r.enables_sent == 0);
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
  r.in.human.command.speed_mps = 1.0;  // not engaged: ignored
  r.steps(50);
  CHECK(r.enables_sent == 1);
  CHECK(r.sent.size() == 51);
  CHECK(r.last.motion.speed_mps == 0.0);
}

TEST_CASE("Supervisor: the first 0x111 starts from the measured steering angle") {
  Rig r;
  r.car.steer = 0.3;  // the wheel is turned when the daemon starts
  r.step();
  const TickResult t = r.step();
  REQUIRE(t.send_motion);
  // Centring at the rate limit (1 rad/s = 0.02 per frame) from where the wheel is.
  CHECK(t.motion.steer_rad == Approx(0.28));
}

TEST_CASE("Supervisor: 0x421 is repeated only in READY while the vehicle is not in CAN mode") {
  Rig r;
  r.car.accepts_enable = false;  // the vehicle stays in standby
  r.step();
  r.step();
  REQUIRE(r.sup.state() == State::kReady);
  r.steps(120);  // enable_retry = 1 s = 50 ticks
  CHECK(r.enables_sent == 3);
  CHECK(r.last.active.contains(ReasonCode::kVehicleNotCanMode));
  CHECK(r.last.action == Action::kWarn);
  CHECK(r.sup.state() == State::kReady);  // still healthy; only engagement is refused
}

TEST_CASE("Supervisor: engage needs a release then a press, both in READY") {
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
  CHECK_THAT(std::string(t.transition.view()),
             StartsWith("engaged: engage released then pressed in ready"));
}

TEST_CASE("Defect 1, scenario 1: a release -> press made during FAULT never engages later") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;  // vehicle fault while driving
  r.step();
  REQUIRE(r.sup.state() == State::kFault);
  // During FAULT the operator releases and presses the deadman and holds full throttle.
  r.in.human.engage = false;
  r.steps(3);
  r.in.human.engage = true;
  r.in.human.command.speed_mps = 2.0;
  r.steps(60);
  REQUIRE(r.sup.state() == State::kFault);
  r.in.vehicle.error_code = 0;  // the fault clears
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  // Nobody touches the controls: the vehicle stays where it is.
  r.steps(200);
  CHECK(r.sup.state() == State::kReady);
  CHECK(r.last.motion.speed_mps == 0.0);
  CHECK(std::abs(r.car.v) < 0.01);
  // Only a new release -> press in READY engages.
  r.engage();
  CHECK(r.sup.state() == State::kActive);
}

TEST_CASE("Defect 1: an edge seen in WAITING or CONTROLLED_STOP is forgotten") {
  Rig r;
  r.imu_live = false;  // waiting for the IMU
  r.steps(3);
  REQUIRE(r.sup.state() == State::kWaitingForSensors);
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;  // press while waiting, held
  r.step();
  r.imu_live = true;
  r.steps(100);
  CHECK(r.sup.state() == State::kReady);
  // And in a controlled stop.
  r.engage();
  REQUIRE(r.sup.state() == State::kActive);
  r.drive(1.0);
  r.in.stalled_threads = 1;  // controlled stop
  r.step();
  REQUIRE(r.sup.state() == State::kControlledStop);
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;  // release -> press during the stop
  r.step();
  r.in.stalled_threads = 0;
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  r.steps(100);
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Defect 1, scenario 2: a 40 ms deadman bounce stops and never re-engages by itself") {
  Rig r;
  r.to_active();
  r.drive(1.5);
  r.in.human.engage = false;  // bounce: two frames released
  r.steps(2);
  r.in.human.engage = true;
  REQUIRE(r.sup.state() == State::kControlledStop);
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  r.steps(200);
  CHECK(r.sup.state() == State::kReady);
  CHECK(r.last.motion.speed_mps == 0.0);
}

TEST_CASE("Defect 2: no engagement until the vehicle reports CAN mode") {
  Rig r;
  r.car.accepts_enable = false;  // stays in standby after the first 0x421
  r.step();
  r.step();
  r.in.human.command.speed_mps = 1.4;
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;
  const TickResult t = r.step();
  CHECK(t.state == State::kReady);
  CHECK(t.engage_refused.code == ReasonCode::kEngageRefused);
  CHECK(t.engage_refused.view() == "engage refused: vehicle in standby mode (0x00), not CAN");
  r.steps(100);
  CHECK(r.sup.state() == State::kReady);
  for (const Command& c : r.sent)
    CHECK(c.speed_mps == 0.0);
  // The vehicle enters CAN mode later: the held press does not engage it.
  r.car.accepts_enable = true;
  r.steps(60);
  REQUIRE(r.car.mode == ControlMode::kCan);
  CHECK(r.sup.state() == State::kReady);
  r.engage();
  CHECK(r.sup.state() == State::kActive);
}

TEST_CASE("Defect 2: no 0x421 while engaged or stopping; an RC takeover stops and needs an edge") {
  Rig r;
  r.to_active();
  r.drive(1.4);
  const int enables = r.enables_sent;
  r.car.mode = ControlMode::kRc;  // the operator flips SWB: RC mode, and keeps driving
  const TickResult t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kRcOverride);
  CHECK_THAT(std::string(t.transition.view()), StartsWith("vehicle left CAN mode (rc, 0x03)"));
  r.steps(100);  // the RC operator drives on: our stop waits for a measured standstill
  CHECK(r.sup.state() == State::kControlledStop);
  CHECK(r.last.motion.speed_mps == 0.0);  // the ramp itself is done
  CHECK(r.enables_sent == enables);       // no 0x421 while stopping
  r.car.cmd = Command{};                  // the RC operator stops
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  r.steps(60);  // READY, at standstill, RC mode: 0x421 retries (the RC keeps priority)
  CHECK(r.enables_sent > enables);
  CHECK(r.car.mode == ControlMode::kRc);
  r.car.mode = ControlMode::kStandby;  // SWB back to command mode; the next 0x421 gives CAN mode
  r.steps(60);
  REQUIRE(r.car.mode == ControlMode::kCan);
  CHECK(r.sup.state() == State::kReady);  // deadman still held: no edge, no motion
  CHECK(r.last.motion.speed_mps == 0.0);
  r.engage();
  CHECK(r.sup.state() == State::kActive);
}

TEST_CASE("Defect 2: engaging continues from the measured speed and steering") {
  Rig r;
  r.to_ready();
  r.car.follow = false;
  r.car.v = 0.03;  // creeping (under standstill_mps), the wheel turned by hand
  r.car.steer = 0.1;
  r.in.human.command.speed_mps = 1.0;
  r.in.human.command.steer_rad = 0.1;
  r.engage();
  REQUIRE(r.sup.state() == State::kActive);
  // First moving frame: from 0.03 by at most max_accel * dt = 0.1; the wheel stays at 0.1.
  CHECK(r.last.motion.speed_mps == Approx(0.03 + 0.1).margin(1e-3));
  CHECK(r.last.motion.steer_rad == Approx(0.1).margin(1e-3));
}

TEST_CASE("Defect 2: a stop ramp starts from the measured speed when the vehicle is slower") {
  Rig r;
  r.to_active();
  r.drive(1.5);
  r.car.follow = false;
  r.car.v = 0.2;  // the vehicle is much slower than the 1.5 commanded (e.g. climbing, stuck)
  r.in.human.engage = false;
  const TickResult t = r.step();
  REQUIRE(t.state == State::kControlledStop);
  // From 0.2 (not 1.5) down at stop_decel: 0.2 - 5 * 0.02 = 0.1.
  CHECK(t.motion.speed_mps == Approx(0.1).margin(1e-9));
}

TEST_CASE("Stops: the whole ramp decelerates at stop_decel, never faster, wheel held") {
  for (const bool fault : {false, true}) {
    Rig r;
    r.to_active();
    r.in.human.command.steer_rad = 0.2;
    r.drive(2.0, 80);
    REQUIRE(r.car.v > 1.9);
    const std::size_t from = r.sent.size();
    const double steer = r.sent.back().steer_rad;
    if (fault)
      r.in.vehicle.error_code = 0x0008;
    else
      r.in.human.engage = false;
    REQUIRE(r.until([&] { return r.sent.back().speed_mps == 0.0; }, 200));
    const std::size_t to = r.sent.size();  // the ramp, up to its first zero frame
    REQUIRE(r.until([&] { return std::abs(r.car.v) < 0.01; }, 200));
    r.steps(2);
    const double per_frame = 5.0 * 0.02;
    int ramp_frames = 0;
    for (std::size_t i = from; i < to; ++i) {
      const double dv = r.sent[i - 1].speed_mps - r.sent[i].speed_mps;
      CHECK(dv <= per_frame + 1e-9);  // never faster than stop_decel
      CHECK(dv >= -1e-12);            // never rising
      CHECK(r.sent[i].steer_rad == steer);
      if (dv > 1e-9) ++ramp_frames;
    }
    // At stop_decel, not max_decel (2.5 m/s2 would take 40 frames from 2 m/s).
    CHECK(ramp_frames == 20);
    CHECK(r.sup.state() == (fault ? State::kFault : State::kReady));
  }
}

TEST_CASE("Supervisor: active passes the human command through the envelope") {
  Rig r;
  r.to_active();
  r.drive(1.5);
  CHECK(r.last.motion.speed_mps == Approx(1.5));
  CHECK(r.last.filtered.speed_mps == Approx(1.5));
  r.in.human.command.speed_mps = 3.0;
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
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  CHECK(r.sup.last_transition().code == ReasonCode::kStopComplete);
  CHECK(r.last.motion.speed_mps == 0.0);
  r.human_live = true;  // back with engage still held: no edge
  r.steps(10);
  CHECK(r.sup.state() == State::kReady);
  r.engage();
  CHECK(r.sup.state() == State::kActive);
}

TEST_CASE("Defect 3: with RC as the human, RC link loss (0x211) stops the vehicle") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = bridge::hunter::kSeErrRcCommLost;  // outside fault_mask
  const TickResult t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kHumanStale);
  CHECK(t.transition.view() == "RC link lost (0x211 error code 0x0004)");
  // Another human source does not care about the RC link.
  SupervisorConfig c = config();
  c.human_source = HumanSource::kGamepad;
  Rig g(c);
  g.to_active();
  g.in.vehicle.error_code = bridge::hunter::kSeErrRcCommLost;
  g.steps(5);
  CHECK(g.sup.state() == State::kActive);
}

TEST_CASE("Defect 3: a frozen RC rolling count is named when the human goes stale") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  // The CAN rx module stops refreshing the human on repeated counts and records why.
  r.human_live = false;
  for (int i = 0; i < 6; ++i) {
    r.in.vehicle.rc_count.last_bad_t = r.clock.now() + 20ms;
    r.in.vehicle.rc_count.last_fault = CountFault::kRepeated;
    r.in.vehicle.rc_count.last_count = 17;
    r.step();
  }
  CHECK(r.sup.state() == State::kControlledStop);
  CHECK_THAT(std::string(r.sup.last_transition().view()),
             StartsWith("RC 0x241 rolling count repeated at 17: human input stale"));
}

TEST_CASE("Supervisor: 0x211 with a frozen count goes stale and says so") {
  Rig r;
  r.to_active();
  r.vehicle_live = false;  // frames keep arriving but none refreshes (repeated count)
  for (int i = 0; i < 30; ++i) {
    r.in.vehicle.motion_t = r.clock.now() + 20ms;  // 0x221 fine
    r.in.vehicle.system_count.last_bad_t = r.clock.now() + 20ms;
    r.in.vehicle.system_count.last_fault = CountFault::kRepeated;
    r.in.vehicle.system_count.last_count = 4;
    r.step();
  }
  CHECK(r.sup.state() == State::kFault);
  CHECK_THAT(std::string(r.sup.last_transition().view()),
             StartsWith("0x211 rolling count repeated at 4: system feedback 0x211 stale"));
}

TEST_CASE("Defect 4: shutdown in a FAULT ramp is safe to exit only at zero and standstill") {
  Rig r;
  r.to_active();
  r.drive(1.5);
  r.in.vehicle.error_code = 0x0008;
  r.step();
  REQUIRE(r.sup.state() == State::kFault);
  r.in.shutdown = true;
  int ticks = 0;
  while (!r.step().safe_to_exit) {
    ++ticks;
    CHECK(r.sup.state() == State::kFault);
    REQUIRE(ticks < 500);
  }
  CHECK(r.last.motion.speed_mps == 0.0);
  CHECK(std::abs(r.car.v) < 0.05);
  CHECK(ticks > 10);  // it waited for the ramp and the vehicle
}

TEST_CASE("Defect 4: shutdown while engaged stops under control and never engages") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.shutdown = true;
  auto t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kShutdown);
  CHECK_FALSE(t.safe_to_exit);
  REQUIRE(r.until([&] { return r.last.safe_to_exit; }));
  CHECK(r.last.motion.speed_mps == 0.0);
  r.in.human.engage = false;
  r.step();
  r.in.human.engage = true;
  t = r.step();
  CHECK(r.sup.state() == State::kReady);
  CHECK(t.engage_refused.view() == "engage refused: the daemon is stopping");
  // Never talked at all: safe at once.
  Rig s;
  s.vehicle_live = false;
  s.in.shutdown = true;
  CHECK(s.step().safe_to_exit);
}

TEST_CASE("Defect 4: shutdown with the vehicle rolling on is not safe to exit") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.car.follow = false;  // keeps rolling at 1 m/s whatever we command
  r.in.shutdown = true;
  r.steps(100);
  CHECK(r.last.motion.speed_mps == 0.0);
  CHECK_FALSE(r.last.safe_to_exit);
  r.car.v = 0.0;
  r.step();
  CHECK(r.last.safe_to_exit);
}

TEST_CASE("Supervisor: releasing engage stops under control") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.human.engage = false;
  auto t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kDisengage);
  // The vehicle lags: its measured speed is close to 1.0; the ramp is at stop_decel.
  CHECK(t.motion.speed_mps == Approx(0.9).margin(0.01));
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
}

TEST_CASE("Supervisor: controlled stop waits for the measured standstill") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.car.follow = false;  // the vehicle keeps rolling
  r.in.human.engage = false;
  r.steps(40);
  CHECK(r.sup.state() == State::kControlledStop);
  CHECK(r.last.motion.speed_mps == 0.0);
  r.car.v = 0.01;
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
  // Without a camera configured at all, the representation is I from the start.
  SupervisorConfig c = config();
  c.camera.enabled = false;
  Rig n(c);
  n.to_active();
  CHECK(n.last.representation == Representation::kI);
  CHECK(n.sup.state() == State::kActive);
}

TEST_CASE("Supervisor: a camera repeating one image while the vehicle drives is stale") {
  Rig r;
  r.to_active();
  r.drive(1.5, 60);
  REQUIRE(r.car.v > 1.0);
  r.camera_frozen =
      true;     // frames keep arriving (in.sensors.camera fresh), the image does not change
  r.steps(25);  // 500 ms: not beyond camera_freeze.timeout 500 ms
  CHECK(r.sup.state() == State::kActive);
  CHECK(r.last.representation == Representation::kVsi);
  r.step();  // 520 ms
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.last.representation == Representation::kI);
  CHECK(r.last.speed_cap_mps == Approx(0.8));
  REQUIRE(r.last.active.size() == 1);
  CHECK(r.last.active[0].code == ReasonCode::kCameraStale);
  CHECK_THAT(std::string(r.last.active[0].view()), Contains("camera image unchanged for 520.0 ms"));
  // Obeying the cap, or stopping, does not make the frozen image new.
  r.drive(0.0, 100);
  CHECK(r.car.v == Approx(0.0).margin(0.01));
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.last.representation == Representation::kI);
  // A new image ends it (as a new frame ends a lost camera).
  r.camera_frozen = false;
  CHECK(r.until([&] { return r.sup.state() == State::kActive; }, 100));
  CHECK(r.last.representation == Representation::kVsi);
}

TEST_CASE("Supervisor: an unchanged image at standstill is no camera freeze until 0.25 m driven") {
  Rig r;
  r.to_active();
  r.camera_frozen = true;  // a parked vehicle in constant light: the same image for 5 s
  r.steps(250);
  CHECK(r.sup.state() == State::kActive);
  CHECK(r.last.representation == Representation::kVsi);
  // It drives off: frozen once it has driven camera_freeze.min_distance_m 0.25 on that image.
  r.in.human.command.speed_mps = 1.5;
  double before = 0.0;
  while (r.sup.state() == State::kActive && r.in.camera_moved_m < 1.0) {
    before = r.in.camera_moved_m;
    r.step();
  }
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(before < 0.25);
  CHECK(r.in.camera_moved_m >= 0.25);
  CHECK(r.last.representation == Representation::kI);
  // With the check off (camera.freeze_timeout_ms 0) nothing is detected.
  SupervisorConfig c = config();
  c.camera_freeze.timeout = Duration::zero();
  Rig off(c);
  off.to_active();
  off.drive(1.5, 60);
  off.camera_frozen = true;
  off.steps(100);
  CHECK(off.sup.state() == State::kActive);
}

TEST_CASE("Supervisor: GPS stale only warns in shared control, limits speed when configured") {
  Rig r;
  r.to_active();
  r.gps_live = false;
  r.steps(30);
  CHECK(r.sup.state() == State::kActive);
  CHECK((r.last.flags & flag_bit(Flag::kGpsStale)) != 0);
  CHECK(r.last.action == Action::kWarn);
  CHECK(r.last.active.contains(ReasonCode::kGpsStale));
  SupervisorConfig c = config();
  c.gps_stale_cap_mps = 0.7;
  Rig g(c);
  g.to_active();
  g.gps_live = false;
  g.steps(30);
  CHECK(g.sup.state() == State::kDegraded);
  CHECK(g.last.speed_cap_mps == Approx(0.7));
}

TEST_CASE("Supervisor: vehicle fault bits -> fault, stop, report; clears after the hold") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;  // steering motor driver comm fault
  auto t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.code == ReasonCode::kVehicleFault);
  CHECK(t.transition.view() == "vehicle state normal (0x00), error code 0x0008");
  CHECK(t.motion.speed_mps < 1.0);  // controlled ramp to zero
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
  CHECK_THAT(std::string(r.sup.last_transition().view()), StartsWith("faults clear for 10"));
  r.step();
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: FAULT is left only at zero command and measured standstill") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;
  r.step();
  r.car.follow = false;  // keeps rolling at ~1 m/s
  r.in.vehicle.error_code = 0;
  r.steps(200);  // far beyond the hold
  CHECK(r.sup.state() == State::kFault);
  CHECK(r.last.motion.speed_mps == 0.0);
  r.car.v = 0.0;
  r.step();
  CHECK(r.sup.state() == State::kWaitingForSensors);
}

TEST_CASE("Supervisor: a fault that returns during the hold restarts it") {
  Rig r;
  r.to_active();
  r.in.vehicle.error_code = 0x0008;
  r.steps(30);
  r.in.vehicle.error_code = 0;
  r.steps(30);
  r.in.vehicle.error_code = 0x0008;
  r.step();
  r.in.vehicle.error_code = 0;
  r.steps(49);
  CHECK(r.sup.state() == State::kFault);
  r.steps(2);
  CHECK(r.sup.state() == State::kWaitingForSensors);
}

TEST_CASE("Supervisor: error bits outside the fault mask are not a fault") {
  Rig r;
  r.to_active();
  r.in.vehicle.error_code = 0x1000;  // host comm timeout (Hunter 2.0), expected before we send
  r.steps(5);
  CHECK(r.sup.state() == State::kActive);
}

TEST_CASE("Defect 7: e-stop, exception and undocumented vehicle states are faults") {
  Rig r;
  r.to_active();
  r.in.vehicle.vehicle_state = bridge::hunter::VehicleState::kEStop;
  CHECK(r.step().state == State::kFault);
  CHECK(r.last.active.contains(ReasonCode::kVehicleEstop));
  for (const auto s :
       {bridge::hunter::VehicleState::kException, bridge::hunter::VehicleState::kUnknown}) {
    Rig x;
    x.to_active();
    x.in.vehicle.vehicle_state = s;
    x.in.vehicle.vehicle_state_raw = 0x07;
    CHECK(x.step().state == State::kFault);
    CHECK(x.last.active.contains(ReasonCode::kVehicleFault));
  }
}

TEST_CASE("Defect 7: motor driver fault bits stop, degrade or fault, by configuration") {
  Rig r;
  r.to_active();
  r.drive(1.5);
  r.in.vehicle.driver_state[1] = bridge::hunter::kDriverOverCurrent;
  const TickResult t = r.step();
  CHECK(t.state == State::kControlledStop);  // the default
  CHECK(t.transition.view() == "motor driver 2 state 0x04 (fault bits 0x04)");
  SupervisorConfig c = config();
  c.driver_fault_action = Action::kSpeedLimit;
  c.vehicle_warning_cap_mps = 0.6;
  Rig d(c);
  d.to_active();
  d.drive(1.5);
  d.in.vehicle.driver_state[0] = bridge::hunter::kDriverOverTemp;
  d.steps(40);
  CHECK(d.sup.state() == State::kDegraded);
  CHECK(d.last.motion.speed_mps == Approx(0.6));
  // A bit outside the mask (the enable bit, polarity disputed) is not a fault.
  Rig e;
  e.to_active();
  e.in.vehicle.driver_state[2] = bridge::hunter::kDriverEnableBit;
  e.steps(5);
  CHECK(e.sup.state() == State::kActive);
}

TEST_CASE("Defect 7: BMS alarms map to a flag with the configured action") {
  SupervisorConfig c = config();
  c.bms_alarm_action = Action::kFault;
  Rig r(c);
  r.to_active();
  r.in.vehicle.bms.alarm1 = bridge::hunter::kBms1UnderVoltage;
  CHECK(r.step().state == State::kFault);
  CHECK(r.last.transition.view() == "BMS alarm bits 0x04 0x00");
  Rig w;  // warnings are not alarms
  w.to_active();
  w.in.vehicle.bms.warning1 = 0xFF;
  w.steps(5);
  CHECK(w.sup.state() == State::kActive);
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
  CHECK_THAT(std::string(t.transition.view()), StartsWith("motion feedback 0x221 stale"));
}

TEST_CASE("Supervisor: bus-off -> fault; error-passive -> controlled stop") {
  Rig r;
  r.to_active();
  r.in.bus_state = bridge::BusState::kBusOff;
  auto t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.code == ReasonCode::kBusOff);
  Rig p;
  p.to_active();
  p.in.bus_state = bridge::BusState::kErrorPassive;
  t = p.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kBusErrorPassive);
  p.steps(5);
  CHECK(p.sup.state() == State::kWaitingForSensors);  // stopped, but not ready while passive
  p.in.bus_state = bridge::BusState::kErrorWarning;   // a warning only: ready again
  p.step();
  CHECK(p.sup.state() == State::kReady);
}

TEST_CASE("Supervisor: CAN transmit down -> fault") {
  Rig r;
  r.to_active();
  r.in.tx.down = true;
  CHECK(r.step().state == State::kFault);
  CHECK(r.last.transition.code == ReasonCode::kCanTxDown);
}

TEST_CASE("Defect 14: a foreign commander on the bus -> fault, held for a while") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.foreign_command_t = r.clock.now();
  r.in.vehicle.foreign_command_id = 0x111;
  r.in.vehicle.foreign_commands = 3;
  const TickResult t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.code == ReasonCode::kForeignCommander);
  CHECK(t.transition.view() == "0x111 from another node on the bus (3 such frames)");
  r.steps(45);  // still within foreign_command_hold (1 s)
  CHECK(r.last.active.contains(ReasonCode::kForeignCommander));
  r.steps(10);
  CHECK_FALSE(r.last.active.contains(ReasonCode::kForeignCommander));
}

TEST_CASE("Defect 14: a persistently full transmit queue escalates, and the ramp waits for it") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  const double last_out = r.sent.back().speed_mps;
  r.port_blocked = true;
  r.in.human.command.speed_mps = 2.0;
  for (std::uint32_t i = 1; i <= 4; ++i) {
    r.in.tx.blocked_streak = i * 3;  // enable + motion + ... frames lost in a row
    r.step();
    // Nothing went out: the next frame is still limited against the last one sent.
    CHECK(r.sup.envelope().last().speed_mps == last_out);
    CHECK(r.last.motion.speed_mps <= last_out + 5.0 * 0.02 + 1e-9);
    if (i * 3 >= 5) break;
  }
  CHECK(r.sup.state() == State::kFault);
  CHECK(r.sup.last_transition().code == ReasonCode::kCanTxBlocked);
}

TEST_CASE("Supervisor: a frame refused by the final check is a fault") {
  Rig r;
  r.to_active();
  r.in.tx.refused = Reason::make(ReasonCode::kTxRefused, "0x111 speed 9.000 m/s outside");
  const TickResult t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.view() == "0x111 speed 9.000 m/s outside");
}

TEST_CASE("Supervisor: a stalled critical thread -> controlled stop") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.stalled_threads = 0x4;
  auto t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kThreadStall);
  r.steps(40);
  CHECK(r.last.motion.speed_mps == 0.0);
  CHECK(r.sup.state() == State::kWaitingForSensors);
}

TEST_CASE("Supervisor: the most severe action wins") {
  Rig r;
  r.to_active();
  r.imu_live = false;    // speed limit
  r.human_live = false;  // controlled stop
  r.in.bus_state = bridge::BusState::kBusOff;
  r.steps(6);
  CHECK(r.sup.state() == State::kFault);
  CHECK(r.last.action == Action::kFault);
  CHECK(r.last.active.contains(ReasonCode::kImuStale));
  CHECK(r.last.active.contains(ReasonCode::kHumanStale));
  CHECK(r.last.active.contains(ReasonCode::kBusOff));
  // Reasons follow flag order.
  CHECK(r.last.active[0].code == ReasonCode::kHumanStale);
  CHECK(r.last.active[1].code == ReasonCode::kImuStale);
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

TEST_CASE("Supervisor: READY and WAITING go to FAULT on a fault") {
  Rig r;
  r.to_ready();
  r.in.bus_state = bridge::BusState::kBusOff;
  CHECK(r.step().state == State::kFault);
  Rig w;
  w.imu_live = false;
  w.steps(3);
  w.in.bus_state = bridge::BusState::kBusOff;
  CHECK(w.step().state == State::kFault);
}

TEST_CASE("Supervisor: a fault during a controlled stop becomes FAULT") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.human.engage = false;
  r.step();
  REQUIRE(r.sup.state() == State::kControlledStop);
  r.in.tx.down = true;
  CHECK(r.step().state == State::kFault);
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
  CHECK(Supervisor::action_for(Flag::kVehicleNotCanMode, c) == Action::kWarn);
  CHECK(Supervisor::action_for(Flag::kRcOverride, c) == Action::kControlledStop);
  CHECK(Supervisor::action_for(Flag::kDriverFault, c) == Action::kControlledStop);
  CHECK(Supervisor::action_for(Flag::kBmsAlarm, c) == Action::kControlledStop);
  CHECK(Supervisor::action_for(Flag::kForeignCommander, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kCanTxBlocked, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kTxRefused, c) == Action::kFault);
  CHECK(Supervisor::action_for(Flag::kCount, c) == Action::kFault);
  SupervisorConfig g = c;
  g.gps_stale_cap_mps = 1.2;
  CHECK(Supervisor::action_for(Flag::kGpsStale, g) == Action::kSpeedLimit);
}

TEST_CASE("Supervisor: a CommandFilter runs before the envelope") {
  struct Halve final : CommandFilter {
    int resets = 0;
    const char* name() const noexcept override { return "halve"; }
    Command filter(const Command& d, const FilterContext&, ClampReasons&) noexcept override {
      return {d.speed_mps / 2, d.steer_rad};
    }
    void reset(const Command&) noexcept override { ++resets; }
  } halve;
  CommandFilter* const chain[] = {&halve};
  Rig r;
  r.sup.set_filters(chain);
  r.to_active();
  CHECK(halve.resets == 1);
  r.drive(1.6);
  CHECK(r.last.filtered.speed_mps == Approx(0.8));
  CHECK(r.last.motion.speed_mps == Approx(0.8));
}

TEST_CASE("Supervisor: a feedback frame not seen yet keeps it waiting, it is not a fault") {
  Rig r;
  r.vehicle_live = false;
  r.step();
  for (int i = 0; i < 30; ++i) {  // 0x221 arrives, 0x211 not yet
    r.in.vehicle.motion_t = r.clock.now() + 20ms;
    r.step();
  }
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK((r.last.flags & flag_bit(Flag::kFeedbackLost)) == 0);
  CHECK(r.sup.detect(r.in).not_ready.view() == "no system feedback 0x211 received yet");
}

TEST_CASE("Supervisor: names of states and actions") {
  CHECK(std::string(to_string(State::kBoot)) == "boot");
  CHECK(std::string(to_string(State::kWaitingForSensors)) == "waiting_for_sensors");
  CHECK(std::string(to_string(State::kReady)) == "ready");
  CHECK(std::string(to_string(State::kActive)) == "active");
  CHECK(std::string(to_string(State::kDegraded)) == "degraded");
  CHECK(std::string(to_string(State::kControlledStop)) == "controlled_stop");
  CHECK(std::string(to_string(State::kFault)) == "fault");
  CHECK(std::string(to_string(Action::kNone)) == "none");
  CHECK(std::string(to_string(Action::kWarn)) == "warn");
  CHECK(std::string(to_string(Action::kSpeedLimit)) == "speed_limit");
  CHECK(std::string(to_string(Action::kControlledStop)) == "controlled_stop");
  CHECK(std::string(to_string(Action::kFault)) == "fault");
  CHECK(std::string(to_string(CountFault::kNone)) == "ok");
  CHECK(std::string(to_string(CountFault::kJumped)) == "jumped");
}

// ---- operator fault clear (0x441) through the supervisor ----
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
             StartsWith("fault clear (LCM) refused: vehicle moving"));
  CHECK(r.sup.state() == State::kFault);
}

TEST_CASE("Supervisor fault clear: at standstill in FAULT one 0x441, then the answer") {
  Rig r;
  latch_fault(r);
  r.steps(60);  // ramped down to standstill; the vehicle keeps reporting 0x0008 (latched)
  REQUIRE(std::abs(r.car.v) < 0.05);
  REQUIRE(r.sup.state() == State::kFault);
  r.vehicle_live = false;  // hold the feedback: the answer is the next 0x211
  TickResult t = request(r, FaultClearSource::kRc);
  CHECK(t.send_fault_clear);
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearSent);
  CHECK(t.fault_clear.view() ==
        "fault clear (RC): 0x441 code 0x00 at standstill, vehicle state 0, error code 0x0008");
  CHECK(t.send_motion);  // zero commands continue
  CHECK(t.motion.speed_mps == 0.0);
  CHECK(r.fault_clears_sent == 1);
  // A second request before the vehicle answered: refused, nothing sent.
  t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearRefused);
  CHECK_THAT(std::string(t.fault_clear.view()), Contains("no answer yet"));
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
  r.steps(5);  // engaged again only on a new edge (the human still holds engage)
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Supervisor fault clear: a 0x441 that did not go out is not waited for") {
  Rig r;
  latch_fault(r);
  r.steps(60);
  r.port_blocked = true;
  CHECK(request(r).send_fault_clear);
  CHECK(r.fault_clears_sent == 0);
  r.port_blocked = false;
  r.vehicle_live = false;
  const TickResult t = request(r);  // no "no answer yet": nothing was sent
  CHECK(t.send_fault_clear);
}

TEST_CASE("Supervisor fault clear: the vehicle still reporting the fault afterwards is reported") {
  SupervisorConfig c = config();
  c.system_feedback_timeout = 2s;  // so a retry without an answer can be judged fresh
  Rig r(c);
  latch_fault(r);
  r.steps(60);
  r.system_live = false;
  REQUIRE(request(r).send_fault_clear);
  r.system_live = true;  // answers, bits still set: the cause is still there
  const TickResult t = r.step();
  CHECK(t.fault_clear.code == ReasonCode::kFaultClearFailed);
  CHECK(t.fault_clear.view() == "vehicle reports state 0, error code 0x0008 after the fault clear");
  r.steps(60);
  CHECK(r.sup.state() == State::kFault);
  r.system_live = false;
  CHECK(request(r).send_fault_clear);  // answered: a new request may go out at once
  r.steps(40);                         // otherwise a retry waits 1 s without an answer
  CHECK_FALSE(request(r).send_fault_clear);
  r.steps(8);
  CHECK(request(r).send_fault_clear);
}

TEST_CASE("Supervisor fault clear: refused outside FAULT / CONTROLLED_STOP") {
  Rig r;
  r.to_ready();
  r.in.vehicle.error_code = 0x0004;  // RC signal loss bit (not the human here? RC is): latched
  TickResult t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() ==
        "fault clear (LCM) refused: state ready (only in fault or controlled stop)");
}

TEST_CASE("Supervisor fault clear: refused while a cause the daemon sees is present") {
  Rig r;
  latch_fault(r);
  r.steps(60);
  r.in.bus_state = bridge::BusState::kBusOff;
  TickResult t = request(r);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() ==
        "fault clear (LCM) refused: fault cause still present: CAN bus-off");
  r.in.bus_state = bridge::BusState::kErrorActive;
  r.in.vehicle.vehicle_state = bridge::hunter::VehicleState::kEStop;
  t = request(r);
  CHECK(t.fault_clear.view() ==
        "fault clear (LCM) refused: fault cause still present: vehicle reports e-stop");
  r.in.vehicle.vehicle_state = bridge::hunter::VehicleState::kNormal;
  r.vehicle_live = false;
  r.steps(30);  // 0x221/0x211 stale
  t = request(r);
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
  CHECK_THAT(std::string(t.fault_clear.view()), Contains("vehicle moving"));
  Rig q;
  latch_fault(q);
  q.steps(60);
  q.in.vehicle.error_code = 0;  // cleared by itself: nothing latched any more
  t = request(q);
  CHECK_FALSE(t.send_fault_clear);
  CHECK(t.fault_clear.view() == "fault clear (LCM) refused: vehicle reports no fault to clear");
}
