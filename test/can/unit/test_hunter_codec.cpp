// HunterCodec: byte-exact vectors of the AgileX ugv_sdk's own protocol-V2 parser
// (src/protocol_v2/agilex_msg_parser_v2.c, compiled and run on these inputs: "sdk vector" below),
// frames from the Hunter 2.0 CAN protocol table, derived vectors for every frame, round-trip
// properties over the whole value range, every out-of-range and wrong-length case.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>

#include "cahsor/bridge/can/candump.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"

using namespace cahsor::bridge;
using namespace cahsor::bridge::hunter;

namespace {

CanFrame frame(const std::string& candump) {
  const auto r = parse_candump_line(candump);
  INFO(candump << ": " << r.error);
  REQUIRE(r.ok());
  return r.line->frame;
}

template <class T>
T decode_as(const std::string& candump) {
  const DecodeResult r = HunterCodec::decode_frame(frame(candump));
  INFO(candump << ": " << r.describe());
  REQUIRE(r.ok());
  REQUIRE(std::holds_alternative<T>(*r.message));
  return std::get<T>(*r.message);
}

std::string encoded(const HunterMessage& m) {
  return format_candump(HunterCodec::encode(m).frame);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// ugv_sdk vectors (the SDK's encoder and decoder on the inputs named in each test)
// ---------------------------------------------------------------------------------------------
TEST_CASE("sdk vector #1 motion 1.2 m/s 0.3 rad", "[codec][vector]") {
  const auto r = HunterCodec::encode(MotionCommand{1.2, 0.3});
  CHECK(format_candump(r.frame) == "111#04B000000000012C");
  CHECK(r.frame.dlc == 8);
  CHECK_FALSE(r.clamped);
}

TEST_CASE("sdk vector #2 motion reversing right turn", "[codec][vector]") {
  const auto r = HunterCodec::encode(MotionCommand{-0.5, -0.25});
  CHECK(format_candump(r.frame) == "111#FE0C00000000FF06");
  CHECK_FALSE(r.clamped);
}

TEST_CASE("sdk vector #3 motion at the SE maxima", "[codec][vector]") {
  const auto r = HunterCodec::encode(MotionCommand{4.8, 0.384});
  CHECK(format_candump(r.frame) == "111#12C0000000000180");
  CHECK_FALSE(r.clamped);
}

TEST_CASE("sdk vector #4 truncation trap: we round, the SDK truncates", "[codec][vector]") {
  // The SDK computes (int16_t)(0.251f * 1000) = (int16_t)250.99998 = 250 = 0x00FA. We round to
  // nearest, so 0.251 rad is 251 mrad = 0x00FB. This vector deliberately differs from the SDK's.
  const auto r = HunterCodec::encode(MotionCommand{0.0, 0.251});
  CHECK(format_candump(r.frame) == "111#00000000000000FB");
  // Likewise 1.004 m/s: SDK 1003 (float product truncated), ours 1004.
  CHECK(format_candump(HunterCodec::encode(MotionCommand{1.004, 0.0}).frame) ==
        "111#03EC000000000000");
}

TEST_CASE("sdk vector #5 enable commanded mode, DLC 8 as the SDK sends", "[codec][vector]") {
  const auto r = HunterCodec::encode(ControlModeCommand{kControlModeCan});
  CHECK(format_candump(r.frame) == "421#0100000000000000");
  CHECK(r.frame.dlc == 8);
}

TEST_CASE("sdk vector #6 motion state 0x221", "[codec][vector]") {
  const auto m = decode_as<MotionState>("221#04B000000000012C");
  CHECK(m.speed_mps == 1.2);
  CHECK(m.steer_rad == 0.3);
}

TEST_CASE("sdk vector #7 system state 0x211 with SE error bits", "[codec][vector]") {
  const auto s = decode_as<SystemState>("211#020300F301140007");
  CHECK(s.vehicle_state == VehicleState::kException);
  CHECK(s.vehicle_state_raw == 2);
  CHECK(s.control_mode == ControlMode::kRc);
  CHECK(s.control_mode_raw == 3);
  CHECK(s.battery_voltage_v == Approx(24.3).margin(1e-12));
  CHECK(s.error_code == 0x0114);
  CHECK(s.count == 7);
  // 0x0114 = B4.0 + B5.2 + B5.4: SE meaning motor over-temperature + RC comm lost + rear-right
  // driver comm failure (lowest bit first).
  CHECK(se_error_names(s.error_code) ==
        std::vector<std::string>{"rc_comm_lost", "rear_right_driver_comm", "motor_over_temp"});
}

TEST_CASE("sdk vector #8 BMS basic 0x361 (0.01 V voltage)", "[codec][vector]") {
  const auto b = decode_as<BmsBasic>("361#50640A5AFFEC010E");
  CHECK(b.soc_pct == 80);
  CHECK(b.soh_pct == 100);
  CHECK(b.voltage_v == Approx(26.50).margin(1e-12));
  CHECK(b.current_a == Approx(-2.0).margin(1e-12));
  CHECK(b.temperature_c == Approx(27.0).margin(1e-12));
}

TEST_CASE("sdk vector: actuator HS 0x252", "[codec][vector]") {
  const auto a = decode_as<ActuatorHs>("252#0BB8FFCE000186A0");
  CHECK(a.motor == kMotorRearRight);  // SDK motor_id 1 = our motor 2
  CHECK(a.speed_rpm == 3000);
  CHECK(a.current_a == Approx(-5.0).margin(1e-12));
  CHECK(a.position_pulses == 100000);
}

TEST_CASE("sdk vector: actuator LS 0x263", "[codec][vector]") {
  const auto a = decode_as<ActuatorLs>("263#010600232D400000");
  CHECK(a.motor == kMotorRearLeft);
  CHECK(a.driver_voltage_v == Approx(26.2).margin(1e-12));
  CHECK(a.driver_temp_c == 35);
  CHECK(a.motor_temp_c == 45);
  CHECK(a.driver_state == 0x40);
  CHECK((a.driver_state & kDriverFaultMask) == 0);  // bit6 is the enable bit, not a fault
}

TEST_CASE("sdk vector: odometry 0x311", "[codec][vector]") {
  const auto o = decode_as<Odometry>("311#00003039FFFFFF9C");
  CHECK(o.left_m == Approx(12.345).margin(1e-12));
  CHECK(o.right_m == Approx(-0.100).margin(1e-12));
}

TEST_CASE("sdk vector: RC state 0x241", "[codec][vector]") {
  const auto rc = decode_as<RcState>("241#B610F0649C000005");
  CHECK(rc.swa == SwitchPos::kUp);
  CHECK(rc.swb == SwitchPos::kMiddle);
  CHECK(rc.swc == SwitchPos::kDown);
  CHECK(rc.swd == SwitchPos::kUp);
  CHECK(rc.right_h == 16);
  CHECK(rc.right_v == -16);
  CHECK(rc.left_v == 100);
  CHECK(rc.left_h == -100);
  CHECK(rc.var_a == 0);
  CHECK(rc.count == 5);
}

TEST_CASE("Hunter 2.0 protocol table samples", "[codec][vector]") {
  CHECK(encoded(MotionCommand{0.15, 0.0}) == "111#0096000000000000");
  CHECK(encoded(MotionCommand{0.0, 0.2}) == "111#00000000000000C8");
}

TEST_CASE("sdk vector: ROS2 mapping frame, rounded", "[codec][vector]") {
  // hunter_ros2's cmd_vel mapping (v 1.0, w 0.5, HunterV2Params) gives phi_i = 0.36569 rad, which
  // the SDK sends as 03E8 0000 0000 016D (365.69 truncated to 365). Rounded to nearest it is
  // 366 = 0x016E.
  CHECK(encoded(MotionCommand{1.0, 0.36569}) == "111#03E800000000016E");
}

// ---------------------------------------------------------------------------------------------
// Derived vectors, one per frame, both directions
// ---------------------------------------------------------------------------------------------
TEST_CASE("derived: every host frame encodes and decodes", "[codec][vector]") {
  CHECK(encoded(ControlModeCommand{kControlModeStandby}) == "421#0000000000000000");
  CHECK(encoded(FaultClearCommand{kFaultClearAllSe}) == "441#0000000000000000");
  CHECK(encoded(FaultClearCommand{kFaultClearRearLeftDriverComm}) == "441#0600000000000000");
  CHECK(encoded(FaultClearCommand{kFaultClearAllH2}) == "441#FF00000000000000");
  LightCommand on;
  on.enable = true;
  on.front_mode = static_cast<std::uint8_t>(LightMode::kOn);
  on.count = 9;
  CHECK(encoded(on) == "121#0101000000000009");
  LightCommand custom{true, 3, 0x40, 2, 0x20, 0xFF};
  CHECK(encoded(custom) == "121#01034002200000FF");
  LightCommand released{false, 1, 2, 3, 4, 1};  // disabled: bytes 1..4 go out as 0
  CHECK(encoded(released) == "121#0000000000000001");
  CHECK(encoded(VersionRequest{}) == "4A1#01");
  CHECK(encoded(VersionRequest{kIdVersionRequest}) == "411#01");

  CHECK(decode_as<MotionCommand>("111#04B000000000012C") == MotionCommand{1.2, 0.3});
  CHECK(decode_as<MotionCommand>("111#ED4000000000FE70") == MotionCommand{-4.8, -0.4});
  CHECK(decode_as<ControlModeCommand>("421#01").mode == kControlModeCan);  // DLC 1 (docs)
  CHECK(decode_as<ControlModeCommand>("421#0100000000000000").mode == kControlModeCan);
  CHECK(decode_as<FaultClearCommand>("441#05").code == kFaultClearRearRightDriverComm);
  CHECK(decode_as<LightCommand>("121#01034002200000FF") == custom);
  CHECK(decode_as<VersionRequest>("4A1#01").id == kIdVersionResponse);
  CHECK(decode_as<VersionRequest>("411#01").id == kIdVersionRequest);
}

TEST_CASE("derived: every robot frame encodes byte-exact", "[codec][vector]") {
  SystemState s;
  s.vehicle_state = VehicleState::kNormal;
  s.control_mode = ControlMode::kCan;
  s.battery_voltage_v = 25.8;
  s.error_code = kSeErrRcCommLost | kSeErrEStop;
  s.count = 0x2A;
  CHECK(encoded(s) == "211#000101020084002A");
  s.control_mode = ControlMode::kRc;  // canonical RC byte is 0x03 (SE-MAN)
  CHECK(encoded(s) == "211#000301020084002A");
  s.control_mode_raw = 0x02;  // a raw 0x02 that also means RC is kept
  CHECK(encoded(s) == "211#000201020084002A");

  CHECK(encoded(MotionState{-1.5, 0.123}) == "221#FA2400000000007B");
  RcState rc;
  rc.swa = SwitchPos::kDown;
  rc.swb = SwitchPos::kUp;
  rc.swc = SwitchPos::kMiddle;
  rc.swd = SwitchPos::kDown;
  rc.right_h = -1;
  rc.left_v = 127;
  rc.var_a = -128;
  rc.count = 3;
  // SWA 11, SWB 10 <<2, SWC 01 <<4, SWD 11 <<6 = 0b11011011 = 0xDB
  CHECK(encoded(rc) == "241#DBFF007F00800003");
  ActuatorHs hs{kMotorSteering, -120, 1.5, -2};
  CHECK(encoded(hs) == "251#FF88000FFFFFFFFE");
  ActuatorLs ls{kMotorRearRight, 24.6, -5, -10, kDriverOverCurrent | kDriverEnableBit};
  CHECK(encoded(ls) == "262#00F6FFFBF6440000");
  CHECK(encoded(Odometry{-1.0, 2147483.647}) == "311#FFFFFC187FFFFFFF");
  BmsBasic b{55, 98, 25.43, 12.3, -4.5};
  CHECK(encoded(b) == "361#376209EF007BFFD3");
  BmsStatus st{kBms1UnderVoltage | kBms1HighTemp, kBms2ChargeOverCurrent, kBms1LowTemp, 0};
  CHECK(encoded(st) == "362#0C011000");
  VersionChunk v;
  const std::string text = "HSE V1.2";
  std::copy(text.begin(), text.end(), v.bytes.begin());
  CHECK(encoded(v) == "4A1#4853452056312E32");
  CHECK(decode_as<VersionChunk>("4A1#4853452056312E32").printable() == "HSE V1.2");
  CHECK(decode_as<VersionChunk>("4A1#41420A7F43440045").printable() == "AB  CD E");
  LightState lsd = decode_as<LightState>("231#0101000000000011");
  CHECK(lsd.enable);
  CHECK(lsd.front_mode == 1);
  CHECK(lsd.count == 0x11);
  CHECK(format_candump(HunterCodec::encode(lsd).frame) == "231#0101000000000011");
}

TEST_CASE("derived: BMS status accepts DLC 4..8, reads B0..B3", "[codec]") {
  CHECK(decode_as<BmsStatus>("362#0C011000") == BmsStatus{0x0C, 0x01, 0x10, 0x00});
  CHECK(decode_as<BmsStatus>("362#0C01100000000000") == BmsStatus{0x0C, 0x01, 0x10, 0x00});
}

TEST_CASE("SE error names cover every bit", "[codec]") {
  CHECK(se_error_names(0).empty());
  const auto all = se_error_names(0xFFFF);
  REQUIRE(all.size() == 16);
  CHECK(all[0] == "battery_under_voltage");
  CHECK(all[1] == "steer_zero_setting_error");
  CHECK(all[3] == "steer_driver_comm");
  CHECK(all[5] == "rear_left_driver_comm");
  CHECK(all[6] == "reserved_bit_6");
  CHECK(all[7] == "estop");
  CHECK(all[9] == "driver_over_current");
  CHECK(all[10] == "driver_status_error");
  CHECK(all[15] == "reserved_bit_15");
  CHECK(se_error_names(kSeErrKnownMask).size() == 10);
}

TEST_CASE("0x211 vehicle state and control mode bytes", "[codec]") {
  CHECK(decode_as<SystemState>("211#0000000000000000").vehicle_state == VehicleState::kNormal);
  CHECK(decode_as<SystemState>("211#0100000000000000").vehicle_state == VehicleState::kEStop);
  CHECK(decode_as<SystemState>("211#0700000000000000").vehicle_state == VehicleState::kUnknown);
  CHECK(decode_as<SystemState>("211#0001000000000000").control_mode == ControlMode::kCan);
  CHECK(decode_as<SystemState>("211#0002000000000000").control_mode == ControlMode::kRc);
  CHECK(decode_as<SystemState>("211#0003000000000000").control_mode == ControlMode::kRc);
  CHECK(decode_as<SystemState>("211#0009000000000000").control_mode == ControlMode::kUnknown);
  CHECK(decode_as<SystemState>("211#0000FFFF00000000").battery_voltage_v ==
        Approx(6553.5).margin(1e-9));
}

TEST_CASE("0x241 undocumented switch patterns decode as Invalid", "[codec]") {
  // SWA 00, SWB 00, SWC 00, SWD 01 (01 on a 2-way switch has no meaning)
  const auto rc = decode_as<RcState>("241#4000000000000000");
  CHECK(rc.swa == SwitchPos::kInvalid);
  CHECK(rc.swb == SwitchPos::kInvalid);
  CHECK(rc.swc == SwitchPos::kInvalid);
  CHECK(rc.swd == SwitchPos::kInvalid);
  // and re-encode keeps exactly what was received
  CHECK(format_candump(HunterCodec::encode(rc).frame) == "241#4000000000000000");
}

// ---------------------------------------------------------------------------------------------
// Round-trip properties over the whole range
// ---------------------------------------------------------------------------------------------
TEST_CASE("0x111 every mm/s in +-4800 and every mrad in +-400 round-trips", "[codec][property]") {
  for (int mm = -kMaxSpeedMmps; mm <= kMaxSpeedMmps; ++mm) {
    const auto r = HunterCodec::encode(MotionCommand{mm / 1000.0, 0.0});
    REQUIRE_FALSE(r.clamped);
    const auto raw = static_cast<std::int16_t>((r.frame.data[0] << 8) | r.frame.data[1]);
    REQUIRE(raw == mm);
    const auto back = std::get<MotionCommand>(*HunterCodec::decode_frame(r.frame).message);
    REQUIRE(back.speed_mps == mm / 1000.0);
  }
  for (int mrad = -kMaxSteerMrad; mrad <= kMaxSteerMrad; ++mrad) {
    const auto r = HunterCodec::encode(MotionCommand{0.0, mrad / 1000.0});
    REQUIRE_FALSE(r.clamped);
    const auto raw = static_cast<std::int16_t>((r.frame.data[6] << 8) | r.frame.data[7]);
    REQUIRE(raw == mrad);
    const auto back = std::get<MotionCommand>(*HunterCodec::decode_frame(r.frame).message);
    REQUIRE(back.steer_rad == mrad / 1000.0);
  }
}

TEST_CASE("0x111 rounds to nearest everywhere (half away from zero)", "[codec][property]") {
  for (int mm = -kMaxSpeedMmps + 1; mm < kMaxSpeedMmps; ++mm) {
    const double below = (mm - 0.4) / 1000.0;
    const double above = (mm + 0.4) / 1000.0;
    for (const double v : {below, above}) {
      const auto r = HunterCodec::encode(MotionCommand{v, 0.0});
      const auto raw = static_cast<std::int16_t>((r.frame.data[0] << 8) | r.frame.data[1]);
      REQUIRE(raw == mm);
    }
  }
}

TEST_CASE("decode then encode is byte-exact for every robot frame (random payloads)",
          "[codec][property]") {
  // Per id: the bytes the encoder owns (reserved bytes are always sent as 0).
  struct Case {
    std::uint32_t id;
    std::array<std::uint8_t, 8> keep;
  };
  // (0x111 is left out: random speeds exceed the SE limits; its full range is tested above.)
  const std::array<Case, 12> cases{{
      {kIdSystemState, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
      {kIdMotionState, {0xFF, 0xFF, 0, 0, 0, 0, 0xFF, 0xFF}},
      {kIdRcState, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0, 0xFF}},
      {kIdActuatorHs1, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
      {kIdActuatorHs1 + 1, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
      {kIdActuatorHs1 + 2, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
      {kIdActuatorLs1, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0, 0}},
      {kIdActuatorLs1 + 1, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0, 0}},
      {kIdActuatorLs1 + 2, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0, 0}},
      {kIdOdometry, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
      {kIdBmsBasic, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
      {kIdVersionResponse, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}},
  }};
  std::mt19937 rng(12345);
  for (const Case& c : cases) {
    for (int i = 0; i < 20000; ++i) {
      CanFrame f;
      f.can_id = c.id;
      f.dlc = 8;
      for (auto& b : f.data) {
        b = static_cast<std::uint8_t>(rng());
      }
      const DecodeResult d = HunterCodec::decode_frame(f);
      REQUIRE(d.ok());
      const EncodeResult e = HunterCodec::encode(*d.message);
      INFO(format_candump(f) << " -> " << format_candump(e.frame));
      REQUIRE_FALSE(e.clamped);
      REQUIRE(e.frame.can_id == f.can_id);
      REQUIRE(e.frame.dlc == 8);
      for (std::size_t k = 0; k < 8; ++k) {
        REQUIRE(e.frame.data[k] == (f.data[k] & c.keep[k]));
      }
    }
  }
}

TEST_CASE("0x311 odometry round-trips every s32 boundary and a sweep", "[codec][property]") {
  for (const std::int64_t mm :
       {std::int64_t{INT32_MIN}, std::int64_t{-1}, std::int64_t{0}, std::int64_t{1},
        std::int64_t{INT32_MAX}, std::int64_t{16777217}, std::int64_t{-16777217}}) {
    const auto r = HunterCodec::encode(Odometry{static_cast<double>(mm) / 1000.0, 0.0});
    REQUIRE_FALSE(r.clamped);
    const auto o = std::get<Odometry>(*HunterCodec::decode_frame(r.frame).message);
    REQUIRE(std::llround(o.left_m * 1000.0) == mm);
  }
}

// ---------------------------------------------------------------------------------------------
// Out of range
// ---------------------------------------------------------------------------------------------
TEST_CASE("0x111 clamps to the SE limits and reports it", "[codec][range]") {
  struct C {
    double v, s;
    const char* out;
    bool clamped;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const C cases[] = {
      {4.8004, 0.0, "111#12C0000000000000", false},  // rounds to 4800: within the limit
      {4.8006, 0.0, "111#12C0000000000000", true},
      {-4.8006, 0.0, "111#ED40000000000000", true},
      {10.0, 0.0, "111#12C0000000000000", true},
      {40.0, 0.0, "111#12C0000000000000", true},  // the SDK sends -25536 here (UB)
      {1e300, 0.0, "111#12C0000000000000", true},
      {-inf, 0.0, "111#0000000000000000", true},  // non-finite: 0, never a limit
      {nan, 0.0, "111#0000000000000000", true},
      {0.0, 0.4004, "111#0000000000000190", false},
      {0.0, 0.4006, "111#0000000000000190", true},
      {0.0, -0.5, "111#000000000000FE70", true},
      {0.0, inf, "111#0000000000000000", true},
      {0.0, nan, "111#0000000000000000", true},
      {-7.0, -7.0, "111#ED4000000000FE70", true},
  };
  for (const C& c : cases) {
    const auto r = HunterCodec::encode(MotionCommand{c.v, c.s});
    INFO(c.v << ", " << c.s);
    CHECK(format_candump(r.frame) == c.out);
    CHECK(r.clamped == c.clamped);
  }
}

TEST_CASE("robot-frame encoders saturate out-of-range fields and report it", "[codec][range]") {
  CHECK(HunterCodec::encode(MotionState{40.0, 0.0}).clamped);
  CHECK(encoded(MotionState{40.0, -40.0}) == "221#7FFF000000008000");
  SystemState s;
  s.battery_voltage_v = -1.0;
  CHECK(HunterCodec::encode(s).clamped);
  s.battery_voltage_v = 7000.0;
  CHECK(HunterCodec::encode(s).clamped);
  CHECK(HunterCodec::encode(ActuatorHs{0, 0, 0.0, 0}).clamped);  // motor 0 -> 1
  CHECK(HunterCodec::encode(ActuatorHs{4, 0, 0.0, 0}).frame.can_id == 0x253);
  CHECK(HunterCodec::encode(ActuatorHs{1, 0, 5000.0, 0}).clamped);
  CHECK(HunterCodec::encode(ActuatorLs{1, 24.0, 0, 0, 0}).clamped == false);
  CHECK(HunterCodec::encode(ActuatorLs{1, -0.1, 0, 0, 0}).clamped);
  CHECK(HunterCodec::encode(Odometry{3e6, 0.0}).clamped);
  CHECK(HunterCodec::encode(BmsBasic{0, 0, 700.0, 0.0, 0.0}).clamped);
  CHECK(HunterCodec::encode(BmsBasic{0, 0, 0.0, std::nan(""), 0.0}).clamped);
  CHECK(HunterCodec::encode(VersionRequest{0x123}).clamped);
}

// ---------------------------------------------------------------------------------------------
// Wrong length, unknown ids, non-Hunter frames
// ---------------------------------------------------------------------------------------------
TEST_CASE("every known id with every DLC it never has is a counted WrongDlc", "[codec][length]") {
  const std::uint32_t known[] = {0x111, 0x121, 0x421, 0x441, 0x411, 0x4A1, 0x211,
                                 0x221, 0x231, 0x241, 0x251, 0x252, 0x253, 0x261,
                                 0x262, 0x263, 0x311, 0x361, 0x362};
  HunterCodec codec;
  std::uint64_t wrong = 0;
  std::uint64_t ok = 0;
  for (const std::uint32_t id : known) {
    const std::uint16_t mask = HunterCodec::accepted_dlcs(id);
    REQUIRE(mask != 0);
    for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) {
      CanFrame f;
      f.can_id = id;
      f.dlc = dlc;
      const DecodeResult r = codec.decode(f);
      if ((mask >> dlc) & 1U) {
        CHECK(r.ok());
        ++ok;
      } else {
        INFO(r.describe());
        CHECK(r.status == DecodeStatus::kWrongDlc);
        CHECK_FALSE(r.message.has_value());
        ++wrong;
      }
    }
  }
  CHECK(codec.counters().wrong_dlc == wrong);
  CHECK(codec.counters().decoded == ok);
  // The documented decisions, spelled out:
  CHECK(HunterCodec::accepted_dlcs(0x421) == ((1U << 1) | (1U << 8)));
  CHECK(HunterCodec::accepted_dlcs(0x441) == ((1U << 1) | (1U << 8)));
  CHECK(HunterCodec::accepted_dlcs(0x111) == (1U << 8));
  CanFrame f = frame("211#0001");
  CHECK(HunterCodec::decode_frame(f).describe() == "0x211 system_state: wrong DLC 2 (expected 8)");
  CHECK(HunterCodec::decode_frame(frame("421#0100")).describe() ==
        "0x421 control_mode: wrong DLC 2 (expected 1 or 8)");
}

TEST_CASE("a DLC above 8 is a wrong length, not a crash", "[codec][length]") {
  CanFrame f;
  f.can_id = kIdSystemState;
  f.dlc = 15;
  CHECK(HunterCodec::decode_frame(f).status == DecodeStatus::kWrongDlc);
}

TEST_CASE("every unknown 11-bit id is ignored and counted", "[codec][length]") {
  HunterCodec codec;
  std::uint64_t unknown = 0;
  for (std::uint32_t id = 0; id <= kCanSffMask; ++id) {
    CanFrame f;
    f.can_id = id;
    f.dlc = 8;
    const DecodeResult r = codec.decode(f);
    if (HunterCodec::accepted_dlcs(id) == 0) {
      REQUIRE(r.status == DecodeStatus::kUnknownId);
      REQUIRE_FALSE(r.message.has_value());
      ++unknown;
    }
  }
  CHECK(unknown == 2048 - 19);
  CHECK(codec.counters().unknown_id == unknown);
  CHECK(HunterCodec::decode_frame(frame("151#0000000000000000")).status ==
        DecodeStatus::kUnknownId);  // V1 system state: not a V2 frame
  CHECK(HunterCodec::decode_frame(frame("7FF#")).describe() == "0x7FF: unknown id, ignored");
}

TEST_CASE("extended, remote and error frames are not Hunter frames", "[codec][length]") {
  HunterCodec codec;
  CHECK(codec.decode(CanFrame::extended(0x211, std::array<std::uint8_t, 8>{})).status ==
        DecodeStatus::kNotHunterFrame);
  CHECK(codec.decode(CanFrame::remote(0x211, 8)).status == DecodeStatus::kNotHunterFrame);
  CHECK(codec.decode(error_frame_for(BusEvent::kBusOff)).status == DecodeStatus::kNotHunterFrame);
  CHECK(codec.counters().not_hunter == 3);
  CHECK(codec.counters().decoded == 0);
}

TEST_CASE("frame names", "[codec]") {
  CHECK(std::string(frame_name(0x111)) == "motion_command");
  CHECK(std::string(frame_name(0x253)) == "actuator_hs");
  CHECK(std::string(frame_name(0x262)) == "actuator_ls");
  CHECK(std::string(frame_name(0x4A1)) == "version");
  CHECK(std::string(frame_name(0x123)) == "unknown");
}
