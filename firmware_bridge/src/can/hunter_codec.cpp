#include "cahsor/bridge/can/hunter_codec.hpp"

#include <cmath>
#include <limits>
#include <string>

namespace cahsor::bridge::hunter {

namespace {

// ---- big-endian field access ----
void put_u16(CanFrame& f, std::size_t off, std::uint16_t v) {
  f.data[off] = static_cast<std::uint8_t>(v >> 8);
  f.data[off + 1] = static_cast<std::uint8_t>(v);
}
void put_s16(CanFrame& f, std::size_t off, std::int16_t v) {
  put_u16(f, off, static_cast<std::uint16_t>(v));
}
void put_s32(CanFrame& f, std::size_t off, std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  f.data[off] = static_cast<std::uint8_t>(u >> 24);
  f.data[off + 1] = static_cast<std::uint8_t>(u >> 16);
  f.data[off + 2] = static_cast<std::uint8_t>(u >> 8);
  f.data[off + 3] = static_cast<std::uint8_t>(u);
}
std::uint16_t get_u16(const CanFrame& f, std::size_t off) {
  return static_cast<std::uint16_t>((f.data[off] << 8) | f.data[off + 1]);
}
std::int16_t get_s16(const CanFrame& f, std::size_t off) {
  return static_cast<std::int16_t>(get_u16(f, off));
}
std::int32_t get_s32(const CanFrame& f, std::size_t off) {
  const std::uint32_t u = (std::uint32_t{f.data[off]} << 24) |
                          (std::uint32_t{f.data[off + 1]} << 16) |
                          (std::uint32_t{f.data[off + 2]} << 8) | std::uint32_t{f.data[off + 3]};
  return static_cast<std::int32_t>(u);
}

// value * scale rounded to nearest and limited to [lo, hi]; non-finite -> 0. Sets `clamped`.
std::int64_t scaled(double value, double scale, std::int64_t lo, std::int64_t hi, bool& clamped) {
  if (!std::isfinite(value)) {
    clamped = true;
    return 0 < lo ? lo : (0 > hi ? hi : 0);
  }
  const double x = value * scale;
  // Outside this the double -> integer conversion itself would be undefined.
  if (x >= 9.0e15) {
    clamped = true;
    return hi;
  }
  if (x <= -9.0e15) {
    clamped = true;
    return lo;
  }
  const std::int64_t r = std::llround(x);
  if (r > hi) {
    clamped = true;
    return hi;
  }
  if (r < lo) {
    clamped = true;
    return lo;
  }
  return r;
}

template <class T>
T scaled_as(double value, double scale, bool& clamped) {
  return static_cast<T>(
      scaled(value, scale, std::numeric_limits<T>::min(), std::numeric_limits<T>::max(), clamped));
}

CanFrame std_frame(std::uint32_t id, std::uint8_t dlc) {
  CanFrame f;
  f.can_id = id;
  f.dlc = dlc;
  return f;
}

std::uint8_t vehicle_state_byte(VehicleState s, std::uint8_t raw) {
  switch (s) {
    case VehicleState::kNormal:
      return 0x00;
    case VehicleState::kEStop:
      return 0x01;
    case VehicleState::kException:
      return 0x02;
    case VehicleState::kUnknown:
      return raw;
  }
  return raw;
}
VehicleState vehicle_state_of(std::uint8_t b) {
  switch (b) {
    case 0x00:
      return VehicleState::kNormal;
    case 0x01:
      return VehicleState::kEStop;
    case 0x02:
      return VehicleState::kException;
    default:
      return VehicleState::kUnknown;
  }
}
ControlMode control_mode_of(std::uint8_t b) {
  switch (b) {
    case 0x00:
      return ControlMode::kStandby;
    case 0x01:
      return ControlMode::kCan;
    case 0x02:  // H2-XLSX and an SE user report
    case 0x03:  // SE-MAN and the SDK enum
      return ControlMode::kRc;
    default:
      return ControlMode::kUnknown;
  }
}
std::uint8_t control_mode_byte(ControlMode m, std::uint8_t raw) {
  // Keep the raw byte when it means the same (so decode -> encode is byte-exact), else canonical.
  if (control_mode_of(raw) == m) return raw;
  switch (m) {
    case ControlMode::kStandby:
      return 0x00;
    case ControlMode::kCan:
      return 0x01;
    case ControlMode::kRc:
      return 0x03;
    case ControlMode::kUnknown:
      return raw;
  }
  return raw;
}

SwitchPos switch_of(std::uint8_t bits, bool three_way) {
  switch (bits & 0x3) {
    case 0b10:
      return SwitchPos::kUp;
    case 0b11:
      return SwitchPos::kDown;
    case 0b01:
      return three_way ? SwitchPos::kMiddle : SwitchPos::kInvalid;
    default:
      return SwitchPos::kInvalid;
  }
}

CanFrame light_frame(std::uint32_t id, const LightCommand& m) {
  CanFrame f = std_frame(id, 8);
  f.data[0] = m.enable ? 0x01 : 0x00;
  if (m.enable) {
    f.data[1] = m.front_mode;
    f.data[2] = m.front_custom;
    f.data[3] = m.rear_mode;
    f.data[4] = m.rear_custom;
  }
  f.data[7] = m.count;
  return f;
}
LightCommand light_of(const CanFrame& f) {
  LightCommand m;
  m.enable = f.data[0] != 0;
  m.front_mode = f.data[1];
  m.front_custom = f.data[2];
  m.rear_mode = f.data[3];
  m.rear_custom = f.data[4];
  m.count = f.data[7];
  return m;
}

constexpr std::uint16_t dlc_bit(unsigned n) {
  return static_cast<std::uint16_t>(1U << n);
}

std::string dlc_list(std::uint16_t mask) {
  std::string s;
  for (unsigned n = 0; n <= 8; ++n) {
    if ((mask & dlc_bit(n)) == 0) continue;
    if (!s.empty()) s += " or ";
    s += std::to_string(n);
  }
  return s;
}

std::string hex_id(std::uint32_t id) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string s = "0x";
  bool started = false;
  for (int shift = 28; shift >= 0; shift -= 4) {
    const auto nib = (id >> shift) & 0xF;
    if (nib == 0 && !started && shift > 8) continue;
    started = true;
    s += kHex[nib];
  }
  return s;
}

}  // namespace

