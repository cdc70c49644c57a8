#pragma once
// WitMotion "WIT standard protocol" (WT901/HWT905/Yahboom 10-axis class), UART 8N1.
// Output packet: 55 | type | D0..D7 (four int16 LE) | SUM = (sum of bytes 0..9) & 0xFF.
// Config writes: FF AA reg dataL dataH (no checksum, no ACK; newer firmware needs the unlock).
// References: WitMotion's WT901 communication protocol document ("WIT standard protocol") and
// its C SDK (wit_c_sdk, WitStandardProtocol_JY901); ElettraSciComp/witmotion_IMU_QT's
// doc/protocol.md.
//
// Everything here is pure: the parser takes bytes in any chunking (down to one byte at a time)
// and reports packets and skipped bytes; the encoders build byte-exact packets (the simulator
// uses them to emit a 200 Hz stream).

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge::imu::witmotion {

inline constexpr std::uint8_t kHeader = 0x55;
inline constexpr std::size_t kPacketSize = 11;

namespace type {
inline constexpr std::uint8_t kTime = 0x50;
inline constexpr std::uint8_t kAccel = 0x51;
inline constexpr std::uint8_t kGyro = 0x52;
inline constexpr std::uint8_t kAngle = 0x53;
inline constexpr std::uint8_t kMag = 0x54;
inline constexpr std::uint8_t kPortStatus = 0x55;
inline constexpr std::uint8_t kPressure = 0x56;
inline constexpr std::uint8_t kGpsLonLat = 0x57;
inline constexpr std::uint8_t kGpsHeight = 0x58;
inline constexpr std::uint8_t kQuaternion = 0x59;
inline constexpr std::uint8_t kGpsAccuracy = 0x5A;
inline constexpr std::uint8_t kFirst = 0x50;  // valid types are 0x50..0x5F
inline constexpr std::uint8_t kLast = 0x5F;
}  // namespace type

using PacketBytes = std::array<std::uint8_t, kPacketSize>;

// Full-scale ranges used to scale int16 values (device settings; defaults are the usual ones).
struct Scale {
  double accel_range_g = 16.0;     // a = v / 32768 * range * g
  double gyro_range_dps = 2000.0;  // w = v / 32768 * range deg/s
};

inline constexpr double kStandardGravity = 9.80665;  // m/s^2 per g

// One checked packet as it came off the wire.
struct Packet {
  std::uint8_t type = 0;
  std::array<std::uint8_t, 8> data{};
  MonoTime rx_time{};               // reception time of the chunk that completed the packet
  std::uint64_t stream_offset = 0;  // offset of the 0x55 byte in the bytes fed so far

  std::int16_t word(int i) const {  // i in 0..3, little-endian int16
    return static_cast<std::int16_t>(static_cast<std::uint16_t>(data[2 * i]) |
                                     (static_cast<std::uint16_t>(data[2 * i + 1]) << 8));
  }
};

std::uint8_t checksum(std::span<const std::uint8_t> first10);

// ---- decoders (pure; physical units) ----
struct Vec3 {
  double x = 0, y = 0, z = 0;
};
Vec3 decode_accel_mps2(const Packet& p, const Scale& s = {});   // type 0x51, v0..v2
Vec3 decode_gyro_rads(const Packet& p, const Scale& s = {});    // type 0x52, v0..v2
Vec3 decode_angle_rad(const Packet& p);                         // type 0x53: roll, pitch, yaw
double decode_temperature_c(const Packet& p);                   // v3/100 of 0x51 or 0x54
std::array<double, 4> decode_quaternion_wxyz(const Packet& p);  // type 0x59, v/32768
std::array<std::int16_t, 3> decode_mag_raw(const Packet& p);    // type 0x54, raw LSB

struct DeviceTime {  // type 0x50
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0, millisecond = 0;
};
DeviceTime decode_time(const Packet& p);

// ---- encoders (pure; values are rounded to the nearest LSB and saturated to int16) ----
PacketBytes encode_packet(std::uint8_t type, const std::array<std::uint8_t, 8>& data);
PacketBytes encode_words(std::uint8_t type, std::int16_t v0, std::int16_t v1, std::int16_t v2,
                         std::int16_t v3);
PacketBytes encode_accel(const Vec3& accel_mps2, double temperature_c, const Scale& s = {});
// v3 of the gyro packet is voltage or temperature depending on the model; passed raw.
PacketBytes encode_gyro(const Vec3& gyro_rads, std::int16_t v3 = 0, const Scale& s = {});
PacketBytes encode_angle(double roll_rad, double pitch_rad, double yaw_rad,
                         std::int16_t version = 0);
PacketBytes encode_mag(const std::array<std::int16_t, 3>& raw, double temperature_c);
PacketBytes encode_quaternion(const std::array<double, 4>& wxyz);
PacketBytes encode_time(const DeviceTime& t);

// ---- configuration commands (5 bytes each: FF AA reg dataL dataH) ----
using Command = std::array<std::uint8_t, 5>;
namespace reg {
inline constexpr std::uint8_t kSave = 0x00;
inline constexpr std::uint8_t kContent = 0x02;  // RSW: which packets are sent
inline constexpr std::uint8_t kRate = 0x03;     // RRATE
inline constexpr std::uint8_t kBaud = 0x04;
inline constexpr std::uint8_t kRead = 0x27;
inline constexpr std::uint8_t kUnlock = 0x69;
}  // namespace reg

enum class OutputRate : std::uint8_t {
  k0_2Hz = 0x01,
  k0_5Hz = 0x02,
  k1Hz = 0x03,
  k2Hz = 0x04,
  k5Hz = 0x05,
  k10Hz = 0x06,
  k20Hz = 0x07,
  k50Hz = 0x08,
  k100Hz = 0x09,
  k200Hz = 0x0B,
};
enum class BaudCode : std::uint8_t {
  k4800 = 0x01,
  k9600 = 0x02,
  k19200 = 0x03,
  k38400 = 0x04,
  k57600 = 0x05,
  k115200 = 0x06,
  k230400 = 0x07,  // newer firmware only
};
// Content bits (register 0x02).
namespace content {
inline constexpr std::uint16_t kTime = 1u << 0;
inline constexpr std::uint16_t kAccel = 1u << 1;
inline constexpr std::uint16_t kGyro = 1u << 2;
inline constexpr std::uint16_t kAngle = 1u << 3;
inline constexpr std::uint16_t kMag = 1u << 4;
inline constexpr std::uint16_t kPort = 1u << 5;
inline constexpr std::uint16_t kPressure = 1u << 6;
inline constexpr std::uint16_t kGps = 1u << 7;
inline constexpr std::uint16_t kVelocity = 1u << 8;
inline constexpr std::uint16_t kQuaternion = 1u << 9;
inline constexpr std::uint16_t kGpsAccuracy = 1u << 10;
}  // namespace content

Command write_register(std::uint8_t reg, std::uint16_t value);
Command unlock_command();                       // FF AA 69 88 B5
Command save_command();                         // FF AA 00 00 00
Command rate_command(OutputRate rate);          // FF AA 03 rr 00
Command baud_command(BaudCode baud);            // FF AA 04 bb 00
Command content_command(std::uint16_t bits);    // FF AA 02 lo hi
Command read_register_command(std::uint8_t r);  // FF AA 27 rr 00
bool rate_from_hz(double hz, OutputRate& out);  // exact table values only
bool baud_code_from_rate(int baud, BaudCode& out);

// What to (optionally) write on open. Each write is preceded by the unlock and followed by save.
struct DeviceSetup {
  bool apply = false;
  double rate_hz = 200.0;
  std::uint16_t content = content::kAccel | content::kGyro | content::kAngle | content::kMag;
  int baud = 0;  // 0 = leave the baud register alone
};
// The byte sequence for a setup: unlock, content, unlock, rate, [unlock, baud], unlock, save.
// Returns false (and nothing) when rate_hz or baud has no register code.
bool setup_sequence(const DeviceSetup& setup, std::vector<std::uint8_t>& out);

// ---- parser ----
enum class SkipReason : std::uint8_t {
  kNoHeader,     // bytes before a 0x55
  kBadType,      // 0x55 followed by a byte outside 0x50..0x5F
  kBadChecksum,  // 11 bytes with a wrong SUM
  kUnconfirmed,  // a good-looking packet not followed by another one while acquiring sync
  kTruncated,    // the stream ended inside a packet (finish())
};
const char* to_string(SkipReason r);

struct Skip {
  std::uint64_t stream_offset = 0;  // first skipped byte, counted over all bytes fed
  std::size_t length = 0;
  SkipReason reason = SkipReason::kNoHeader;
};

class PacketListener {
 public:
  virtual ~PacketListener() = default;
  virtual void on_packet(const Packet& p) = 0;
  virtual void on_skip(const Skip&) {}
};

struct ParserStats {
  std::uint64_t bytes = 0;
  std::uint64_t packets = 0;
  std::uint64_t skipped_bytes = 0;
  std::uint64_t checksum_errors = 0;
  std::uint64_t bad_types = 0;
  std::uint64_t sync_losses = 0;  // times the parser went from synced to hunting
};

// Byte-wise state machine. Rule from the vendor SDK: when byte 0 is not 0x55 or SUM is wrong,
// drop one byte and retry. Because 0x55 also occurs inside data, the type must be 0x50..0x5F and,
// while acquiring sync, two good packets must follow back to back before either is reported.
// Once synced, a bad packet or any byte between packets drops sync again. Allocation-free.
class WitMotionParser {
 public:
  void feed(std::span<const std::uint8_t> bytes, MonoTime rx_time, PacketListener& out);
  // End of stream: reports the bytes still held (a truncated packet) as skipped.
  void finish(PacketListener& out);
  void reset();  // forget partial data and sync (e.g. after the port was reopened)
  bool synced() const { return synced_; }
  const ParserStats& stats() const { return stats_; }

 private:
  void process(PacketListener& out, MonoTime rx_time);
  void discard(std::size_t n, SkipReason why, PacketListener& out);
  void flush_skip(PacketListener& out);

  std::array<std::uint8_t, 2 * kPacketSize> buf_{};
  std::size_t len_ = 0;
  std::uint64_t buf_offset_ = 0;  // stream offset of buf_[0]
  bool synced_ = false;
  Skip pending_skip_{};  // adjacent skips of one reason are reported as one
  ParserStats stats_;
};

// Convenience for tools and tests: all packets of a byte string (allocates).
std::vector<Packet> parse_all(std::span<const std::uint8_t> bytes, MonoTime rx_time = {},
                              std::vector<Skip>* skips = nullptr);

}  // namespace cahsor::bridge::imu::witmotion
