// The final transmit check (panda's tx hook): default deny over the whole 11-bit id space, and
// every rule for 0x111 / 0x421 / 0x441 at its boundary, on encoded frames.
#include <catch2/catch.hpp>

#include <string>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/daemon/tx_check.hpp"
#include "rig.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
using Catch::Matchers::StartsWith;
namespace hunter = cahsor::bridge::hunter;

namespace {

bridge::CanFrame motion(double v, double s) {
  return hunter::HunterCodec::encode(hunter::MotionCommand{v, s}).frame;
}
bridge::CanFrame enable(std::uint8_t mode = hunter::kControlModeCan) {
  return hunter::HunterCodec::encode(hunter::ControlModeCommand{mode}).frame;
}
bridge::CanFrame clear(std::uint8_t code = 0x00) {
  return hunter::HunterCodec::encode(hunter::FaultClearCommand{code}).frame;
}

// The check with a vehicle at rest in CAN mode; `state` set per case.
struct Bench {
  SupervisorConfig cfg = test::config();
  TxCheck chk{cfg};
  VehicleFeedback v;
  MonoTime now{10s};
  State state = State::kReady;
  Bench() {
    v.motion_t = v.system_t = now;
    v.control_mode = hunter::ControlMode::kCan;
  }
  TxContext ctx() const { return TxContext{now, state, &v}; }
  Reason check(const bridge::CanFrame& f) const { return chk.check(f, ctx()); }
  bool ok(const bridge::CanFrame& f) const { return check(f).code == ReasonCode::kNone; }
  // Checks and, when it passes, records it as sent; advances one period.
  bool send(const bridge::CanFrame& f) {
    const bool pass = ok(f);
    if (pass) chk.sent(f, now);
    now += 20ms;
    v.motion_t = v.system_t = now;
    return pass;
  }
};

}  // namespace

TEST_CASE("TxCheck: default deny over every standard id, and every frame kind") {
  Bench b;
  int allowed = 0;
  for (std::uint32_t id = 0; id <= 0x7FF; ++id) {
    bridge::CanFrame f;
    f.can_id = id;
    f.dlc = 8;
    const Reason r = b.check(f);
    if (r.code == ReasonCode::kNone) {
      ++allowed;
      CHECK(id == 0x111);  // a zero 0x111 in READY; 0x421 B0 = 0 is standby, 0x441 not in READY
    } else if (id != 0x421 && id != 0x441) {
      CHECK(r.code == ReasonCode::kTxRefused);
      CHECK_THAT(std::string(r.view()), Catch::Matchers::EndsWith("not in the transmit whitelist"));
    }
  }
  CHECK(allowed == 1);
  for (const std::uint32_t flag : {bridge::kCanEffFlag, bridge::kCanRtrFlag, bridge::kCanErrFlag}) {
    bridge::CanFrame f = motion(0.0, 0.0);
    f.can_id |= flag;
    CHECK_FALSE(b.ok(f));
  }
  bridge::CanFrame shorter = motion(0.0, 0.0);
  shorter.dlc = 4;
  CHECK(b.check(shorter).view() == "0x111 with DLC 4 (only 8)");
  bridge::CanFrame reserved = motion(0.0, 0.0);
  reserved.data[3] = 1;
  CHECK(b.check(reserved).view() == "0x111 with non-zero reserved bytes");
  bridge::CanFrame padded = enable();
  padded.data[7] = 1;
  CHECK(b.check(padded).view() == "0x421 with non-zero padding");
}

TEST_CASE("TxCheck: outside ACTIVE / DEGRADED / stops only zero speed") {
  for (const State s : {State::kBoot, State::kWaitingForSensors, State::kReady}) {
    Bench b;
    b.state = s;
    CHECK(b.ok(motion(0.0, 0.0)));
    const Reason r = b.check(motion(0.001, 0.0));
    CHECK(r.code == ReasonCode::kTxRefused);
    CHECK_THAT(std::string(r.view()), StartsWith("0x111 speed 0.001 m/s in state"));
  }
}