// ---- names ----
const char* to_string(ControlMode m) {
  switch (m) {
    case ControlMode::kStandby:
      return "standby";
    case ControlMode::kCan:
      return "can";
    case ControlMode::kRc:
      return "rc";
    case ControlMode::kUnknown:
      return "unknown";
  }
  return "unknown";
}
const char* to_string(VehicleState s) {
  switch (s) {
    case VehicleState::kNormal:
      return "normal";
    case VehicleState::kEStop:
      return "estop";
    case VehicleState::kException:
      return "exception";
    case VehicleState::kUnknown:
      return "unknown";
  }
  return "unknown";
}
const char* to_string(SwitchPos p) {
  switch (p) {
    case SwitchPos::kUp:
      return "up";
    case SwitchPos::kMiddle:
      return "middle";
    case SwitchPos::kDown:
      return "down";
    case SwitchPos::kInvalid:
      return "invalid";
  }
  return "invalid";
}
const char* to_string(DecodeStatus s) {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kUnknownId:
      return "unknown_id";
    case DecodeStatus::kWrongDlc:
      return "wrong_dlc";
    case DecodeStatus::kNotHunterFrame:
      return "not_hunter_frame";
  }
  return "unknown";
}

const char* frame_name(std::uint32_t id) {
  switch (id) {
    case kIdMotionCommand:
      return "motion_command";
    case kIdLightCommand:
      return "light_command";
    case kIdControlMode:
      return "control_mode";
    case kIdFaultClear:
      return "fault_clear";
    case kIdVersionRequest:
      return "version_request";
    case kIdVersionResponse:
      return "version";
    case kIdSystemState:
      return "system_state";
    case kIdMotionState:
      return "motion_state";
    case kIdLightState:
      return "light_state";
    case kIdRcState:
      return "rc_state";
    case kIdActuatorHs1:
    case kIdActuatorHs1 + 1:
    case kIdActuatorHs1 + 2:
      return "actuator_hs";
    case kIdActuatorLs1:
    case kIdActuatorLs1 + 1:
    case kIdActuatorLs1 + 2:
      return "actuator_ls";
    case kIdOdometry:
      return "odometry";
    case kIdBmsBasic:
      return "bms_basic";
    case kIdBmsStatus:
      return "bms_status";
    case kIdV1SystemState:
      return "v1_system_state";
    default:
      return "unknown";
  }
}

