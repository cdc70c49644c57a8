// WitMotion protocol: packets constructed from the WT901 protocol document (checksums computed
// independently), encoders byte-exact, parser under every chunking, garbage, 0x55 inside
// payloads, wrong checksums, the two-packet sync rule, configuration commands.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "test_util.hpp"

using namespace cahsor::bridge::imu;
using namespace cahsor::bridge::imu::witmotion;
using sensors_test::hex;

namespace {

const auto kAccel = hex("55 51 00 00 00 00 00 08 C4 09 7B");
const auto kGyro = hex("55 52 00 00 00 00 A4 00 C4 09 18");
const auto kAngle = hex("55 53 00 00 00 00 00 40 00 00 E8");
const auto kMag = hex("55 54 64 00 38 FF 2C 01 C4 09 3E");
const auto kQuat = hex("55 59 FF 7F 00 00 00 00 00 00 2C");

std::vector<std::uint8_t> cat(std::initializer_list<std::vector<std::uint8_t>> parts) {
  std::vector<std::uint8_t> out;
  for (const auto& p : parts)
    out.insert(out.end(), p.begin(), p.end());
  return out;
}

struct Collect final : PacketListener {
  std::vector<Packet> packets;
  std::vector<Skip> skips;
  void on_packet(const Packet& p) override { packets.push_back(p); }
  void on_skip(const Skip& s) override { skips.push_back(s); }
};

std::vector<std::uint8_t> as_vec(const PacketBytes& b) {
  return {b.begin(), b.end()};
}

}  // namespace

TEST_CASE("witmotion: reference vectors decode to the documented values") {
  auto packets = parse_all(cat({kAccel, kGyro, kAngle, kMag, kQuat}));
  REQUIRE(packets.size() == 5);
  auto a = decode_accel_mps2(packets[0]);
  CHECK(a.x == 0.0);
  CHECK(a.y == 0.0);
  CHECK(a.z == Approx(kStandardGravity).epsilon(1e-12));  // 2048/32768*16 g = 1 g
  CHECK(decode_temperature_c(packets[0]) == Approx(25.0));
  auto w = decode_gyro_rads(packets[1]);
  CHECK(w.z * 180.0 / std::numbers::pi == Approx(164.0 / 32768.0 * 2000.0));  // 10.01 deg/s
  CHECK(w.z * 180.0 / std::numbers::pi == Approx(10.01).margin(0.005));
  auto r = decode_angle_rad(packets[2]);
  CHECK(r.x == 0.0);
  CHECK(r.z == Approx(std::numbers::pi / 2));
  auto m = decode_mag_raw(packets[3]);
  CHECK(m == std::array<std::int16_t, 3>{100, -200, 300});
  CHECK(decode_temperature_c(packets[3]) == Approx(25.0));
  auto q = decode_quaternion_wxyz(packets[4]);
  CHECK(q[0] == Approx(32767.0 / 32768.0));
  CHECK(q[1] == 0.0);
}

TEST_CASE("witmotion: encoders reproduce the reference packets byte for byte") {
  CHECK(as_vec(encode_accel({0, 0, kStandardGravity}, 25.0)) == kAccel);
  CHECK(as_vec(encode_gyro({0, 0, 164.0 / 32768.0 * 2000.0 * std::numbers::pi / 180.0}, 2500)) ==
        kGyro);
  CHECK(as_vec(encode_angle(0, 0, std::numbers::pi / 2)) == kAngle);
  CHECK(as_vec(encode_mag({100, -200, 300}, 25.0)) == kMag);
  CHECK(as_vec(encode_quaternion({1, 0, 0, 0})) == kQuat);  // 1.0 saturates to 0x7FFF
}

TEST_CASE("witmotion: checksum is the low byte of the sum of bytes 0..9") {
  CHECK(checksum(std::span<const std::uint8_t>(kAccel.data(), 10)) == 0x7B);
  CHECK(checksum(std::span<const std::uint8_t>(kMag.data(), 10)) == 0x3E);
}

