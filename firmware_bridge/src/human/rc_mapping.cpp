#include "cahsor/bridge/human/rc_mapping.hpp"

namespace cahsor::bridge::human {

namespace {

std::int8_t stick(const hunter::RcState& rc, RcStick s) {
  switch (s) {
    case RcStick::kRightH:
      return rc.right_h;
    case RcStick::kRightV:
      return rc.right_v;
    case RcStick::kLeftV:
      return rc.left_v;
    case RcStick::kLeftH:
      return rc.left_h;
    case RcStick::kVarA:
      return rc.var_a;
  }
  return 0;
}

}  // namespace

hunter::SwitchPos switch_of(const hunter::RcState& rc, RcSwitch s) {
  switch (s) {
    case RcSwitch::kSwa:
      return rc.swa;
    case RcSwitch::kSwb:
      return rc.swb;
    case RcSwitch::kSwc:
      return rc.swc;
    case RcSwitch::kSwd:
      return rc.swd;
    case RcSwitch::kNone:
      break;
  }
  return hunter::SwitchPos::kInvalid;
}

HumanCommand map_rc(const hunter::RcState& rc, MonoTime stamp, std::uint64_t seq,
                    const RcMapping& m) {
  HumanCommand c;
  c.stamp = stamp;
  c.seq = seq;
  c.source = HumanSource::kRc;
  const double full = m.stick_full_scale > 0 ? m.stick_full_scale : 100.0;
  const double v = apply_deadband(m.speed_sign * stick(rc, m.speed_stick) / full, m.deadband);
  const double s = apply_deadband(m.steer_sign * stick(rc, m.steer_stick) / full, m.deadband);
  double vmax = m.max_speed_mps[0];
  if (m.speed_range_switch != RcSwitch::kNone) {
    switch (switch_of(rc, m.speed_range_switch)) {
      case hunter::SwitchPos::kUp:
        vmax = m.max_speed_mps[0];
        break;
      case hunter::SwitchPos::kMiddle:
        vmax = m.max_speed_mps[1];
        break;
      case hunter::SwitchPos::kDown:
        vmax = m.max_speed_mps[2];
        break;
      case hunter::SwitchPos::kInvalid:
        vmax = m.max_speed_mps[0];
        break;  // the lowest range
    }
  }
  c.speed_mps = v * vmax;
  c.steer_rad = s * m.max_steer_rad;
  if (m.enable_switch == RcSwitch::kNone) {
    c.enabled = true;
  } else {
    const auto pos = switch_of(rc, m.enable_switch);
    c.enabled = pos != hunter::SwitchPos::kInvalid && pos == m.enable_position;
  }
  const auto autonomy = switch_of(rc, m.autonomy_switch);  // kInvalid for kNone
  c.autonomy = autonomy != hunter::SwitchPos::kInvalid && autonomy == m.autonomy_position;
  return c;
}

}  // namespace cahsor::bridge::human