std::vector<std::string> se_error_names(std::uint16_t error_code) {
  static constexpr const char* kNames[16] = {"battery_under_voltage",
                                             "steer_zero_setting_error",
                                             "rc_comm_lost",
                                             "steer_driver_comm",
                                             "rear_right_driver_comm",
                                             "rear_left_driver_comm",
                                             nullptr,
                                             "estop",
                                             "motor_over_temp",
                                             "driver_over_current",
                                             "driver_status_error",
                                             nullptr,
                                             nullptr,
                                             nullptr,
                                             nullptr,
                                             nullptr};
  std::vector<std::string> out;
  for (unsigned bit = 0; bit < 16; ++bit) {
    if ((error_code & (1U << bit)) == 0) continue;
    out.emplace_back(kNames[bit] != nullptr ? std::string(kNames[bit])
                                            : "reserved_bit_" + std::to_string(bit));
  }
  return out;
}

std::uint8_t rc_switch_bits(SwitchPos p, bool three_way) {
  switch (p) {
    case SwitchPos::kUp:
      return 0b10;
    case SwitchPos::kDown:
      return 0b11;
    case SwitchPos::kMiddle:
      return three_way ? 0b01 : 0b00;
    case SwitchPos::kInvalid:
      return 0b00;
  }
  return 0b00;
}

std::string VersionChunk::printable() const {
  std::string s;
  for (const std::uint8_t b : bytes) {
    s += (b < 32 || b > 126) ? ' ' : static_cast<char>(b);
  }
  return s;
}

std::string DecodeResult::describe() const {
  std::string s = hex_id(id) + " " + frame_name(id) + ": ";
  switch (status) {
    case DecodeStatus::kOk:
      return s + "ok";
    case DecodeStatus::kUnknownId:
      return hex_id(id) + ": unknown id, ignored";
    case DecodeStatus::kWrongDlc:
      return s + "wrong DLC " + std::to_string(dlc) + " (expected " +
             dlc_list(HunterCodec::accepted_dlcs(id)) + ")";
    case DecodeStatus::kNotHunterFrame:
      return hex_id(id) + ": not a Hunter frame (extended, remote or error frame)";
  }
  return s;
}

// ---- encoders ----
EncodeResult HunterCodec::encode(const MotionCommand& m) {
  EncodeResult r;
  r.frame = std_frame(kIdMotionCommand, 8);
  const auto v = scaled(m.speed_mps, 1000.0, -kMaxSpeedMmps, kMaxSpeedMmps, r.clamped);
  const auto s = scaled(m.steer_rad, 1000.0, -kMaxSteerMrad, kMaxSteerMrad, r.clamped);
  put_s16(r.frame, 0, static_cast<std::int16_t>(v));
  put_s16(r.frame, 6, static_cast<std::int16_t>(s));  // B2..B5 stay 0 (reserved on a Hunter)
  return r;
}

EncodeResult HunterCodec::encode(const ControlModeCommand& m) {
  EncodeResult r;
  r.frame = std_frame(kIdControlMode, 8);  // DLC 8 zero-padded, as the SDK sends (see header)
  r.frame.data[0] = m.mode;
  return r;
}

EncodeResult HunterCodec::encode(const FaultClearCommand& m) {
  EncodeResult r;
  r.frame = std_frame(kIdFaultClear, 8);
  r.frame.data[0] = m.code;
  return r;
}

EncodeResult HunterCodec::encode(const LightCommand& m) {
  return {light_frame(kIdLightCommand, m), false};
}
EncodeResult HunterCodec::encode(const LightState& m) {
  return {light_frame(kIdLightState, m), false};
}

