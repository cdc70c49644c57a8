#include "cahsor/bridge/imu/witmotion.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace cahsor::bridge::imu::witmotion {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

std::int16_t saturate(double v) {
  if (!std::isfinite(v)) return 0;
  double r = std::round(v);
  if (r > 32767.0) return 32767;
  if (r < -32768.0) return -32768;
  return static_cast<std::int16_t>(r);
}

bool valid_type(std::uint8_t t) {
  return t >= type::kFirst && t <= type::kLast;
}

}  // namespace

std::uint8_t checksum(std::span<const std::uint8_t> first10) {
  unsigned sum = 0;
  for (std::size_t i = 0; i < first10.size() && i < 10; ++i) {
    sum += first10[i];
  }
  return static_cast<std::uint8_t>(sum & 0xFF);
}

Vec3 decode_accel_mps2(const Packet& p, const Scale& s) {
  const double k = s.accel_range_g * kStandardGravity / 32768.0;
  return {p.word(0) * k, p.word(1) * k, p.word(2) * k};
}

Vec3 decode_gyro_rads(const Packet& p, const Scale& s) {
  const double k = s.gyro_range_dps / 32768.0 * kDegToRad;
  return {p.word(0) * k, p.word(1) * k, p.word(2) * k};
}

Vec3 decode_angle_rad(const Packet& p) {
  const double k = 180.0 / 32768.0 * kDegToRad;
  return {p.word(0) * k, p.word(1) * k, p.word(2) * k};
}

double decode_temperature_c(const Packet& p) {
  return p.word(3) / 100.0;
}

std::array<double, 4> decode_quaternion_wxyz(const Packet& p) {
  return {p.word(0) / 32768.0, p.word(1) / 32768.0, p.word(2) / 32768.0, p.word(3) / 32768.0};
}

std::array<std::int16_t, 3> decode_mag_raw(const Packet& p) {
  return {p.word(0), p.word(1), p.word(2)};
}

DeviceTime decode_time(const Packet& p) {
  DeviceTime t;
  t.year = 2000 + p.data[0];
  t.month = p.data[1];
  t.day = p.data[2];
  t.hour = p.data[3];
  t.minute = p.data[4];
  t.second = p.data[5];
  t.millisecond = p.data[6] | (p.data[7] << 8);
  return t;
}

PacketBytes encode_packet(std::uint8_t t, const std::array<std::uint8_t, 8>& data) {
  PacketBytes b{};
  b[0] = kHeader;
  b[1] = t;
  std::copy(data.begin(), data.end(), b.begin() + 2);
  b[10] = checksum(std::span<const std::uint8_t>(b.data(), 10));
  return b;
}

PacketBytes encode_words(std::uint8_t t, std::int16_t v0, std::int16_t v1, std::int16_t v2,
                         std::int16_t v3) {
  std::array<std::uint8_t, 8> d{};
  const std::int16_t v[4] = {v0, v1, v2, v3};
  for (int i = 0; i < 4; ++i) {
    auto u = static_cast<std::uint16_t>(v[i]);
    d[2 * i] = static_cast<std::uint8_t>(u & 0xFF);
    d[2 * i + 1] = static_cast<std::uint8_t>(u >> 8);
  }
  return encode_packet(t, d);
}

PacketBytes encode_accel(const Vec3& a, double temperature_c, const Scale& s) {
  const double k = 32768.0 / (s.accel_range_g * kStandardGravity);
  return encode_words(type::kAccel, saturate(a.x * k), saturate(a.y * k), saturate(a.z * k),
                      saturate(temperature_c * 100.0));
}

PacketBytes encode_gyro(const Vec3& w, std::int16_t v3, const Scale& s) {
  const double k = 32768.0 / s.gyro_range_dps / kDegToRad;
  return encode_words(type::kGyro, saturate(w.x * k), saturate(w.y * k), saturate(w.z * k), v3);
}

PacketBytes encode_angle(double roll, double pitch, double yaw, std::int16_t version) {
  // Angles are sent in [-180, 180) deg; +180 does not fit an int16 and wraps to -180.
  auto enc = [](double rad) {
    double deg = std::remainder(rad / kDegToRad, 360.0);  // [-180, 180]
    double v = std::round(deg / 180.0 * 32768.0);
    if (v >= 32768.0) v -= 65536.0;
    return saturate(v);
  };
  return encode_words(type::kAngle, enc(roll), enc(pitch), enc(yaw), version);
}

PacketBytes encode_mag(const std::array<std::int16_t, 3>& raw, double temperature_c) {
  return encode_words(type::kMag, raw[0], raw[1], raw[2], saturate(temperature_c * 100.0));
}