TEST_CASE("witmotion: encoder -> parser round trip over ranges and saturation") {
  Scale s;
  for (double g : {-15.9, -1.0, 0.0, 0.37, 9.99, 15.99}) {
    auto p = parse_all(cat({as_vec(encode_accel({g * 9.80665, -g, 0.5}, -12.34, s)),
                            as_vec(encode_accel({0, 0, 0}, 0, s))}));
    REQUIRE(p.size() == 2);
    auto a = decode_accel_mps2(p[0], s);
    const double lsb = 16.0 * kStandardGravity / 32768.0;
    CHECK(a.x == Approx(g * 9.80665).margin(lsb / 2 + 1e-12));
    CHECK(a.y == Approx(-g).margin(lsb / 2 + 1e-12));
    CHECK(decode_temperature_c(p[0]) == Approx(-12.34));
  }
  // Beyond full scale saturates instead of wrapping.
  auto p = parse_all(cat({as_vec(encode_accel({1000, -1000, 0}, 0)), kAccel}));
  REQUIRE(p.size() == 2);
  CHECK(p[0].word(0) == 32767);
  CHECK(p[0].word(1) == -32768);
  // Angles: 180 deg wraps to -180; -179.99 stays.
  for (double deg : {-179.99, -90.0, -0.01, 0.0, 45.5, 179.99, 180.0}) {
    auto pk = parse_all(cat({as_vec(encode_angle(0, 0, deg * std::numbers::pi / 180)), kAccel}));
    REQUIRE(pk.size() == 2);
    double got = decode_angle_rad(pk[0]).z * 180 / std::numbers::pi;
    double want = deg >= 180.0 ? -180.0 : deg;
    CHECK(got == Approx(want).margin(180.0 / 32768.0));
  }
  // Gyro with another range setting.
  Scale s250{4.0, 250.0};
  auto g = parse_all(cat({as_vec(encode_gyro({0.1, -0.2, 5.0}, 0, s250)), kAccel}));
  REQUIRE(g.size() == 2);
  auto w = decode_gyro_rads(g[0], s250);
  CHECK(w.x == Approx(0.1).margin(250.0 / 32768 * std::numbers::pi / 180));
  CHECK(w.z == Approx(250.0 * std::numbers::pi / 180).margin(0.001));  // saturated at 250 dps
}

TEST_CASE("witmotion: every chunking gives the same packets") {
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 50; ++i) {
    stream = cat({stream, as_vec(encode_accel({0.01 * i, 0, 9.8}, 20)),
                  as_vec(encode_gyro({0, 0.001 * i, 0})), as_vec(encode_angle(0, 0, 0.01 * i))});
  }
  auto reference = parse_all(stream);
  REQUIRE(reference.size() == 150);
  for (int mode = 1; mode <= 4; ++mode) {
    WitMotionParser parser;
    Collect c;
    sensors_test::chunked(stream, mode, 17u + static_cast<unsigned>(mode),
                          [&](auto s) { parser.feed(s, {}, c); });
    REQUIRE(c.packets.size() == reference.size());
    for (std::size_t i = 0; i < c.packets.size(); ++i) {
      CHECK(c.packets[i].type == reference[i].type);
      CHECK(c.packets[i].data == reference[i].data);
      CHECK(c.packets[i].stream_offset == 11 * i);
    }
    CHECK(c.skips.empty());
  }
}

TEST_CASE("witmotion: garbage between packets is skipped and reported with offsets") {
  auto garbage = hex("00 FF 12 55 55 55 AA");  // includes 0x55 bytes that start no packet
  auto stream = cat({kAccel, kGyro, garbage, kAngle, kMag, kQuat});
  std::vector<Skip> skips;
  auto p = parse_all(stream, {}, &skips);
  REQUIRE(p.size() == 5);
  CHECK(p[2].type == type::kAngle);
  CHECK(p[2].stream_offset == 22 + garbage.size());
  std::size_t skipped = 0;
  for (const auto& s : skips) {
    CHECK(s.stream_offset >= 22);
    CHECK(s.stream_offset + s.length <= 22 + garbage.size());
    skipped += s.length;
  }
  CHECK(skipped == garbage.size());
}

TEST_CASE("witmotion: wrong checksum drops the packet, the next ones still decode") {
  auto bad = kGyro;
  bad[10] ^= 0x01;
  WitMotionParser parser;
  Collect c;
  auto stream = cat({kAccel, kAngle, bad, kMag, kQuat, kAccel});
  parser.feed(stream, {}, c);
  REQUIRE(c.packets.size() == 5);
  CHECK(c.packets[0].type == type::kAccel);
  CHECK(c.packets[1].type == type::kAngle);
  CHECK(c.packets[2].type == type::kMag);
  CHECK(parser.stats().checksum_errors >= 1);
  CHECK(parser.stats().sync_losses == 1);
  CHECK(parser.stats().skipped_bytes == 11);
}