EncodeResult HunterCodec::encode(const VersionRequest& m) {
  EncodeResult r;
  const bool known = m.id == kIdVersionRequest || m.id == kIdVersionResponse;
  r.clamped = !known;
  r.frame = std_frame(known ? m.id : kIdVersionResponse, 1);
  r.frame.data[0] = 0x01;
  return r;
}

EncodeResult HunterCodec::encode(const VersionChunk& m) {
  EncodeResult r;
  r.frame = std_frame(kIdVersionResponse, 8);
  r.frame.data = m.bytes;
  return r;
}

EncodeResult HunterCodec::encode(const SystemState& m) {
  EncodeResult r;
  r.frame = std_frame(kIdSystemState, 8);
  r.frame.data[0] = vehicle_state_of(m.vehicle_state_raw) == m.vehicle_state
                        ? m.vehicle_state_raw
                        : vehicle_state_byte(m.vehicle_state, m.vehicle_state_raw);
  r.frame.data[1] = control_mode_byte(m.control_mode, m.control_mode_raw);
  put_u16(r.frame, 2, scaled_as<std::uint16_t>(m.battery_voltage_v, 10.0, r.clamped));
  put_u16(r.frame, 4, m.error_code);
  r.frame.data[6] = m.reserved_b6;
  r.frame.data[7] = m.count;
  return r;
}

EncodeResult HunterCodec::encode(const MotionState& m) {
  EncodeResult r;
  r.frame = std_frame(kIdMotionState, 8);
  put_s16(r.frame, 0, scaled_as<std::int16_t>(m.speed_mps, 1000.0, r.clamped));
  put_s16(r.frame, 6, scaled_as<std::int16_t>(m.steer_rad, 1000.0, r.clamped));
  return r;
}

EncodeResult HunterCodec::encode(const RcState& m) {
  EncodeResult r;
  r.frame = std_frame(kIdRcState, 8);
  auto bits = [&](SwitchPos p, bool three_way, unsigned shift) -> std::uint8_t {
    std::uint8_t b = rc_switch_bits(p, three_way);
    if (switch_of(b, three_way) != p || p == SwitchPos::kInvalid) {
      b = static_cast<std::uint8_t>((m.switches_raw >> shift) & 0x3);  // keep what was received
    }
    return static_cast<std::uint8_t>(b << shift);
  };
  r.frame.data[0] = static_cast<std::uint8_t>(bits(m.swa, false, 0) | bits(m.swb, true, 2) |
                                              bits(m.swc, true, 4) | bits(m.swd, false, 6));
  r.frame.data[1] = static_cast<std::uint8_t>(m.right_h);
  r.frame.data[2] = static_cast<std::uint8_t>(m.right_v);
  r.frame.data[3] = static_cast<std::uint8_t>(m.left_v);
  r.frame.data[4] = static_cast<std::uint8_t>(m.left_h);
  r.frame.data[5] = static_cast<std::uint8_t>(m.var_a);
  r.frame.data[7] = m.count;
  return r;
}

EncodeResult HunterCodec::encode(const ActuatorHs& m) {
  EncodeResult r;
  const std::uint8_t motor = std::clamp<std::uint8_t>(m.motor, 1, 3);
  r.clamped = motor != m.motor;
  r.frame = std_frame(kIdActuatorHs1 + motor - 1U, 8);
  put_s16(r.frame, 0, m.speed_rpm);
  put_s16(r.frame, 2, scaled_as<std::int16_t>(m.current_a, 10.0, r.clamped));
  put_s32(r.frame, 4, m.position_pulses);
  return r;
}

EncodeResult HunterCodec::encode(const ActuatorLs& m) {
  EncodeResult r;
  const std::uint8_t motor = std::clamp<std::uint8_t>(m.motor, 1, 3);
  r.clamped = motor != m.motor;
  r.frame = std_frame(kIdActuatorLs1 + motor - 1U, 8);
  put_u16(r.frame, 0, scaled_as<std::uint16_t>(m.driver_voltage_v, 10.0, r.clamped));
  put_s16(r.frame, 2, m.driver_temp_c);
  r.frame.data[4] = static_cast<std::uint8_t>(m.motor_temp_c);
  r.frame.data[5] = m.driver_state;
  return r;
}

