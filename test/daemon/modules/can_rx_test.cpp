// The CAN receive module (CanRx::step) on an in-memory port: what reaches the vehicle and human
// topics, rolling counts, foreign commanders, typed decoding.
#include <catch2/catch.hpp>

#include <chrono>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/daemon/can_rx.hpp"
#include "fake_can_port.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace hunter = cahsor::bridge::hunter;

namespace {

struct Bench {
  test::FakeCanPort port;
  Channels ch;
  CanRxConfig cfg;
  std::unique_ptr<CanRx> rx;
  MonoTime now{20s};
  explicit Bench(CanRxConfig c = {}) : cfg(c) { rx = std::make_unique<CanRx>(cfg, port, ch); }
  template <class M>
  void feed(const M& m) {
    now += 20ms;
    port.inject(hunter::HunterCodec::encode(m).frame, now);
    rx->step(0ms);
  }
  hunter::RcState rc(std::uint8_t count, bool deadman = true, std::int8_t throttle = 50) const {
    hunter::RcState s;
    s.swa = deadman ? hunter::SwitchPos::kDown : hunter::SwitchPos::kUp;
    s.left_v = throttle;
    s.count = count;
    return s;
  }
  HumanCommand human() const {
    HumanCommand h;
    ch.human.read(h);
    return h;
  }
  VehicleFeedback vehicle() const {
    VehicleFeedback v;
    ch.vehicle.read(v);
    return v;
  }
};

}  // namespace

TEST_CASE("CanRx: an RC receiver repeating its frame stops refreshing the human command") {
  Bench b;
  for (std::uint8_t c = 10; c < 15; ++c)
    b.feed(b.rc(c));
  const HumanCommand fresh = b.human();
  CHECK(fresh.stamp == b.now);
  CHECK(fresh.enabled);
  CHECK(fresh.speed_mps > 0.0);
  const MonoTime last_good = b.now;
  for (int i = 0; i < 10; ++i)
    b.feed(b.rc(14));                   // frozen: the same count again and again
  CHECK(b.human().stamp == last_good);  // stale for the supervisor after its timeout
  const VehicleFeedback v = b.vehicle();
  CHECK(v.rc_count.last_fault == CountFault::kRepeated);
  CHECK(v.rc_count.last_count == 14);
  CHECK(v.rc_count.bad_frames == 10);
  CHECK(v.rc_count.last_bad_t == b.now);
  b.feed(b.rc(15));  // advancing again: fresh again
  CHECK(b.human().stamp == b.now);
}

TEST_CASE("CanRx: a count jumping beyond the tolerance is not folded in") {
  CanRxConfig c;
  c.count_max_step = 3;
  Bench b(c);
  b.feed(b.rc(1));
  b.feed(b.rc(4));  // two frames lost: accepted
  CHECK(b.human().stamp == b.now);
  const MonoTime good = b.now;
  b.feed(b.rc(40));  // jump
  CHECK(b.human().stamp == good);
  CHECK(b.vehicle().rc_count.last_fault == CountFault::kJumped);
  b.feed(b.rc(41));
  CHECK(b.human().stamp == b.now);
  for (const std::uint8_t n : {254, 255, 0, 1}) {  // the count wraps at 256
    b.feed(b.rc(n));
    if (n != 254) CHECK(b.human().stamp == b.now);
  }
}

TEST_CASE("CanRx: 0x211 with a frozen count keeps the last good system state") {
  Bench b;
  hunter::SystemState s;
  s.control_mode = hunter::ControlMode::kCan;
  s.control_mode_raw = 0x01;
  s.count = 3;
  b.feed(s);
  CHECK(b.vehicle().system_t == b.now);
  CHECK(b.vehicle().control_mode == hunter::ControlMode::kCan);
  const MonoTime good = b.now;
  s.error_code = 0x0008;  // a repeated frame's content is not trusted either
  b.feed(s);
  CHECK(b.vehicle().system_t == good);
  CHECK(b.vehicle().error_code == 0);
  CHECK(b.vehicle().system_count.last_fault == CountFault::kRepeated);
}

TEST_CASE("CanRx: 0x211 state and mode are decoded fail-closed into typed enums") {
  Bench b;
  hunter::SystemState s;
  s.vehicle_state = hunter::VehicleState::kUnknown;
  s.vehicle_state_raw = 0x07;  // undocumented
  s.control_mode = hunter::ControlMode::kRc;
  s.control_mode_raw = 0x03;
  s.count = 0;
  b.feed(s);
  const VehicleFeedback v = b.vehicle();
  CHECK(v.vehicle_state == hunter::VehicleState::kUnknown);
  CHECK(v.vehicle_state_raw == 0x07);
  CHECK(v.control_mode == hunter::ControlMode::kRc);
}

