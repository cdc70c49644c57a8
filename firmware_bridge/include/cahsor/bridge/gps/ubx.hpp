#pragma once
// u-blox UBX: B5 62 | class | id | length u16 LE | payload | CK_A CK_B (8-bit Fletcher over
// class..payload). NAV-PVT (01 07, 92 bytes) and NAV-RELPOSNED (01 3C, 40 bytes v0 / 64 bytes v1)
// decoders and byte-exact encoders. Reference: u-blox ZED-F9P Interface Description (UBX frame
// structure and checksum, UBX-NAV-PVT, UBX-NAV-RELPOSNED); the v0 NAV-RELPOSNED layout is the
// M8P's (u-blox 8 / M8 Receiver Description).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace cahsor::bridge::gps::ubx {

inline constexpr std::uint8_t kSync1 = 0xB5;
inline constexpr std::uint8_t kSync2 = 0x62;
inline constexpr std::size_t kOverhead = 8;  // sync(2) + class + id + length(2) + checksum(2)

inline constexpr std::uint8_t kClassNav = 0x01;
inline constexpr std::uint8_t kClassAck = 0x05;
inline constexpr std::uint8_t kClassCfg = 0x06;
inline constexpr std::uint8_t kClassMon = 0x0A;
inline constexpr std::uint8_t kIdNavPvt = 0x07;
inline constexpr std::uint8_t kIdNavRelPosNed = 0x3C;
inline constexpr std::size_t kNavPvtLength = 92;
inline constexpr std::size_t kNavRelPosNedLengthV0 = 40;
inline constexpr std::size_t kNavRelPosNedLengthV1 = 64;

// Fletcher-8 over the bytes given (class, id, length, payload).
std::array<std::uint8_t, 2> checksum(std::span<const std::uint8_t> bytes);

// The largest payload accepted for a class/id. Known messages have exact or tight bounds; other
// messages are bounded per class, so a corrupt length (e.g. 0xFFFF) cannot swallow good data.
std::size_t max_payload(std::uint8_t cls, std::uint8_t id);

// A whole frame: sync, header, payload, checksum.
std::vector<std::uint8_t> encode_frame(std::uint8_t cls, std::uint8_t id,
                                       std::span<const std::uint8_t> payload);
inline std::vector<std::uint8_t> encode_poll(std::uint8_t cls, std::uint8_t id) {
  return encode_frame(cls, id, {});
}

// NAV-PVT, every field in the receiver's integer units (payload offsets as in the Interface
// Description's UBX-NAV-PVT table).
struct NavPvt {
  std::uint32_t itow_ms = 0;
  std::uint16_t year = 0;
  std::uint8_t month = 0, day = 0, hour = 0, min = 0, sec = 0;
  std::uint8_t valid = 0;  // bit0 validDate, bit1 validTime, bit2 fullyResolved, bit3 validMag
  std::uint32_t t_acc_ns = 0;
  std::int32_t nano_ns = 0;
  std::uint8_t fix_type = 0;  // 0 none, 1 DR, 2 2D, 3 3D, 4 GNSS+DR, 5 time only
  std::uint8_t flags = 0;     // bit0 gnssFixOK, bit1 diffSoln, bit5 headVehValid, bits6-7 carrSoln
  std::uint8_t flags2 = 0;
  std::uint8_t num_sv = 0;
  std::int32_t lon_1e7deg = 0, lat_1e7deg = 0;
  std::int32_t height_mm = 0, hmsl_mm = 0;
  std::uint32_t h_acc_mm = 0, v_acc_mm = 0;
  std::int32_t vel_n_mmps = 0, vel_e_mmps = 0, vel_d_mmps = 0;
  std::int32_t g_speed_mmps = 0;
  std::int32_t head_mot_1e5deg = 0;  // heading of motion (ROS ublox_msgs: "heading")
  std::uint32_t s_acc_mmps = 0;
  std::uint32_t head_acc_1e5deg = 0;
  std::uint16_t p_dop_0_01 = 0;
  std::uint8_t flags3 = 0;  // bit0 invalidLlh, bits1-4 lastCorrectionAge
  std::array<std::uint8_t, 5> reserved{};
  std::int32_t head_veh_1e5deg = 0;  // vehicle heading, valid if flags bit5
  std::int16_t mag_dec_1e2deg = 0;
  std::uint16_t mag_acc_1e2deg = 0;

  bool gnss_fix_ok() const { return flags & 0x01; }
  bool diff_soln() const { return flags & 0x02; }
  bool head_veh_valid() const { return flags & 0x20; }
  std::uint8_t carr_soln() const { return (flags >> 6) & 0x03; }
  bool invalid_llh() const { return flags3 & 0x01; }
  std::uint8_t last_correction_age() const { return (flags3 >> 1) & 0x0F; }
};

// Decodes a NAV-PVT payload. Returns nullopt unless the length is exactly 92.
std::optional<NavPvt> decode_nav_pvt(std::span<const std::uint8_t> payload);
std::array<std::uint8_t, kNavPvtLength> encode_nav_pvt_payload(const NavPvt& m);
std::vector<std::uint8_t> encode_nav_pvt(const NavPvt& m);  // whole frame (100 bytes)

// NAV-RELPOSNED (moving base / RTK baseline). Version 0 (40 bytes, M8P) has no relPosLength,
// relPosHeading, accLength or accHeading; they decode as 0 there.
struct NavRelPosNed {
  std::uint8_t version = 1;
  std::uint16_t ref_station_id = 0;
  std::uint32_t itow_ms = 0;
  std::int32_t rel_pos_n_cm = 0, rel_pos_e_cm = 0, rel_pos_d_cm = 0;
  std::int32_t rel_pos_length_cm = 0;
  std::int32_t rel_pos_heading_1e5deg = 0;  // NED: 0 = north, clockwise
  std::int8_t rel_pos_hp_n_0_1mm = 0, rel_pos_hp_e_0_1mm = 0, rel_pos_hp_d_0_1mm = 0;
  std::int8_t rel_pos_hp_length_0_1mm = 0;
  std::uint32_t acc_n_0_1mm = 0, acc_e_0_1mm = 0, acc_d_0_1mm = 0;
  std::uint32_t acc_length_0_1mm = 0;
  std::uint32_t acc_heading_1e5deg = 0;
  std::uint32_t flags = 0;

  bool gnss_fix_ok() const { return flags & 0x001; }
  bool diff_soln() const { return flags & 0x002; }
  bool rel_pos_valid() const { return flags & 0x004; }
  std::uint8_t carr_soln() const { return (flags >> 3) & 0x03; }
  bool is_moving() const { return flags & 0x020; }
  bool rel_pos_heading_valid() const { return flags & 0x100; }
  // Full-precision components in metres (cm part + 0.1 mm high-precision part).
  double rel_pos_n_m() const { return rel_pos_n_cm * 1e-2 + rel_pos_hp_n_0_1mm * 1e-4; }
  double rel_pos_e_m() const { return rel_pos_e_cm * 1e-2 + rel_pos_hp_e_0_1mm * 1e-4; }
  double rel_pos_d_m() const { return rel_pos_d_cm * 1e-2 + rel_pos_hp_d_0_1mm * 1e-4; }
};

std::optional<NavRelPosNed> decode_nav_relposned(std::span<const std::uint8_t> payload);
// Encodes version 1 (64 bytes) unless m.version == 0 (40 bytes).
std::vector<std::uint8_t> encode_nav_relposned_payload(const NavRelPosNed& m);
std::vector<std::uint8_t> encode_nav_relposned(const NavRelPosNed& m);  // whole frame

}  // namespace cahsor::bridge::gps::ubx