EncodeResult HunterCodec::encode(const Odometry& m) {
  EncodeResult r;
  r.frame = std_frame(kIdOdometry, 8);
  put_s32(r.frame, 0, scaled_as<std::int32_t>(m.left_m, 1000.0, r.clamped));
  put_s32(r.frame, 4, scaled_as<std::int32_t>(m.right_m, 1000.0, r.clamped));
  return r;
}

EncodeResult HunterCodec::encode(const BmsBasic& m) {
  EncodeResult r;
  r.frame = std_frame(kIdBmsBasic, 8);
  r.frame.data[0] = m.soc_pct;
  r.frame.data[1] = m.soh_pct;
  put_u16(r.frame, 2, scaled_as<std::uint16_t>(m.voltage_v, 100.0, r.clamped));
  put_s16(r.frame, 4, scaled_as<std::int16_t>(m.current_a, 10.0, r.clamped));
  put_s16(r.frame, 6, scaled_as<std::int16_t>(m.temperature_c, 10.0, r.clamped));
  return r;
}

EncodeResult HunterCodec::encode(const BmsStatus& m) {
  EncodeResult r;
  r.frame = std_frame(kIdBmsStatus, 4);
  r.frame.data[0] = m.alarm1;
  r.frame.data[1] = m.alarm2;
  r.frame.data[2] = m.warning1;
  r.frame.data[3] = m.warning2;
  return r;
}

EncodeResult HunterCodec::encode(const HunterMessage& m) {
  return std::visit([](const auto& msg) { return HunterCodec::encode(msg); }, m);
}

// ---- decoder ----
std::uint16_t HunterCodec::accepted_dlcs(std::uint32_t id) {
  switch (id) {
    case kIdControlMode:
    case kIdFaultClear:
    case kIdVersionResponse:
      return dlc_bit(1) | dlc_bit(8);
    case kIdVersionRequest:
      return dlc_bit(1);
    case kIdBmsStatus:
      return dlc_bit(4) | dlc_bit(5) | dlc_bit(6) | dlc_bit(7) | dlc_bit(8);
    case kIdMotionCommand:
    case kIdLightCommand:
    case kIdSystemState:
    case kIdMotionState:
    case kIdLightState:
    case kIdRcState:
    case kIdActuatorHs1:
    case kIdActuatorHs1 + 1:
    case kIdActuatorHs1 + 2:
    case kIdActuatorLs1:
    case kIdActuatorLs1 + 1:
    case kIdActuatorLs1 + 2:
    case kIdOdometry:
    case kIdBmsBasic:
      return dlc_bit(8);
    default:
      return 0;
  }
}

