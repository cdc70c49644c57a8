// The safety core's remaining corners, each as a behaviour: combinations of conditions the
// scenario tests do not reach (found by the branch coverage gate, tools/safety-coverage), and the
// names every enum prints for telemetry, including for a value no case knows.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <utility>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/daemon/tx_check.hpp"
#include "rig.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace cahsor::daemon::test;
using Catch::Matchers::StartsWith;
namespace hunter = cahsor::bridge::hunter;

TEST_CASE("Names: every reason code has its own name; an unknown value prints '?'") {
  std::set<std::string> names;
  int known = 0;
  for (int c = -1; c <= 100; ++c) {
    const std::string n = to_string(static_cast<ReasonCode>(c));
    if (n == "?") continue;
    ++known;
    names.insert(n);
  }
  CHECK(known == static_cast<int>(names.size()));  // no two codes share a name
  CHECK(known == 49);
  CHECK(std::string(to_string(ReasonCode::kTxRefused)) == "tx_refused");
  CHECK(std::string(to_string(ReasonCode::kFilterAdjusted)) == "filter_adjusted");
  CHECK(std::string(to_string(ReasonCode::kFilterFault)) == "filter_fault");
  CHECK(std::string(to_string(ReasonCode::kEngageRefused)) == "engage_refused");
  CHECK(std::string(to_string(static_cast<State>(42))) == "?");
  CHECK(std::string(to_string(static_cast<Action>(42))) == "?");
  CHECK(std::string(to_string(static_cast<Representation>(42))) == "?");
  CHECK(std::string(to_string(static_cast<CountFault>(42))) == "?");
  CHECK(std::string(to_string(static_cast<FaultClearSource>(42))) == "?");
  CHECK(std::string(to_string(static_cast<CommandSource>(42))) == "?");
  CHECK(std::string(to_string(CountFault::kRepeated)) == "repeated");
  CHECK(Supervisor::action_for(static_cast<Flag>(42), config()) == Action::kFault);
}

TEST_CASE("Reason text is truncated to its fixed size, never overflowing") {
  const std::string longer(300, 'x');
  const Reason r = Reason::make(ReasonCode::kHumanStale, "%s", longer.c_str());
  CHECK(r.view().size() == Reason::kTextSize - 1);
  ReasonList<2> list;
  list.push(r);
  list.push(r);
  list.push(r);
  CHECK(list.size() == 2);
  CHECK(list.overflow() == 1);
  list.clear();
  CHECK(list.size() == 0);
  CHECK(list.overflow() == 0);
}

TEST_CASE("Envelope: only the non-finite half of a command is replaced") {
  Envelope e(config().limits);
  e.reset({1.0, 0.1});
  FilterContext c;
  c.speed_cap_mps = 10.0;
  ClampReasons r;
  Command out = e.filter({std::numeric_limits<double>::quiet_NaN(), 0.12}, c, r);
  CHECK(out.steer_rad == Approx(0.12));  // the finite steering is kept
  CHECK(out.speed_mps < 1.0);            // toward zero
  e.reset({1.0, 0.1});
  r.clear();
  out = e.filter({1.0, std::numeric_limits<double>::infinity()}, c, r);
  CHECK(out.speed_mps == Approx(1.0));  // the finite speed is kept
  CHECK(out.steer_rad == Approx(0.1));  // the wheel holds
  CHECK(r.contains(ReasonCode::kClampNotFinite));
}

TEST_CASE("Envelope: arriving at a target never overshoots it by rounding, either way") {
  const EnvelopeLimits l = config().limits;
  FilterContext c;
  c.speed_cap_mps = 10.0;
  int exact = 0;
  for (int i = 0; i < 400; ++i) {
    const double v0 = 0.006 * i - 0.45, step = 0.0007 * (i % 37) - 0.012;
    Envelope e(l);
    e.reset({v0, 0.0});
    ClampReasons r;
    const double target = std::clamp(v0 + step, -l.max_speed_rev_mps, l.max_speed_fwd_mps);
    const Command out = e.filter({target, 0.0}, c, r);
    if (target >= v0) CHECK(out.speed_mps <= target);
    if (target <= v0) CHECK(out.speed_mps >= target);
    exact += out.speed_mps == target ? 1 : 0;
  }
  CHECK(exact > 300);  // small steps arrive exactly
  // Pairs whose unclamped step rounds past the target (found by search): exactly on it.
  for (const auto& [v0, target] : {std::pair{0.033, 0.0031}, std::pair{0.033, 0.0122}}) {
    Envelope e(l);
    e.reset({v0, 0.0});
    ClampReasons r;
    CHECK(e.filter({target, 0.0}, c, r).speed_mps == target);
  }
}

TEST_CASE("Supervisor: a second required sensor missing keeps the first one's reason") {
  SupervisorConfig c = config();
  c.camera.required = true;
  Rig r(c);
  r.imu_live = false;
  r.camera_live = false;
  r.steps(20);
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK(r.sup.detect(r.in).not_ready.code == ReasonCode::kImuStale);
}

TEST_CASE("Supervisor: no IMU configured means no I and no VSI") {
  SupervisorConfig c = config();
  c.imu.enabled = false;
  Rig r(c);
  r.to_active();
  CHECK(r.last.representation == Representation::kVs);
}

TEST_CASE("Supervisor: 0x211 seen first is feedback seen, waiting for 0x221") {
  Rig r;
  r.vehicle_live = false;
  r.step();
  for (int i = 0; i < 5; ++i) {
    r.in.vehicle.system_t = r.clock.now() + 20ms;
    r.step();
  }
  const Detection d = r.sup.detect(r.in);
  CHECK(d.feedback_seen);
  CHECK(d.not_ready.view() == "no motion feedback 0x221 received yet");
  CHECK_FALSE(d.has(Flag::kFeedbackLost));
}