TEST_CASE("TxCheck: absolute limits with one count of rounding") {
  Bench b;
  b.state = State::kActive;
  b.v.linear_velocity_mps = 2.0;  // measured at the limit: a frame near it is no step
  CHECK(b.ok(motion(2.0, 0.0)));
  CHECK(b.ok(motion(2.001, 0.0)));
  CHECK_FALSE(b.ok(motion(2.002, 0.0)));
  CHECK_FALSE(b.ok(motion(-0.502, 0.0)));
  b.v.steering_angle_rad = 0.38;
  CHECK(b.ok(motion(0.0, 0.381)));
  CHECK_FALSE(b.ok(motion(0.0, 0.382)));
  CHECK_THAT(std::string(b.check(motion(0.0, -0.39)).view()), StartsWith("0x111 steering"));
}

TEST_CASE("TxCheck: steering rate per frame, from the measured angle before the first frame") {
  Bench b;
  b.v.steering_angle_rad = 0.2;
  CHECK(b.ok(motion(0.0, 0.18)));  // 1 rad/s * 20 ms = 0.02
  CHECK_FALSE(b.ok(motion(0.0, 0.17)));
  REQUIRE(b.send(motion(0.0, 0.18)));
  CHECK(b.ok(motion(0.0, 0.161)));
  CHECK_FALSE(b.ok(motion(0.0, 0.158)));
  CHECK(b.ok(motion(0.0, 0.2)));
}

TEST_CASE("TxCheck: engaged, speed rises at most max_accel per frame, or to the measured speed") {
  Bench b;
  REQUIRE(b.send(motion(0.0, 0.0)));
  b.state = State::kActive;
  CHECK(b.ok(motion(0.1, 0.0)));  // 5 m/s2 * 20 ms
  CHECK(b.ok(motion(0.102, 0.0)));
  CHECK_FALSE(b.ok(motion(0.103, 0.0)));
  b.v.linear_velocity_mps = 0.5;  // the vehicle already rolls at 0.5: start from there
  CHECK(b.ok(motion(0.6, 0.0)));
  CHECK_FALSE(b.ok(motion(0.61, 0.0)));
  REQUIRE(b.send(motion(0.6, 0.0)));
  // Down: at most max_decel (2.5) below the smaller of the last frame and the measured speed.
  b.v.linear_velocity_mps = 0.6;
  CHECK(b.ok(motion(0.55, 0.0)));
  CHECK_FALSE(b.ok(motion(0.54, 0.0)));
  b.v.linear_velocity_mps = 0.1;  // the vehicle is slower: the command may drop to it
  CHECK(b.ok(motion(0.05, 0.0)));
  CHECK_FALSE(b.ok(motion(0.04, 0.0)));
}

TEST_CASE("TxCheck: engaged, a moving command needs the vehicle in CAN mode") {
  Bench b;
  REQUIRE(b.send(motion(0.0, 0.0)));
  b.state = State::kActive;
  b.v.control_mode = hunter::ControlMode::kStandby;
  CHECK(b.check(motion(0.05, 0.0)).view() ==
        "0x111 speed 0.050 m/s while the vehicle is not in CAN mode");
  CHECK(b.ok(motion(0.0, 0.0)));
  b.v.control_mode = hunter::ControlMode::kCan;
  b.v.system_t = b.now - 600ms;  // 0x211 stale: CAN mode not known
  CHECK_FALSE(b.ok(motion(0.05, 0.0)));
}

TEST_CASE("TxCheck: a reversal through zero only while engaged, within the rate") {
  Bench b;
  b.state = State::kActive;
  REQUIRE(b.send(motion(0.0, 0.0)));
  REQUIRE(b.send(motion(0.02, 0.0)));
  b.v.linear_velocity_mps = 0.02;
  CHECK(b.ok(motion(-0.02, 0.0)));
  CHECK_FALSE(b.ok(motion(-0.2, 0.0)));
  b.state = State::kControlledStop;
  CHECK_THAT(std::string(b.check(motion(-0.01, 0.0)).view()), StartsWith("0x111 reverses"));
}