TEST_CASE("witmotion: a 0x55 inside a payload does not create a false packet") {
  // Data words that contain 0x55 0x5x patterns; a parser that trusted any 0x55 would misframe.
  auto tricky = as_vec(encode_words(type::kAccel, 0x5155, 0x5555, 0x5255, 0x0055));
  auto stream = cat({tricky, tricky, kGyro, tricky});
  WitMotionParser parser;
  Collect c;
  sensors_test::chunked(stream, 1, 0, [&](auto s) { parser.feed(s, {}, c); });
  REQUIRE(c.packets.size() == 4);
  for (std::size_t i = 0; i < 4; ++i)
    CHECK(c.packets[i].stream_offset == 11 * i);
  CHECK(c.skips.empty());
}

TEST_CASE("witmotion: acquiring sync needs two good packets in a row") {
  // A lone good packet followed by noise is not trusted...
  std::vector<Skip> skips;
  auto p = parse_all(cat({kAccel, hex("01 02 03 04 05 06 07 08 09 0A 0B 0C")}), {}, &skips);
  CHECK(p.empty());
  // ...and a false packet assembled from payload bytes mid-stream is discarded while the real
  // packets behind it are found. Start mid-packet: the first 3 bytes of a gyro packet missing.
  auto stream = cat({std::vector<std::uint8_t>(kGyro.begin() + 3, kGyro.end()), kAccel, kAngle});
  auto q = parse_all(stream);
  REQUIRE(q.size() == 2);
  CHECK(q[0].type == type::kAccel);
  CHECK(q[0].stream_offset == 8);
}

TEST_CASE("witmotion: bad type byte after 0x55 and truncated tail") {
  std::vector<Skip> skips;
  // While acquiring, the accel packet is not confirmed (a bad type follows it), so sync is
  // found on gyro + angle.
  auto p = parse_all(cat({kAccel, hex("55 60 00"), kGyro, kAngle, hex("55 51 00 00")}), {}, &skips);
  REQUIRE(p.size() == 2);
  CHECK(p[0].type == type::kGyro);
  CHECK(p[0].stream_offset == 14);
  REQUIRE(!skips.empty());
  CHECK(skips.back().reason == SkipReason::kTruncated);
  CHECK(skips.back().length == 4);
  CHECK(skips.back().stream_offset == 11 + 3 + 22);
}

TEST_CASE("witmotion: configuration commands with unlock") {
  CHECK(unlock_command() == Command{0xFF, 0xAA, 0x69, 0x88, 0xB5});
  CHECK(save_command() == Command{0xFF, 0xAA, 0x00, 0x00, 0x00});
  CHECK(rate_command(OutputRate::k200Hz) == Command{0xFF, 0xAA, 0x03, 0x0B, 0x00});
  CHECK(baud_command(BaudCode::k115200) == Command{0xFF, 0xAA, 0x04, 0x06, 0x00});
  CHECK(content_command(content::kAccel | content::kGyro | content::kAngle | content::kMag |
                        content::kQuaternion) == Command{0xFF, 0xAA, 0x02, 0x1E, 0x02});
  CHECK(read_register_command(0x03) == Command{0xFF, 0xAA, 0x27, 0x03, 0x00});
  OutputRate r{};
  CHECK(rate_from_hz(100, r));
  CHECK(r == OutputRate::k100Hz);
  CHECK_FALSE(rate_from_hz(150, r));
  DeviceSetup setup;
  setup.apply = true;
  setup.baud = 230400;
  std::vector<std::uint8_t> seq;
  REQUIRE(setup_sequence(setup, seq));
  CHECK(seq == hex("FF AA 69 88 B5  FF AA 02 1E 00  FF AA 69 88 B5  FF AA 03 0B 00 "
                   "FF AA 69 88 B5  FF AA 04 07 00  FF AA 69 88 B5  FF AA 00 00 00"));
  setup.baud = 12345;
  CHECK_FALSE(setup_sequence(setup, seq));
}

TEST_CASE("witmotion: device time packet round trip") {
  DeviceTime t{2024, 5, 10, 14, 30, 7, 250};
  auto p = parse_all(cat({as_vec(encode_time(t)), kAccel}));
  REQUIRE(p.size() == 2);
  auto d = decode_time(p[0]);
  CHECK(d.year == 2024);
  CHECK(d.month == 5);
  CHECK(d.second == 7);
  CHECK(d.millisecond == 250);
}
