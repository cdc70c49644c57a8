// The mixed-stream framer (UBX + NMEA + RTCM3 on one port): chunking, garbage, truncated and
// oversized lengths (the ubxtranslator 0xFFFF bug), zero-length payloads, bad checksums, resync.
#include <catch2/catch.hpp>

#include "cahsor/bridge/gps/gnss_framer.hpp"
#include "cahsor/bridge/gps/nmea.hpp"
#include "cahsor/bridge/gps/ubx.hpp"
#include "test_util.hpp"

using namespace cahsor::bridge::gps;
using sensors_test::bytes;
using sensors_test::hex;

namespace {

struct Collect final : FrameListener {
  std::vector<FrameKind> kinds;
  std::vector<std::vector<std::uint8_t>> frames;
  std::vector<std::uint64_t> offsets;
  std::vector<FrameSkip> skips;
  void on_frame(const Frame& f) override {
    kinds.push_back(f.kind);
    frames.emplace_back(f.bytes.begin(), f.bytes.end());
    offsets.push_back(f.stream_offset);
  }
  void on_skip(const FrameSkip& s) override { skips.push_back(s); }
  std::size_t skipped() const {
    std::size_t n = 0;
    for (auto& s : skips)
      n += s.length;
    return n;
  }
};

std::vector<std::uint8_t> rtcm_frame(std::vector<std::uint8_t> payload) {
  std::vector<std::uint8_t> f{0xD3, static_cast<std::uint8_t>((payload.size() >> 8) & 0x03),
                              static_cast<std::uint8_t>(payload.size() & 0xFF)};
  f.insert(f.end(), payload.begin(), payload.end());
  auto crc = crc24q(f);
  f.push_back(static_cast<std::uint8_t>(crc >> 16));
  f.push_back(static_cast<std::uint8_t>(crc >> 8));
  f.push_back(static_cast<std::uint8_t>(crc));
  return f;
}

void append(std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
}

const char* kGga =
    "$GNGGA,143000.00,3849.80000,N,07718.44400,W,4,12,0.58,125.3,M,-33.1,M,1.0,0000*58\r\n";

}  // namespace

TEST_CASE("framer: CRC-24Q check value") {
  CHECK(crc24q(bytes("123456789")) == 0xCDE703u);
}

TEST_CASE("framer: a mixed stream gives the same frames under every chunking") {
  ubx::NavPvt pvt;
  pvt.itow_ms = 1000;
  pvt.fix_type = 3;
  std::vector<std::uint8_t> stream;
  append(stream, ubx::encode_nav_pvt(pvt));
  append(stream, bytes(kGga));
  append(stream, rtcm_frame({0x3E, 0xD0, 0x00, 0x01, 0x02}));          // type 1005
  append(stream, ubx::encode_poll(0x0A, 0x04));                        // zero-length payload
  append(stream, bytes("$GNVTG,333.57,T,,M,2.197,N,4.068,K,R*36\n"));  // LF only
  append(stream, ubx::encode_nav_pvt(pvt));
  for (int mode = 0; mode <= 4; ++mode) {
    GnssFramer framer;
    Collect c;
    sensors_test::chunked(
        stream, mode, 99u + static_cast<unsigned>(mode), [&](auto s) { framer.feed(s, {}, c); },
        13);
    framer.finish(c);
    REQUIRE(c.kinds.size() == 6);
    CHECK(c.kinds == std::vector<FrameKind>{FrameKind::kUbx, FrameKind::kNmea, FrameKind::kRtcm3,
                                            FrameKind::kUbx, FrameKind::kNmea, FrameKind::kUbx});
    CHECK(c.offsets[1] == 100);
    CHECK(c.frames[1].back() == '8');  // the NMEA frame is "$...*58" without CR LF
    CHECK(c.skips.empty());
    CHECK(framer.stats().rtcm_frames == 1);
  }
}

TEST_CASE("framer: garbage between frames is reported with offsets and nothing is lost") {
  std::vector<std::uint8_t> stream = hex("00 11 B5 00 62 24 0D 0A D3 FF");
  const std::size_t garbage = stream.size();
  append(stream, bytes(kGga));
  append(stream, hex("FF FF"));
  append(stream, ubx::encode_poll(0x01, 0x07));
  GnssFramer framer;
  Collect c;
  framer.feed(stream, {}, c);
  framer.finish(c);
  REQUIRE(c.kinds.size() == 2);
  CHECK(c.offsets[0] == garbage);
  CHECK(c.skipped() == garbage + 2);
  for (const auto& s : c.skips)
    CHECK(s.stream_offset + s.length <= stream.size());
  CHECK(framer.stats().skipped_bytes == garbage + 2);
}