TEST_CASE("TxCheck: in a stop the speed never rises, the wheel holds, the ramp is stop_decel") {
  Bench b;
  b.state = State::kActive;
  b.v.linear_velocity_mps = 1.0;
  b.v.steering_angle_rad = 0.1;
  REQUIRE(b.send(motion(0.0, 0.1)));
  REQUIRE(b.send(motion(1.0, 0.1)));  // from the measured speed
  b.state = State::kControlledStop;
  CHECK_FALSE(b.ok(motion(1.002, 0.1)));  // rising
  CHECK(b.ok(motion(1.0, 0.1)));
  CHECK(b.ok(motion(0.9, 0.1)));  // stop_decel 5 m/s2: 0.1 per frame
  CHECK_FALSE(b.ok(motion(0.89, 0.1)));
  CHECK_THAT(std::string(b.check(motion(0.9, 0.11)).view()),
             StartsWith("0x111 steering moves 0.100 -> 0.110 rad during a stop"));
  b.v.linear_velocity_mps = 0.3;  // slower than the ramp: may drop to it
  CHECK(b.ok(motion(0.2, 0.1)));
  CHECK_FALSE(b.ok(motion(0.19, 0.1)));
  b.v.motion_t = b.now - 200ms;  // no measurement: the rate from the last frame only
  CHECK_FALSE(b.ok(motion(0.2, 0.1)));
  CHECK(b.ok(motion(0.9, 0.1)));
  b.state = State::kFault;  // FAULT ramps the same way
  CHECK(b.ok(motion(0.9, 0.1)));
  CHECK_FALSE(b.ok(motion(1.01, 0.1)));
  CHECK_FALSE(b.ok(motion(0.0, 0.1)));  // a step to zero from 1.0 at an unknown speed
}

TEST_CASE("TxCheck: 0x421 only to CAN mode, in READY, after zero, at rest, once per retry") {
  Bench b;
  CHECK(b.ok(enable()));
  CHECK(b.check(enable(hunter::kControlModeStandby)).view() == "0x421 mode 0x00 (only CAN 0x01)");
  for (const State s :
       {State::kActive, State::kControlledStop, State::kFault, State::kWaitingForSensors}) {
    b.state = s;
    CHECK_THAT(std::string(b.check(enable()).view()), StartsWith("0x421 in state"));
  }
  b.state = State::kReady;
  b.v.linear_velocity_mps = 0.2;
  CHECK(b.check(enable()).view() == "0x421 while the vehicle is not at measured standstill");
  b.v.linear_velocity_mps = 0.0;
  b.v.motion_t = b.now - 200ms;
  CHECK_FALSE(b.ok(enable()));  // standstill not measured
  b.v.motion_t = b.now;
  REQUIRE(b.send(enable()));
  CHECK_THAT(std::string(b.check(enable()).view()), StartsWith("0x421 again after 20 ms"));
  b.now += 960ms;
  b.v.motion_t = b.v.system_t = b.now;
  CHECK_FALSE(b.ok(enable()));
  b.now += 20ms;
  b.v.motion_t = b.v.system_t = b.now;
  CHECK(b.ok(enable()));
  // Never after a moving 0x111.
  Bench m;
  m.state = State::kActive;
  REQUIRE(m.send(motion(0.0, 0.0)));
  REQUIRE(m.send(motion(0.05, 0.0)));
  m.state = State::kReady;
  CHECK(m.check(enable()).view() == "0x421 after a moving 0x111 (0.050 m/s)");
}

TEST_CASE("TxCheck: 0x441 only the configured code, in FAULT / stop, after zero, at rest") {
  Bench b;
  b.state = State::kFault;
  CHECK(b.check(clear()).view() == "0x441 without a zero 0x111 before it");
  REQUIRE(b.send(motion(0.0, 0.0)));
  CHECK(b.ok(clear()));
  CHECK(b.check(clear(0xFF)).view() == "0x441 code 0xff (configured 0x00)");
  b.state = State::kReady;
  CHECK(b.check(clear()).view() == "0x441 in state ready");
  b.state = State::kControlledStop;
  CHECK(b.ok(clear()));
  b.v.linear_velocity_mps = -0.1;
  CHECK(b.check(clear()).view() == "0x441 while the vehicle is not at measured standstill");
  b.v.linear_velocity_mps = 0.0;
  REQUIRE(b.send(clear()));
  b.v.motion_t = b.now;
  CHECK(b.check(clear()).view() == "0x441 again after 20 ms");
  b.now += 80ms;
  b.v.motion_t = b.v.system_t = b.now;
  CHECK(b.ok(clear()));
  // After a moving frame, no 0x441 until a zero went out.
  Bench m;
  m.state = State::kActive;
  REQUIRE(m.send(motion(0.0, 0.0)));
  REQUIRE(m.send(motion(0.05, 0.0)));
  m.state = State::kFault;
  CHECK_FALSE(m.ok(clear()));
}

