// Human-input mapping: the RC transmitter from CAN 0x241 (decoded by the CAN engineer's
// HunterCodec), gamepad events (joystick API and evdev) and the deadband.
#include <catch2/catch.hpp>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/human/gamepad.hpp"
#include "cahsor/bridge/human/rc_mapping.hpp"
#include "test_util.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using namespace cahsor::bridge::human;

namespace {
hunter::RcState decode_rc(const std::string& hexbytes) {
  auto d = sensors_test::hex(hexbytes);
  auto r = hunter::HunterCodec::decode_frame(CanFrame::standard(0x241, d));
  REQUIRE(r.ok());
  return std::get<hunter::RcState>(*r.message);
}
}  // namespace

TEST_CASE("human: deadband is continuous and saturates") {
  CHECK(apply_deadband(0.04, 0.05) == 0.0);
  CHECK(apply_deadband(-0.05, 0.05) == 0.0);
  CHECK(apply_deadband(1.0, 0.05) == Approx(1.0));
  CHECK(apply_deadband(-2.0, 0.05) == Approx(-1.0));
  CHECK(apply_deadband(0.525, 0.05) == Approx(0.5));
  CHECK(apply_deadband(std::nan(""), 0.05) == 0.0);
}

TEST_CASE("human: RC 0x241 reference frame maps to speed, steering and deadman") {
  // B6 10 F0 64 9C 00 00 05: SWA up, SWB middle, SWC down, SWD up; right-H +16, right-V -16,
  // left-V +100, left-H -100 (as the ugv_sdk protocol-V2 parser decodes it).
  auto rc = decode_rc("B6 10 F0 64 9C 00 00 05");
  CHECK(rc.swc == hunter::SwitchPos::kDown);
  RcMapping m;
  const MonoTime t{std::chrono::seconds(3)};
  auto c = map_rc(rc, t, 1, m);
  CHECK(c.source == HumanSource::kRc);
  CHECK(c.stamp == t);
  CHECK(c.speed_mps == Approx(4.8));  // full forward, SWC down = 4.8 m/s range
  CHECK(c.steer_rad == Approx(-(0.16 - 0.05) / 0.95 * 0.4));  // right = negative angle
  CHECK_FALSE(c.enabled);                                     // SWA up: deadman not engaged
  // SWA down engages; SWC up selects the 1.5 m/s range.
  rc.swa = hunter::SwitchPos::kDown;
  rc.swc = hunter::SwitchPos::kUp;
  rc.left_v = -50;
  c = map_rc(rc, t, 2, m);
  CHECK(c.enabled);
  CHECK(c.speed_mps == Approx(-(0.5 - 0.05) / 0.95 * 1.5));
  // An undocumented switch pattern never enables and picks the lowest range.
  rc.swa = hunter::SwitchPos::kInvalid;
  rc.swc = hunter::SwitchPos::kInvalid;
  rc.left_v = 100;
  c = map_rc(rc, t, 3, m);
  CHECK_FALSE(c.enabled);
  CHECK(c.speed_mps == Approx(1.5));
  // Sticks beyond the nominal +-100 clamp.
  rc.left_v = 127;
  rc.swc = hunter::SwitchPos::kMiddle;
  CHECK(map_rc(rc, t, 4, m).speed_mps == Approx(3.0));
  // Other sticks and signs by configuration.
  RcMapping alt;
  alt.speed_stick = RcStick::kRightV;
  alt.steer_stick = RcStick::kLeftH;
  alt.steer_sign = 1.0;
  alt.enable_switch = RcSwitch::kNone;
  alt.speed_range_switch = RcSwitch::kNone;
  alt.max_speed_mps = {2.0, 2.0, 2.0};
  auto rc2 = decode_rc("B6 10 F0 64 9C 00 00 05");
  auto a = map_rc(rc2, t, 5, alt);
  CHECK(a.enabled);
  CHECK(a.speed_mps == Approx(-(0.16 - 0.05) / 0.95 * 2.0));
  CHECK(a.steer_rad == Approx(-0.4));
  // The autonomy switch (SWD down by default) is reported, never as the deadman.
  CHECK_FALSE(a.autonomy);  // SWD up in the reference frame
  rc2.swd = hunter::SwitchPos::kDown;
  CHECK(map_rc(rc2, t, 6, m).autonomy);
  CHECK_FALSE(map_rc(rc2, t, 6, m).enabled);  // SWA still up
  rc2.swd = hunter::SwitchPos::kInvalid;
  CHECK_FALSE(map_rc(rc2, t, 7, m).autonomy);
  RcMapping no_auto;
  no_auto.autonomy_switch = RcSwitch::kNone;
  rc2.swd = hunter::SwitchPos::kDown;
  CHECK_FALSE(map_rc(rc2, t, 8, no_auto).autonomy);
  RcSource src;
  CHECK(src.on_rc_state(rc2, t).seq == 1);
  CHECK(src.on_rc_state(rc2, t).seq == 2);
}