TEST_CASE("CanRx: a command frame from another node is a foreign commander") {
  Bench b;
  b.feed(hunter::MotionCommand{0.5, 0.0});
  VehicleFeedback v = b.vehicle();
  CHECK(v.foreign_command_t == b.now);
  CHECK(v.foreign_command_id == 0x111);
  CHECK(v.foreign_commands == 1);
  b.feed(hunter::ControlModeCommand{0x01});
  b.feed(hunter::FaultClearCommand{0x00});
  v = b.vehicle();
  CHECK(v.foreign_command_id == 0x441);
  CHECK(v.foreign_commands == 3);
}

TEST_CASE("CanRx: driver states, BMS alarms and motion are folded in; RC off when not human") {
  CanRxConfig c;
  c.rc_is_human = false;
  Bench b(c);
  hunter::ActuatorLs ls;
  ls.motor = 2;
  ls.driver_state = hunter::kDriverOverCurrent;
  b.feed(ls);
  hunter::BmsStatus bms;
  bms.alarm1 = hunter::kBms1HighTemp;
  b.feed(bms);
  b.feed(hunter::MotionState{1.25, -0.1});
  b.feed(b.rc(1));
  const VehicleFeedback v = b.vehicle();
  CHECK(v.driver_state[1] == hunter::kDriverOverCurrent);
  CHECK(v.bms.alarm1 == hunter::kBms1HighTemp);
  CHECK(v.linear_velocity_mps == Approx(1.25));
  CHECK(v.steering_angle_rad == Approx(-0.1));
  CHECK(b.ch.human.version() == 0);  // RC is not the human source
}

// The daemon speaks protocol V2 only (0x211/0x221 feedback). A V1 vehicle (0x151 system state,
// as the SDK's protocol detection would see it) gives it no feedback, so the supervisor never
// leaves WAITING_FOR_SENSORS and never sends 0x421 to it.
TEST_CASE("CanRx: a protocol V1 vehicle (0x151) is no vehicle feedback") {
  Bench b;
  bridge::CanFrame v1;
  v1.can_id = hunter::kIdV1SystemState;
  v1.dlc = 8;
  for (int i = 0; i < 5; ++i) {
    b.now += 20ms;
    b.port.inject(v1, b.now);
    b.rx->step(0ms);
  }
  const VehicleFeedback v = b.vehicle();
  CHECK(v.system_t == MonoTime{});
  CHECK(v.motion_t == MonoTime{});
  CHECK(v.foreign_commands == 0);
}

TEST_CASE("CanRx: the fault-clear gesture is a switch moved into its position") {
  CanRxConfig c;
  c.fault_clear_switch = bridge::human::RcSwitch::kSwd;
  c.fault_clear_position = hunter::SwitchPos::kDown;
  Bench b(c);
  hunter::RcState s = b.rc(1);
  s.swd = hunter::SwitchPos::kDown;  // already down at the first frame: no gesture
  b.feed(s);
  CHECK(b.ch.fault_clear_rc.version() == 0);
  s.swd = hunter::SwitchPos::kUp;
  s.count = 2;
  b.feed(s);
  s.swd = hunter::SwitchPos::kDown;
  s.count = 3;
  b.feed(s);
  CHECK(b.ch.fault_clear_rc.version() == 1);
  s.count = 4;  // held down: not a new gesture
  b.feed(s);
  CHECK(b.ch.fault_clear_rc.version() == 1);
}

TEST_CASE("CanRx: bus events update the bus state") {
  Bench b;
  b.port.inject_event(bridge::BusEvent::kBusOff, b.now);
  b.rx->step(0ms);
  CHECK(b.vehicle().bus_state == bridge::BusState::kBusOff);
  b.port.inject_event(bridge::BusEvent::kRestarted, b.now);
  b.rx->step(0ms);
  CHECK(b.vehicle().bus_state == bridge::BusState::kErrorActive);
}

TEST_CASE("CanRx: the RC's autonomy switch (SWD) reaches the human topic beside the deadman") {
  Bench b;
  hunter::RcState s = b.rc(1);
  s.swd = hunter::SwitchPos::kDown;
  b.feed(s);
  CHECK(b.human().autonomy);
  CHECK(b.human().enabled);
  s.swd = hunter::SwitchPos::kUp;
  s.count = 2;
  b.feed(s);
  CHECK_FALSE(b.human().autonomy);
  // Mapped off (autonomy.enabled false): SWD means nothing.
  CanRxConfig off;
  off.rc.autonomy_switch = bridge::human::RcSwitch::kNone;
  Bench o(off);
  s.swd = hunter::SwitchPos::kDown;
  s.count = 3;
  o.feed(s);
  CHECK_FALSE(o.human().autonomy);
}
