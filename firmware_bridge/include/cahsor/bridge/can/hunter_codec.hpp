#pragma once
// HunterCodec: pure encode and decode of every AgileX protocol-V2 frame a Hunter SE uses, in both
// directions (the daemon plays the host, the simulator plays the vehicle). Sources, by the tags
// used below: SE-MAN = AgileX "HUNTER SE User Manual" v2.1.0 (2024-05-13), its CAN protocol
// chapter (frame list, periods, error bits); H2-XLSX = AgileX's Hunter 2.0 CAN protocol table
// v2.1, the spreadsheet in ugv_sdk's docs/protocol_v2/; SDK = AgileX ugv_sdk
// (github.com/westonrobot/ugv_sdk), protocol V2: agilex_protocol_v2.h and
// src/protocol_v2/agilex_msg_parser_v2.c, driven as HunterRobot(ProtocolVersion::AGX_V2).
// All multi-byte fields are big-endian; every id is an 11-bit standard id; values are SI (m, m/s,
// rad, V, A, degC) unless a name says otherwise.
//
// Decisions taken here (and why):
//  - 0x111 encode rounds to nearest (the SDK truncates: 0.251 rad -> 250 there, 251 here) and
//    clamps to the SE limits +-4800 mm/s and +-400 mrad (inner wheel), reporting the clamp.
//    Non-finite input encodes as 0 and reports the clamp. B2..B5 (reserved on a Hunter) are 0.
//  - 0x421 control mode, 0x441 fault clear: the docs say DLC 1, the SDK (and so every AgileX ROS
//    driver in the field) sends DLC 8 with zero padding. We ENCODE DLC 8, the form AgileX firmware
//    is known to receive, and DECODE DLC 1 or 8 (B0 is all that counts); any other DLC is a
//    wrong-length error.
//  - 0x362 BMS status: SE-MAN says DLC 4; we accept DLC 4..8 (B0..B3 are read) and encode DLC 4.
//  - 0x231 light state: not documented in the reference tables; decoded with the 0x121 layout
//    (SDK LightStateMessage mirrors LightCommandMessage). Counted as known.
//  - Version: the SDK sends its request on 0x4A1 (DLC 1, B0 = 0x01) although 0x411 is the defined
//    request id. We encode the request as the SDK does (what firmware has seen) and decode a
//    request on either id; 0x4A1 with DLC 8 is a response chunk of 8 raw bytes.
//  - 0x211 control mode: RC is 0x03 (SE-MAN, SDK) and 0x02 (H2-XLSX, an SE user report): both
//    decode as ControlMode::kRc; the raw byte is kept.
//  - RC switches: a bit pattern with no documented meaning decodes as SwitchPos::kInvalid (the SDK
//    leaves garbage there).
//  - Only standard data frames are Hunter frames: an extended, RTR or error frame is "not a
//    Hunter frame" and counted as such, even if its low bits match a Hunter id.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cahsor/bridge/can/can_frame.hpp"