TEST_CASE("human: joystick API events map axes and deadman") {
  GamepadConfig cfg;  // axis 1 speed (up negative), axis 3 steer (right positive), button 4
  GamepadMapper m(cfg);
  auto ev = [](std::uint8_t type, std::uint8_t number, std::int16_t value) {
    js_event e{};
    e.type = type;
    e.number = number;
    e.value = value;
    return e;
  };
  CHECK(m.on_event(ev(JS_EVENT_AXIS | JS_EVENT_INIT, 1, 0)));
  CHECK_FALSE(m.on_event(ev(JS_EVENT_AXIS, 0, 1234)));  // unmapped axis
  CHECK(m.on_event(ev(JS_EVENT_AXIS, 1, -32767)));      // stick fully up
  CHECK(m.on_event(ev(JS_EVENT_AXIS, 3, 16384)));       // half right
  auto c = m.command(MonoTime{}, 1);
  CHECK(c.source == HumanSource::kGamepad);
  CHECK(c.speed_mps == Approx(1.5));
  CHECK(c.steer_rad == Approx(-((16384.0 / 32767.0) - 0.08) / 0.92 * 0.4).margin(1e-4));
  CHECK_FALSE(c.enabled);
  CHECK(m.on_event(ev(JS_EVENT_BUTTON, 4, 1)));
  CHECK(m.command(MonoTime{}, 2).enabled);
  CHECK_FALSE(m.on_event(ev(JS_EVENT_BUTTON, 6, 1)));  // unmapped button
  CHECK(m.on_event(ev(JS_EVENT_BUTTON, 4, 0)));
  CHECK_FALSE(m.command(MonoTime{}, 3).enabled);
  m.reset();
  CHECK(m.command(MonoTime{}, 4).speed_mps == 0.0);
}

TEST_CASE("human: the gamepad's autonomy button is reported apart from the deadman") {
  GamepadConfig cfg;  // autonomy = button 5 (RB)
  GamepadMapper m(cfg);
  js_event e{};
  e.type = JS_EVENT_BUTTON;
  e.number = 5;
  e.value = 1;
  CHECK(m.on_event(e));
  auto c = m.command(MonoTime{}, 1);
  CHECK(c.autonomy);
  CHECK_FALSE(c.enabled);  // the deadman is its own button
  e.value = 0;
  CHECK(m.on_event(e));
  CHECK_FALSE(m.command(MonoTime{}, 2).autonomy);
  e.value = 1;
  m.on_event(e);
  m.reset();  // an unplug releases it
  CHECK_FALSE(m.command(MonoTime{}, 3).autonomy);
  // evdev: a key code; -1 maps no button at all.
  GamepadConfig ev_cfg;
  ev_cfg.api = GamepadApi::kEvdev;
  ev_cfg.deadman_button = BTN_TL;
  ev_cfg.autonomy_button = BTN_TR;
  GamepadMapper ev_m(ev_cfg);
  input_event k{};
  k.type = EV_KEY;
  k.code = BTN_TR;
  k.value = 1;
  CHECK(ev_m.on_event(k));
  CHECK(ev_m.command(MonoTime{}, 1).autonomy);
  CHECK_FALSE(ev_m.command(MonoTime{}, 1).enabled);
  GamepadConfig none;
  none.autonomy_button = -1;
  GamepadMapper n(none);
  CHECK_FALSE(n.on_event(e));
  CHECK_FALSE(n.command(MonoTime{}, 1).autonomy);
  GamepadConfig ev_none = ev_cfg;
  ev_none.autonomy_button = -1;
  GamepadMapper en(ev_none);
  CHECK_FALSE(en.on_event(k));
}

TEST_CASE("human: evdev events with a device-specific axis range") {
  GamepadConfig cfg;
  cfg.api = GamepadApi::kEvdev;
  cfg.speed_axis = {ABS_Y, -1.0, 0, 255};
  cfg.steer_axis = {ABS_RX, -1.0, 0, 255};
  cfg.deadman_button = BTN_TL;
  cfg.deadband = 0.0;
  GamepadMapper m(cfg);
  auto ev = [](std::uint16_t type, std::uint16_t code, std::int32_t value) {
    input_event e{};
    e.type = type;
    e.code = code;
    e.value = value;
    return e;
  };
  CHECK(m.on_event(ev(EV_ABS, ABS_Y, 0)));  // fully up = forward
  CHECK(m.on_event(ev(EV_ABS, ABS_RX, 255)));
  CHECK(m.on_event(ev(EV_KEY, BTN_TL, 1)));
  CHECK_FALSE(m.on_event(ev(EV_SYN, SYN_REPORT, 0)));
  auto c = m.command(MonoTime{}, 1);
  CHECK(c.speed_mps == Approx(1.5));
  CHECK(c.steer_rad == Approx(-0.4));
  CHECK(c.enabled);
  m.set_axis_range(ABS_Y, -100, 100);
  CHECK(m.on_event(ev(EV_ABS, ABS_Y, 50)));
  CHECK(m.command(MonoTime{}, 2).speed_mps == Approx(-0.75));
}