DecodeResult HunterCodec::decode_frame(const CanFrame& f) {
  DecodeResult r;
  r.id = f.id();
  r.dlc = f.dlc;
  if (f.is_extended() || f.is_rtr() || f.is_error()) {
    r.status = DecodeStatus::kNotHunterFrame;
    return r;
  }
  const std::uint16_t mask = accepted_dlcs(r.id);
  if (mask == 0) {
    r.status = DecodeStatus::kUnknownId;
    return r;
  }
  if (f.dlc > kCanMaxDlc || (mask & dlc_bit(f.dlc)) == 0) {
    r.status = DecodeStatus::kWrongDlc;
    return r;
  }
  r.status = DecodeStatus::kOk;
  switch (r.id) {
    case kIdMotionCommand:
      r.message = MotionCommand{get_s16(f, 0) / 1000.0, get_s16(f, 6) / 1000.0};
      break;
    case kIdControlMode:
      r.message = ControlModeCommand{f.data[0]};
      break;
    case kIdFaultClear:
      r.message = FaultClearCommand{f.data[0]};
      break;
    case kIdLightCommand:
      r.message = light_of(f);
      break;
    case kIdLightState: {
      LightState s;
      static_cast<LightCommand&>(s) = light_of(f);
      r.message = s;
      break;
    }
    case kIdVersionRequest:
      r.message = VersionRequest{kIdVersionRequest};
      break;
    case kIdVersionResponse:
      if (f.dlc == 1) {
        r.message = VersionRequest{kIdVersionResponse};
      } else {
        r.message = VersionChunk{f.data};
      }
      break;
    case kIdSystemState: {
      SystemState s;
      s.vehicle_state_raw = f.data[0];
      s.vehicle_state = vehicle_state_of(f.data[0]);
      s.control_mode_raw = f.data[1];
      s.control_mode = control_mode_of(f.data[1]);
      s.battery_voltage_v = get_u16(f, 2) / 10.0;
      s.error_code = get_u16(f, 4);
      s.reserved_b6 = f.data[6];
      s.count = f.data[7];
      r.message = s;
      break;
    }
    case kIdMotionState:
      r.message = MotionState{get_s16(f, 0) / 1000.0, get_s16(f, 6) / 1000.0};
      break;
    case kIdRcState: {
      RcState s;
      s.switches_raw = f.data[0];
      s.swa = switch_of(f.data[0], false);
      s.swb = switch_of(static_cast<std::uint8_t>(f.data[0] >> 2), true);
      s.swc = switch_of(static_cast<std::uint8_t>(f.data[0] >> 4), true);
      s.swd = switch_of(static_cast<std::uint8_t>(f.data[0] >> 6), false);
      s.right_h = static_cast<std::int8_t>(f.data[1]);
      s.right_v = static_cast<std::int8_t>(f.data[2]);
      s.left_v = static_cast<std::int8_t>(f.data[3]);
      s.left_h = static_cast<std::int8_t>(f.data[4]);
      s.var_a = static_cast<std::int8_t>(f.data[5]);
      s.count = f.data[7];
      r.message = s;
      break;
    }
    case kIdActuatorHs1:
    case kIdActuatorHs1 + 1:
    case kIdActuatorHs1 + 2: {
      ActuatorHs s;
      s.motor = static_cast<std::uint8_t>(r.id - kIdActuatorHs1 + 1);
      s.speed_rpm = get_s16(f, 0);
      s.current_a = get_s16(f, 2) / 10.0;
      s.position_pulses = get_s32(f, 4);
      r.message = s;
      break;
    }
    case kIdActuatorLs1:
    case kIdActuatorLs1 + 1:
    case kIdActuatorLs1 + 2: {
      ActuatorLs s;
      s.motor = static_cast<std::uint8_t>(r.id - kIdActuatorLs1 + 1);
      s.driver_voltage_v = get_u16(f, 0) / 10.0;
      s.driver_temp_c = get_s16(f, 2);
      s.motor_temp_c = static_cast<std::int8_t>(f.data[4]);
      s.driver_state = f.data[5];
      r.message = s;
      break;
    }
    case kIdOdometry:
      r.message = Odometry{get_s32(f, 0) / 1000.0, get_s32(f, 4) / 1000.0};
      break;
    case kIdBmsBasic: {
      BmsBasic s;
      s.soc_pct = f.data[0];
      s.soh_pct = f.data[1];
      s.voltage_v = get_u16(f, 2) / 100.0;
      s.current_a = get_s16(f, 4) / 10.0;
      s.temperature_c = get_s16(f, 6) / 10.0;
      r.message = s;
      break;
    }
    case kIdBmsStatus:
      r.message = BmsStatus{f.data[0], f.data[1], f.data[2], f.data[3]};
      break;
    default:  // unreachable: accepted_dlcs() knows exactly the ids above
      r.status = DecodeStatus::kUnknownId;
      break;
  }
  return r;
}

DecodeResult HunterCodec::decode(const CanFrame& frame) {
  DecodeResult r = decode_frame(frame);
  switch (r.status) {
    case DecodeStatus::kOk:
      ++counters_.decoded;
      break;
    case DecodeStatus::kUnknownId:
      ++counters_.unknown_id;
      break;
    case DecodeStatus::kWrongDlc:
      ++counters_.wrong_dlc;
      break;
    case DecodeStatus::kNotHunterFrame:
      ++counters_.not_hunter;
      break;
  }
  return r;
}

}  // namespace cahsor::bridge::hunter