TEST_CASE("TxCheck: a refusal changes nothing; sent() ignores what it cannot decode") {
  Bench b;
  b.state = State::kActive;
  CHECK_FALSE(b.ok(motion(1.0, 0.0)));
  CHECK_FALSE(b.ok(motion(1.0, 0.0)));  // the same verdict again
  bridge::CanFrame junk;
  junk.can_id = 0x7FF;
  junk.dlc = 3;
  b.chk.sent(junk, b.now);
  CHECK(b.ok(motion(0.1, 0.0)));
}

// Each limit at exactly its bound and one count beyond. The values are chosen so that the bound,
// computed in double as the check computes it, equals the decoded frame value exactly: the cases
// test the comparison itself, not float rounding.
TEST_CASE("TxCheck: every 0x111 limit holds at exactly its bound, one count beyond refuses") {
  SECTION("absolute speed, reverse") {
    Bench b;
    b.state = State::kActive;
    b.v.linear_velocity_mps = -0.5;  // rolling back at the limit: no step
    CHECK(b.ok(motion(-0.5, 0.0)));
    CHECK(b.ok(motion(-0.501, 0.0)));
    CHECK_FALSE(b.ok(motion(-0.502, 0.0)));
  }
  SECTION("steering rate from the measured angle, both ways") {
    Bench b;
    b.v.steering_angle_rad = 0.17099999999999999;  // - 0.021 is exactly 0.150
    CHECK(b.ok(motion(0.0, 0.150)));
    CHECK_FALSE(b.ok(motion(0.0, 0.149)));
    b.v.steering_angle_rad = 0.17900000000000002;  // + 0.021 is exactly 0.200
    CHECK(b.ok(motion(0.0, 0.200)));
    CHECK_FALSE(b.ok(motion(0.0, 0.201)));
  }
  SECTION("a stale steering measurement is not a base; a fresh one is") {
    Bench b;
    b.v.steering_angle_rad = 0.1;
    REQUIRE(b.send(motion(0.0, 0.1)));
    b.v.steering_angle_rad = 0.3;  // the wheel was moved by hand
    CHECK(b.ok(motion(0.0, 0.3)));
    b.v.motion_t = b.now - 200ms;
    CHECK_FALSE(b.ok(motion(0.0, 0.3)));
    CHECK(b.ok(motion(0.0, 0.12)));
  }
  SECTION("a reversal within the acceleration limit") {
    Bench b;
    b.state = State::kActive;
    REQUIRE(b.send(motion(0.0, 0.0)));
    REQUIRE(b.send(motion(0.001, 0.0)));
    CHECK(b.ok(motion(-0.101, 0.0)));  // |-0.101 - 0.001| = 5 m/s2 * 20 ms + 2 counts
    CHECK_FALSE(b.ok(motion(-0.102, 0.0)));
  }
  SECTION("engaged, rising from the last frame and from the measured speed") {
    Bench b;
    b.state = State::kActive;
    REQUIRE(b.send(motion(0.0, 0.0)));
    REQUIRE(b.send(motion(0.009, 0.0)));
    CHECK(b.ok(motion(0.111, 0.0)));
    CHECK_FALSE(b.ok(motion(0.112, 0.0)));
    Bench m;
    m.state = State::kActive;
    REQUIRE(m.send(motion(0.0, 0.0)));
    m.v.linear_velocity_mps = 0.19799999999999998;  // + 0.102 is exactly 0.300
    CHECK(m.ok(motion(0.300, 0.0)));
    CHECK_FALSE(m.ok(motion(0.301, 0.0)));
    // A measurement the other way, or a stale one, is no base to rise from.
    m.v.linear_velocity_mps = -0.5;
    CHECK_FALSE(m.ok(motion(0.3, 0.0)));
    m.v.linear_velocity_mps = 0.5;
    m.v.motion_t = m.now - 200ms;
    CHECK_FALSE(m.ok(motion(0.3, 0.0)));
  }
  SECTION("engaged, reversing from rest along a measured reverse roll") {
    Bench b;
    b.state = State::kActive;
    REQUIRE(b.send(motion(0.0, 0.0)));
    b.v.linear_velocity_mps = -0.3;
    CHECK(b.ok(motion(-0.4, 0.0)));
    CHECK_FALSE(b.ok(motion(-0.41, 0.0)));
  }
  SECTION("engaged, falling") {
    Bench b;
    b.state = State::kActive;
    b.v.linear_velocity_mps = 0.1;
    REQUIRE(b.send(motion(0.0, 0.0)));
    REQUIRE(b.send(motion(0.1, 0.0)));
    CHECK(b.ok(motion(0.048, 0.0)));  // 0.1 - 2.5 m/s2 * 20 ms - 2 counts
    CHECK_FALSE(b.ok(motion(0.047, 0.0)));
  }
  SECTION("in a stop: never rising, falling at stop_decel, the wheel held to one count") {
    Bench b;
    b.state = State::kActive;
    b.v.linear_velocity_mps = 0.2;
    REQUIRE(b.send(motion(0.0, 0.0)));
    REQUIRE(b.send(motion(0.1, 0.0)));
    b.state = State::kControlledStop;
    CHECK(b.ok(motion(0.101, 0.0)));
    CHECK_FALSE(b.ok(motion(0.102, 0.0)));
    CHECK(b.ok(motion(0.1, 0.001)));
    CHECK_FALSE(b.ok(motion(0.1, 0.002)));
    Bench s;
    s.state = State::kActive;
    s.v.linear_velocity_mps = 0.4;
    REQUIRE(s.send(motion(0.0, 0.0)));
    REQUIRE(s.send(motion(0.1, 0.0)));
    REQUIRE(s.send(motion(0.2, 0.0)));
    s.state = State::kControlledStop;
    CHECK(s.ok(motion(0.098, 0.0)));  // 0.2 - 5 m/s2 * 20 ms - 2 counts
    CHECK_FALSE(s.ok(motion(0.097, 0.0)));
    s.state = State::kActive;
    REQUIRE(s.send(motion(0.3, 0.0)));
    s.state = State::kControlledStop;
    s.v.linear_velocity_mps = 0.202;  // slower than the last frame: from the measured speed
    CHECK(s.ok(motion(0.1, 0.0)));
    CHECK_FALSE(s.ok(motion(0.099, 0.0)));
  }
  SECTION("in a stop from below the last frame, the speed still never rises") {
    Bench b;
    b.state = State::kActive;
    b.v.linear_velocity_mps = 0.5;
    REQUIRE(b.send(motion(0.0, 0.0)));
    REQUIRE(b.send(motion(0.5, 0.0)));
    b.state = State::kFault;
    CHECK_FALSE(b.ok(motion(0.6, 0.0)));
  }
}