TEST_CASE("Supervisor: a stale non-RC human says nothing of the RC count") {
  SupervisorConfig c = config();
  c.human_source = HumanSource::kGamepad;
  Rig r(c);
  r.to_active();
  r.drive(1.0);
  r.human_live = false;
  r.in.vehicle.rc_count.last_bad_t = r.clock.now();
  r.steps(7);
  CHECK(r.sup.state() == State::kControlledStop);
  CHECK_THAT(std::string(r.sup.last_transition().view()), StartsWith("human input stale"));
}

TEST_CASE("Supervisor: BMS alarm 2 bits, and a BMS speed limit") {
  SupervisorConfig c = config();
  c.bms_alarm_action = Action::kSpeedLimit;
  c.vehicle_warning_cap_mps = 0.4;
  Rig r(c);
  r.to_active();
  r.drive(1.5);
  r.in.vehicle.bms.alarm2 = hunter::kBms2ChargeOverCurrent;
  r.steps(40);
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.last.speed_cap_mps == Approx(0.4));
  CHECK(r.last.motion.speed_mps == Approx(0.4));
}

TEST_CASE("Supervisor: READY falls back on a stop-level flag with that flag's reason") {
  Rig r;
  r.to_ready();
  r.in.bus_state = bridge::BusState::kErrorPassive;
  const TickResult t = r.step();
  CHECK(t.state == State::kWaitingForSensors);
  CHECK(t.transition.code == ReasonCode::kBusErrorPassive);
}

TEST_CASE("Supervisor: engaging with a degradation in force goes straight to DEGRADED") {
  Rig r;
  r.to_ready();
  r.camera_live = false;
  r.steps(16);
  REQUIRE(r.sup.state() == State::kReady);
  r.engage();
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.last.speed_cap_mps == Approx(0.8));
}

TEST_CASE("Supervisor: READY while the vehicle rolls sends no 0x421 retry") {
  Rig r;
  r.car.accepts_enable = false;  // never in CAN mode: retries due every second
  r.step();
  r.step();
  REQUIRE(r.enables_sent == 1);
  r.car.follow = false;
  r.car.v = 0.3;  // pushed: rolling in READY
  r.steps(120);
  CHECK(r.sup.state() == State::kReady);
  CHECK(r.enables_sent == 1);
}

TEST_CASE("Supervisor: shutdown while the vehicle rolls in READY is not safe to exit") {
  Rig r;
  r.to_ready();
  r.car.follow = false;
  r.car.v = 0.3;
  r.in.shutdown = true;
  r.step();
  CHECK_FALSE(r.last.safe_to_exit);
  r.car.v = 0.0;
  r.step();
  CHECK(r.last.safe_to_exit);
}

TEST_CASE("Supervisor: shutdown with the vehicle at rest waits for the command's ramp too") {
  Rig r;
  r.to_active();
  r.drive(0.15);
  r.car.follow = false;
  r.car.v = 0.0;  // stopped by something else; the command still ramps from 0.15
  r.in.shutdown = true;
  const TickResult t = r.step();
  CHECK(t.motion.speed_mps > 0.0);
  CHECK_FALSE(t.safe_to_exit);
  REQUIRE(r.until([&] { return r.last.safe_to_exit; }, 20));
}

TEST_CASE("TxCheck: corners of freshness, rates, states and the record") {
  const SupervisorConfig cfg = config();
  TxCheck chk(cfg);
  VehicleFeedback v;  // nothing received yet
  const MonoTime now{5s};
  const auto motion = [](double s, double d) {
    return hunter::HunterCodec::encode(hunter::MotionCommand{s, d}).frame;
  };
  // Never heard of the vehicle: no measured speed, no CAN mode, no standstill.
  TxContext ctx{now, State::kDegraded, &v};
  CHECK(chk.check(motion(0.0, 0.0), ctx).code == ReasonCode::kNone);
  CHECK_THAT(std::string(chk.check(motion(0.05, 0.0), ctx).view()),
             StartsWith("0x111 speed 0.050 m/s while the vehicle is not in CAN mode"));
  ctx.state = State::kReady;
  CHECK_FALSE(
      chk.check(hunter::HunterCodec::encode(hunter::ControlModeCommand{1}).frame, ctx).code ==
      ReasonCode::kNone);  // standstill not measured
  // Steering above the upper bound of the rate.
  v.motion_t = v.system_t = now;
  v.control_mode = hunter::ControlMode::kCan;
  chk.sent(motion(0.0, 0.0), now);
  CHECK_THAT(std::string(chk.check(motion(0.0, 0.05), ctx).view()),
             StartsWith("0x111 steering step 0.000 -> 0.050 rad over the rate"));
  // DEGRADED is engaged like ACTIVE.
  ctx.state = State::kDegraded;
  CHECK(chk.check(motion(0.1, 0.0), ctx).code == ReasonCode::kNone);
  // After a zero 0x111, a 0x421 is fine.
  ctx.state = State::kReady;
  CHECK(chk.check(hunter::HunterCodec::encode(hunter::ControlModeCommand{1}).frame, ctx).code ==
        ReasonCode::kNone);
  // A frame the check has no rule for never changes its record.
  hunter::SystemState s;
  chk.sent(hunter::HunterCodec::encode(s).frame, now);
  CHECK(chk.check(motion(0.0, 0.0), ctx).code == ReasonCode::kNone);
}