PacketBytes encode_quaternion(const std::array<double, 4>& q) {
  return encode_words(type::kQuaternion, saturate(q[0] * 32768.0), saturate(q[1] * 32768.0),
                      saturate(q[2] * 32768.0), saturate(q[3] * 32768.0));
}

PacketBytes encode_time(const DeviceTime& t) {
  std::array<std::uint8_t, 8> d{};
  d[0] = static_cast<std::uint8_t>(std::clamp(t.year - 2000, 0, 255));
  d[1] = static_cast<std::uint8_t>(t.month);
  d[2] = static_cast<std::uint8_t>(t.day);
  d[3] = static_cast<std::uint8_t>(t.hour);
  d[4] = static_cast<std::uint8_t>(t.minute);
  d[5] = static_cast<std::uint8_t>(t.second);
  d[6] = static_cast<std::uint8_t>(t.millisecond & 0xFF);
  d[7] = static_cast<std::uint8_t>((t.millisecond >> 8) & 0xFF);
  return encode_packet(type::kTime, d);
}

Command write_register(std::uint8_t r, std::uint16_t value) {
  return {0xFF, 0xAA, r, static_cast<std::uint8_t>(value & 0xFF),
          static_cast<std::uint8_t>(value >> 8)};
}
Command unlock_command() {
  return write_register(reg::kUnlock, 0xB588);
}
Command save_command() {
  return write_register(reg::kSave, 0x0000);
}
Command rate_command(OutputRate rate) {
  return write_register(reg::kRate, static_cast<std::uint8_t>(rate));
}
Command baud_command(BaudCode baud) {
  return write_register(reg::kBaud, static_cast<std::uint8_t>(baud));
}
Command content_command(std::uint16_t bits) {
  return write_register(reg::kContent, bits);
}
Command read_register_command(std::uint8_t r) {
  return write_register(reg::kRead, r);
}

bool rate_from_hz(double hz, OutputRate& out) {
  struct E {
    double hz;
    OutputRate code;
  };
  static constexpr E kTable[] = {
      {0.2, OutputRate::k0_2Hz}, {0.5, OutputRate::k0_5Hz}, {1, OutputRate::k1Hz},
      {2, OutputRate::k2Hz},     {5, OutputRate::k5Hz},     {10, OutputRate::k10Hz},
      {20, OutputRate::k20Hz},   {50, OutputRate::k50Hz},   {100, OutputRate::k100Hz},
      {200, OutputRate::k200Hz},
  };
  for (const auto& e : kTable) {
    if (std::abs(e.hz - hz) < 1e-9) {
      out = e.code;
      return true;
    }
  }
  return false;
}

bool baud_code_from_rate(int baud, BaudCode& out) {
  switch (baud) {
    case 4800:
      out = BaudCode::k4800;
      return true;
    case 9600:
      out = BaudCode::k9600;
      return true;
    case 19200:
      out = BaudCode::k19200;
      return true;
    case 38400:
      out = BaudCode::k38400;
      return true;
    case 57600:
      out = BaudCode::k57600;
      return true;
    case 115200:
      out = BaudCode::k115200;
      return true;
    case 230400:
      out = BaudCode::k230400;
      return true;
    default:
      return false;
  }
}

bool setup_sequence(const DeviceSetup& setup, std::vector<std::uint8_t>& out) {
  OutputRate rate{};
  if (!rate_from_hz(setup.rate_hz, rate)) return false;
  BaudCode baud{};
  if (setup.baud != 0 && !baud_code_from_rate(setup.baud, baud)) return false;
  std::vector<Command> cmds{unlock_command(), content_command(setup.content), unlock_command(),
                            rate_command(rate)};
  if (setup.baud != 0) {
    cmds.push_back(unlock_command());
    cmds.push_back(baud_command(baud));
  }
  cmds.push_back(unlock_command());
  cmds.push_back(save_command());
  out.clear();
  for (const auto& c : cmds) {
    out.insert(out.end(), c.begin(), c.end());
  }
  return true;
}

const char* to_string(SkipReason r) {
  switch (r) {
    case SkipReason::kNoHeader:
      return "no_header";
    case SkipReason::kBadType:
      return "bad_type";
    case SkipReason::kBadChecksum:
      return "bad_checksum";
    case SkipReason::kUnconfirmed:
      return "unconfirmed";
    case SkipReason::kTruncated:
      return "truncated";
  }
  return "?";
}

void WitMotionParser::reset() {
  len_ = 0;
  buf_offset_ = stats_.bytes;
  synced_ = false;
  pending_skip_ = {};
}