namespace cahsor::bridge::hunter {

// ---- Frame ids (SE-MAN frame list; SDK agilex_protocol_v2.h) ----
inline constexpr std::uint32_t kIdMotionCommand = 0x111;
inline constexpr std::uint32_t kIdLightCommand = 0x121;
inline constexpr std::uint32_t kIdControlMode = 0x421;
inline constexpr std::uint32_t kIdFaultClear = 0x441;
inline constexpr std::uint32_t kIdVersionRequest = 0x411;
inline constexpr std::uint32_t kIdVersionResponse = 0x4A1;
inline constexpr std::uint32_t kIdSystemState = 0x211;
inline constexpr std::uint32_t kIdMotionState = 0x221;
inline constexpr std::uint32_t kIdLightState = 0x231;
inline constexpr std::uint32_t kIdRcState = 0x241;
inline constexpr std::uint32_t kIdActuatorHs1 = 0x251;  // + motor - 1, motor 1..3
inline constexpr std::uint32_t kIdActuatorLs1 = 0x261;
inline constexpr std::uint32_t kIdOdometry = 0x311;
inline constexpr std::uint32_t kIdBmsBasic = 0x361;
inline constexpr std::uint32_t kIdBmsStatus = 0x362;
inline constexpr std::uint32_t kIdV1SystemState = 0x151;  // protocol V1 only; detection

// ---- Hunter SE command limits (SE-MAN: the CAN ranges of 0x111) ----
inline constexpr std::int32_t kMaxSpeedMmps = 4800;
inline constexpr std::int32_t kMaxSteerMrad = 400;
inline constexpr double kMaxSpeedMps = 4.8;
inline constexpr double kMaxSteerRad = 0.4;

// Motor numbering (SE-MAN, 0x251..0x253 and 0x261..0x263): 1 steering, 2 rear-right drive,
// 3 rear-left drive.
inline constexpr std::uint8_t kMotorSteering = 1;
inline constexpr std::uint8_t kMotorRearRight = 2;
inline constexpr std::uint8_t kMotorRearLeft = 3;

// ---- Host -> robot ----
struct MotionCommand {     // 0x111
  double speed_mps = 0.0;  // + forward
  double steer_rad = 0.0;  // inner front wheel angle, + left
  friend bool operator==(const MotionCommand&, const MotionCommand&) = default;
};

enum class ControlMode : std::uint8_t { kStandby, kCan, kRc, kUnknown };
const char* to_string(ControlMode m);

struct ControlModeCommand {  // 0x421
  std::uint8_t mode = 0x01;  // 0x00 standby, 0x01 CAN command mode
  friend bool operator==(const ControlModeCommand&, const ControlModeCommand&) = default;
};
inline constexpr std::uint8_t kControlModeStandby = 0x00;
inline constexpr std::uint8_t kControlModeCan = 0x01;

// 0x441 B0 codes (SE-MAN and H2-XLSX; the SDK's own 0x441 encoder is unfinished).
inline constexpr std::uint8_t kFaultClearAllSe = 0x00;  // SE: all non-critical faults
inline constexpr std::uint8_t kFaultClearBatteryUnderVoltage = 0x01;
inline constexpr std::uint8_t kFaultClearSteerDriverComm = 0x04;
inline constexpr std::uint8_t kFaultClearRearRightDriverComm = 0x05;
inline constexpr std::uint8_t kFaultClearRearLeftDriverComm = 0x06;
inline constexpr std::uint8_t kFaultClearSteerEncoderOffline = 0x09;  // H2-XLSX only
inline constexpr std::uint8_t kFaultClearRcSignalLoss = 0x0A;         // H2-XLSX only
inline constexpr std::uint8_t kFaultClearAllH2 = 0xFF;                // H2-XLSX: all non-critical
struct FaultClearCommand {                                            // 0x441
  std::uint8_t code = kFaultClearAllSe;
  friend bool operator==(const FaultClearCommand&, const FaultClearCommand&) = default;
};

enum class LightMode : std::uint8_t { kOff = 0, kOn = 1, kBreath = 2, kCustom = 3 };
struct LightCommand {   // 0x121 (and 0x231 light state, same layout)
  bool enable = false;  // true: host controls the lights; false: released (bytes 1..4 sent as 0)
  std::uint8_t front_mode = 0;  // LightMode values; SE: 0 off, 1 on
  std::uint8_t front_custom = 0;
  std::uint8_t rear_mode = 0;
  std::uint8_t rear_custom = 0;
  std::uint8_t count = 0;  // B7 rolling count (caller keeps it; the codec is pure)
  friend bool operator==(const LightCommand&, const LightCommand&) = default;
};
struct LightState : LightCommand {};  // 0x231

struct VersionRequest {  // 0x4A1 (SDK) or 0x411, DLC 1, B0 = 0x01
  std::uint32_t id = kIdVersionResponse;
  friend bool operator==(const VersionRequest&, const VersionRequest&) = default;
};
struct VersionChunk {  // 0x4A1 DLC 8: 8 raw bytes of the version text
  std::array<std::uint8_t, 8> bytes{};
  std::string printable() const;  // bytes < 32 or > 126 become ' ' (as the SDK does)
  friend bool operator==(const VersionChunk&, const VersionChunk&) = default;
};

// ---- Robot -> host ----
enum class VehicleState : std::uint8_t { kNormal, kEStop, kException, kUnknown };
const char* to_string(VehicleState s);

// 0x211 error_code bits, Hunter SE meanings (SE-MAN's 0x211 table). Bit = (B4 << 8) | B5.
inline constexpr std::uint16_t kSeErrBatteryUnderVoltage = 0x0001;
inline constexpr std::uint16_t kSeErrSteerZeroSetting = 0x0002;
inline constexpr std::uint16_t kSeErrRcCommLost = 0x0004;
inline constexpr std::uint16_t kSeErrSteerDriverComm = 0x0008;
inline constexpr std::uint16_t kSeErrRearRightDriverComm = 0x0010;
inline constexpr std::uint16_t kSeErrRearLeftDriverComm = 0x0020;
inline constexpr std::uint16_t kSeErrEStop = 0x0080;
inline constexpr std::uint16_t kSeErrMotorOverTemp = 0x0100;
inline constexpr std::uint16_t kSeErrDriverOverCurrent = 0x0200;
inline constexpr std::uint16_t kSeErrDriverStatus = 0x0400;
inline constexpr std::uint16_t kSeErrKnownMask = 0x07BF;  // all bits above
// Names of the set SE error bits, lowest bit first; a set reserved bit is "reserved_bit_N".
std::vector<std::string> se_error_names(std::uint16_t error_code);

struct SystemState {  // 0x211
  VehicleState vehicle_state = VehicleState::kNormal;
  std::uint8_t vehicle_state_raw = 0;
  ControlMode control_mode = ControlMode::kStandby;
  std::uint8_t control_mode_raw = 0;
  double battery_voltage_v = 0.0;  // u16 x 0.1 V
  std::uint16_t error_code = 0;    // SE bits above
  std::uint8_t reserved_b6 = 0;    // Hunter 2.0 parking state; SE reserved
  std::uint8_t count = 0;
  friend bool operator==(const SystemState&, const SystemState&) = default;
};

struct MotionState {  // 0x221
  double speed_mps = 0.0;
  double steer_rad = 0.0;  // actual inner wheel angle, + left
  friend bool operator==(const MotionState&, const MotionState&) = default;
};

enum class SwitchPos : std::uint8_t { kUp, kMiddle, kDown, kInvalid };
const char* to_string(SwitchPos p);
struct RcState {                   // 0x241
  SwitchPos swa = SwitchPos::kUp;  // 2-way: Up/Down
  SwitchPos swb = SwitchPos::kUp;  // 3-way: Up (command mode) / Middle (RC) / Down
  SwitchPos swc = SwitchPos::kUp;  // 3-way
  SwitchPos swd = SwitchPos::kUp;  // 2-way
  std::uint8_t switches_raw = 0;   // B0 as received
  std::int8_t right_h = 0;         // sticks: s8 as sent, -100..100 seen (unscaled, as in the SDK)
  std::int8_t right_v = 0;
  std::int8_t left_v = 0;
  std::int8_t left_h = 0;
  std::int8_t var_a = 0;
  std::uint8_t count = 0;
  friend bool operator==(const RcState&, const RcState&) = default;
};

struct ActuatorHs {        // 0x251..0x253
  std::uint8_t motor = 1;  // 1..3 (see kMotor*)
  std::int16_t speed_rpm = 0;
  double current_a = 0.0;  // s16 x 0.1 A
  std::int32_t position_pulses = 0;
  friend bool operator==(const ActuatorHs&, const ActuatorHs&) = default;
};

// 0x261..0x263 B5 driver_state bits (SE-MAN, H2-XLSX, SDK DRIVER_STATE_* masks).
inline constexpr std::uint8_t kDriverSupplyLow = 0x01;
inline constexpr std::uint8_t kDriverMotorOverTemp = 0x02;
inline constexpr std::uint8_t kDriverOverCurrent = 0x04;
inline constexpr std::uint8_t kDriverOverTemp = 0x08;
inline constexpr std::uint8_t kDriverSensorFault = 0x10;
inline constexpr std::uint8_t kDriverError = 0x20;
inline constexpr std::uint8_t kDriverEnableBit = 0x40;  // polarity disputed (H2 vs SE/SDK)
inline constexpr std::uint8_t kDriverFaultMask = 0x3F;
struct ActuatorLs {  // 0x261..0x263
  std::uint8_t motor = 1;
  double driver_voltage_v = 0.0;  // u16 x 0.1 V
  std::int16_t driver_temp_c = 0;
  std::int8_t motor_temp_c = 0;
  std::uint8_t driver_state = 0;
  friend bool operator==(const ActuatorLs&, const ActuatorLs&) = default;
};

struct Odometry {  // 0x311: s32 mm each side, here in metres
  double left_m = 0.0;
  double right_m = 0.0;
  friend bool operator==(const Odometry&, const Odometry&) = default;
};

struct BmsBasic {  // 0x361
  std::uint8_t soc_pct = 0;
  std::uint8_t soh_pct = 0;
  double voltage_v = 0.0;      // u16 x 0.01 V (SE-MAN; the SDK's net scaling: 0.1 x 0.1)
  double current_a = 0.0;      // s16 x 0.1 A
  double temperature_c = 0.0;  // s16 x 0.1 degC
  friend bool operator==(const BmsBasic&, const BmsBasic&) = default;
};

// 0x362 bits (SE-MAN). alarm1/warning1: B0/B2; alarm2/warning2: B1/B3.
inline constexpr std::uint8_t kBms1OverVoltage = 0x02;
inline constexpr std::uint8_t kBms1UnderVoltage = 0x04;
inline constexpr std::uint8_t kBms1HighTemp = 0x08;
inline constexpr std::uint8_t kBms1LowTemp = 0x10;
inline constexpr std::uint8_t kBms1DischargeOverCurrent = 0x80;
inline constexpr std::uint8_t kBms2ChargeOverCurrent = 0x01;
struct BmsStatus {  // 0x362
  std::uint8_t alarm1 = 0;
  std::uint8_t alarm2 = 0;
  std::uint8_t warning1 = 0;
  std::uint8_t warning2 = 0;
  friend bool operator==(const BmsStatus&, const BmsStatus&) = default;
};

using HunterMessage =
    std::variant<MotionCommand, ControlModeCommand, FaultClearCommand, LightCommand, VersionRequest,
                 SystemState, MotionState, LightState, RcState, ActuatorHs, ActuatorLs, Odometry,
                 BmsBasic, BmsStatus, VersionChunk>;

// ---- Results ----
struct EncodeResult {
  CanFrame frame;
  bool clamped = false;  // some field was outside its range (or non-finite) and was limited
};

enum class DecodeStatus : std::uint8_t {
  kOk,
  kUnknownId,       // a standard data frame whose id no Hunter frame uses: ignored
  kWrongDlc,        // a known id with a length it never has
  kNotHunterFrame,  // extended, RTR or error frame
};
const char* to_string(DecodeStatus s);

struct DecodeResult {
  DecodeStatus status = DecodeStatus::kUnknownId;
  std::optional<HunterMessage> message;  // set iff status == Ok
  std::uint32_t id = 0;                  // frame.id()
  std::uint8_t dlc = 0;
  bool ok() const { return status == DecodeStatus::kOk; }
  std::string describe() const;  // "0x211: wrong DLC 5 (expected 8)"
};

struct CodecCounters {
  std::uint64_t decoded = 0;
  std::uint64_t unknown_id = 0;
  std::uint64_t wrong_dlc = 0;
  std::uint64_t not_hunter = 0;
};

class HunterCodec {
 public:
  // ---- encoders (pure) ----
  static EncodeResult encode(const MotionCommand& m);
  static EncodeResult encode(const ControlModeCommand& m);
  static EncodeResult encode(const FaultClearCommand& m);
  static EncodeResult encode(const LightCommand& m);
  static EncodeResult encode(const VersionRequest& m);
  static EncodeResult encode(const SystemState& m);  // uses the *_raw bytes for state/mode
  static EncodeResult encode(const MotionState& m);
  static EncodeResult encode(const LightState& m);
  static EncodeResult encode(const RcState& m);     // Invalid switch -> raw bits from switches_raw
  static EncodeResult encode(const ActuatorHs& m);  // motor outside 1..3: clamped
  static EncodeResult encode(const ActuatorLs& m);
  static EncodeResult encode(const Odometry& m);
  static EncodeResult encode(const BmsBasic& m);
  static EncodeResult encode(const BmsStatus& m);
  static EncodeResult encode(const VersionChunk& m);
  static EncodeResult encode(const HunterMessage& m);

  // ---- decoder (pure) ----
  static DecodeResult decode_frame(const CanFrame& frame);

  // Decoding with counters (the only state: a codec instance per receiver).
  DecodeResult decode(const CanFrame& frame);
  const CodecCounters& counters() const { return counters_; }

  // The DLCs a known id accepts as a bit mask (bit n set: DLC n accepted); 0 for an unknown id.
  static std::uint16_t accepted_dlcs(std::uint32_t id);

 private:
  CodecCounters counters_;
};

// Helpers shared by encoder, tests and tools.
// The switch state bits of 0x241 B0 for one switch.
std::uint8_t rc_switch_bits(SwitchPos p, bool three_way);
// Human name of the frame id ("motion_command", "system_state", ...), "unknown" if none.
const char* frame_name(std::uint32_t id);

}  // namespace cahsor::bridge::hunter