TEST_CASE("framer: a corrupt 0xFFFF length does not swallow the frames behind it") {
  // B5 62 01 07 FF FF: NAV-PVT is bounded to 92 bytes, so the header is rejected at once.
  std::vector<std::uint8_t> stream = hex("B5 62 01 07 FF FF 01 02 03");
  append(stream, bytes(kGga));
  append(stream, ubx::encode_poll(0x0A, 0x04));
  GnssFramer framer;
  Collect c;
  framer.feed(stream, {}, c);
  REQUIRE(c.kinds.size() == 2);
  CHECK(c.offsets[0] == 9);
  CHECK(framer.stats().ubx_oversize == 1);
  // An unknown class with a large length is bounded too.
  GnssFramer f2;
  Collect c2;
  std::vector<std::uint8_t> s2 = hex("B5 62 77 01 00 F0");
  append(s2, bytes(kGga));
  f2.feed(s2, {}, c2);
  REQUIRE(c2.kinds.size() == 1);
  CHECK(f2.stats().ubx_oversize == 1);
}

TEST_CASE("framer: wrong UBX checksum drops only that frame and resync inside it works") {
  ubx::NavPvt pvt;
  pvt.itow_ms = 5;
  auto good = ubx::encode_nav_pvt(pvt);
  auto bad = good;
  bad[50] ^= 0x40;
  // A valid frame hidden inside the corrupt one's payload must still be found on resync.
  auto poll = ubx::encode_poll(0x06, 0x00);
  std::copy(poll.begin(), poll.end(), bad.begin() + 20);
  std::vector<std::uint8_t> stream = bad;
  append(stream, good);
  GnssFramer framer;
  Collect c;
  sensors_test::chunked(stream, 1, 0, [&](auto s) { framer.feed(s, {}, c); });
  REQUIRE(c.kinds.size() == 2);
  CHECK(c.offsets[0] == 20);   // the embedded poll
  CHECK(c.offsets[1] == 100);  // the good NAV-PVT
  CHECK(framer.stats().ubx_checksum_errors == 1);
}

TEST_CASE("framer: NMEA bad checksum, overlong line, binary inside a sentence") {
  std::vector<std::uint8_t> stream =
      bytes("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48\r\n");  // bad
  append(stream, bytes("$" + std::string(300, 'A') + "\r\n"));  // too long, no checksum
  append(stream, bytes("$GPGGA,1235"));                         // cut by a UBX frame
  append(stream, ubx::encode_poll(0x0A, 0x04));
  append(stream, bytes(kGga));
  GnssFramer framer;
  Collect c;
  framer.feed(stream, {}, c);
  REQUIRE(c.kinds.size() == 2);
  CHECK(c.kinds[0] == FrameKind::kUbx);
  CHECK(c.kinds[1] == FrameKind::kNmea);
  CHECK(framer.stats().nmea_checksum_errors == 1);
  CHECK(framer.stats().nmea_malformed >= 2);
}

TEST_CASE("framer: RTCM3 with a bad CRC is skipped and a truncated tail is reported at finish") {
  auto r = rtcm_frame(std::vector<std::uint8_t>(40, 0x5A));
  auto bad = r;
  bad[10] ^= 1;
  std::vector<std::uint8_t> stream = bad;
  append(stream, r);
  auto pvt = ubx::encode_nav_pvt({});
  append(stream, std::vector<std::uint8_t>(pvt.begin(), pvt.begin() + 50));
  GnssFramer framer;
  Collect c;
  framer.feed(stream, {}, c);
  framer.finish(c);
  REQUIRE(c.kinds.size() == 1);
  CHECK(c.kinds[0] == FrameKind::kRtcm3);
  CHECK(framer.stats().rtcm_crc_errors == 1);
  REQUIRE(!c.skips.empty());
  CHECK(c.skips.back().error == FrameError::kTruncated);
  CHECK(c.skips.back().length == 50);
  CHECK(c.skipped() == stream.size() - r.size());
}

TEST_CASE("framer: random noise never produces a frame with a wrong checksum") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::uint8_t> noise(200000);
  for (auto& b : noise)
    b = static_cast<std::uint8_t>(byte(rng));
  struct Check final : FrameListener {
    std::size_t frames = 0;
    void on_frame(const Frame& f) override {
      ++frames;
      if (f.kind == FrameKind::kUbx) {
        auto ck = ubx::checksum(f.bytes.subspan(2, f.bytes.size() - 4));
        CHECK(ck[0] == f.bytes[f.bytes.size() - 2]);
        CHECK(ck[1] == f.bytes[f.bytes.size() - 1]);
        CHECK(f.ubx_payload.size() <= ubx::max_payload(f.ubx_class, f.ubx_id));
      } else if (f.kind == FrameKind::kNmea) {
        std::string_view s(reinterpret_cast<const char*>(f.bytes.data()), f.bytes.size());
        CHECK(nmea::verify(s));
      }
    }
  } check;
  GnssFramer framer;
  framer.feed(noise, {}, check);
  framer.finish(check);
  CHECK(framer.stats().bytes == noise.size());
}