void WitMotionParser::flush_skip(PacketListener& out) {
  if (pending_skip_.length > 0) {
    out.on_skip(pending_skip_);
    pending_skip_ = {};
  }
}

void WitMotionParser::discard(std::size_t n, SkipReason why, PacketListener& out) {
  n = std::min(n, len_);
  if (n == 0) return;
  if (pending_skip_.length > 0 &&
      (pending_skip_.reason != why ||
       pending_skip_.stream_offset + pending_skip_.length != buf_offset_)) {
    flush_skip(out);
  }
  if (pending_skip_.length == 0) {
    pending_skip_.stream_offset = buf_offset_;
    pending_skip_.reason = why;
  }
  pending_skip_.length += n;
  stats_.skipped_bytes += n;
  std::memmove(buf_.data(), buf_.data() + n, len_ - n);
  len_ -= n;
  buf_offset_ += n;
}

void WitMotionParser::process(PacketListener& out, MonoTime rx_time) {
  for (;;) {
    if (len_ == 0) return;
    if (buf_[0] != kHeader) {
      // Bytes between packets: the stream is not what it was, so the next packet must be
      // confirmed again (a 0x55 inside noise would otherwise pass with a 1-in-4096 chance).
      if (synced_) {
        synced_ = false;
        ++stats_.sync_losses;
      }
      std::size_t k = 1;
      while (k < len_ && buf_[k] != kHeader) {
        ++k;
      }
      discard(k, SkipReason::kNoHeader, out);
      continue;
    }
    if (len_ < 2) return;
    if (!valid_type(buf_[1])) {
      ++stats_.bad_types;
      if (synced_) {
        synced_ = false;
        ++stats_.sync_losses;
      }
      discard(1, SkipReason::kBadType, out);
      continue;
    }
    if (len_ < kPacketSize) return;
    if (checksum(std::span<const std::uint8_t>(buf_.data(), 10)) != buf_[10]) {
      ++stats_.checksum_errors;
      if (synced_) {
        synced_ = false;
        ++stats_.sync_losses;
      }
      discard(1, SkipReason::kBadChecksum, out);
      continue;
    }
    if (!synced_) {
      // Acquiring: the next packet must start right here and be good too.
      if (len_ < kPacketSize + 1) return;
      if (buf_[kPacketSize] != kHeader) {
        discard(1, SkipReason::kUnconfirmed, out);
        continue;
      }
      if (len_ < kPacketSize + 2) return;
      if (!valid_type(buf_[kPacketSize + 1])) {
        discard(1, SkipReason::kUnconfirmed, out);
        continue;
      }
      if (len_ < 2 * kPacketSize) return;
      if (checksum(std::span<const std::uint8_t>(buf_.data() + kPacketSize, 10)) !=
          buf_[2 * kPacketSize - 1]) {
        discard(1, SkipReason::kUnconfirmed, out);
        continue;
      }
      synced_ = true;
    }
    flush_skip(out);
    Packet p;
    p.type = buf_[1];
    std::copy(buf_.begin() + 2, buf_.begin() + 10, p.data.begin());
    p.rx_time = rx_time;
    p.stream_offset = buf_offset_;
    ++stats_.packets;
    std::memmove(buf_.data(), buf_.data() + kPacketSize, len_ - kPacketSize);
    len_ -= kPacketSize;
    buf_offset_ += kPacketSize;
    out.on_packet(p);
  }
}

void WitMotionParser::feed(std::span<const std::uint8_t> bytes, MonoTime rx_time,
                           PacketListener& out) {
  for (std::uint8_t b : bytes) {
    buf_[len_++] = b;
    ++stats_.bytes;
    process(out, rx_time);
  }
}

void WitMotionParser::finish(PacketListener& out) {
  if (len_ > 0) discard(len_, SkipReason::kTruncated, out);
  flush_skip(out);
}

std::vector<Packet> parse_all(std::span<const std::uint8_t> bytes, MonoTime rx_time,
                              std::vector<Skip>* skips) {
  struct Collect final : PacketListener {
    std::vector<Packet> packets;
    std::vector<Skip>* skips = nullptr;
    void on_packet(const Packet& p) override { packets.push_back(p); }
    void on_skip(const Skip& s) override {
      if (skips) skips->push_back(s);
    }
  } c;
  c.skips = skips;
  WitMotionParser parser;
  parser.feed(bytes, rx_time, c);
  parser.finish(c);
  return std::move(c.packets);
}

}  // namespace cahsor::bridge::imu::witmotion