TEST_CASE("TxCheck: freshness and standstill at exactly their bounds") {
  Bench b;
  b.v.motion_t = b.now - 100ms;  // motion_feedback_timeout: still fresh, at rest
  CHECK(b.ok(enable()));
  b.v.motion_t = b.now - 100ms - 1ns;
  CHECK_FALSE(b.ok(enable()));
  b.v.motion_t = b.now;
  b.v.linear_velocity_mps = 0.05;  // standstill_mps: not standstill
  CHECK_FALSE(b.ok(enable()));
  b.v.linear_velocity_mps = -0.0499;
  CHECK(b.ok(enable()));
  // CAN mode known from a 0x211 exactly system_feedback_timeout old.
  Bench m;
  REQUIRE(m.send(motion(0.0, 0.0)));
  m.state = State::kActive;
  m.v.system_t = m.now - 500ms;
  CHECK(m.ok(motion(0.05, 0.0)));
  m.v.system_t = m.now - 500ms - 1ns;
  CHECK_FALSE(m.ok(motion(0.05, 0.0)));
}

TEST_CASE("TxCheck: every reserved and padding byte is checked") {
  Bench b;
  for (std::size_t i = 2; i < 6; ++i) {
    bridge::CanFrame f = motion(0.0, 0.0);
    f.data[i] = 0x80;
    CHECK(b.check(f).view() == "0x111 with non-zero reserved bytes");
  }
  b.v.steering_angle_rad = -0.3;  // steering fills B6..B7 (and speed B0..B1) of a valid 0x111
  CHECK(b.ok(motion(0.0, -0.3)));
  b.state = State::kFault;
  REQUIRE(b.send(motion(0.0, -0.3)));
  for (std::size_t i = 1; i < 8; ++i) {
    bridge::CanFrame e = enable();
    e.data[i] = 0x01;
    b.state = State::kReady;
    CHECK(b.check(e).view() == "0x421 with non-zero padding");
    bridge::CanFrame c = clear();
    c.data[i] = 0x01;
    b.state = State::kFault;
    CHECK(b.check(c).view() == "0x441 with non-zero padding");
  }
  CHECK(b.ok(clear()));
}
