// cannelloni UDP format v2 encoder/decoder, byte by byte, and every malformed shape.
#include <catch2/catch.hpp>

#include <vector>

#include "cahsor/bridge/can/cannelloni.hpp"

using namespace cahsor::bridge;
using Bytes = std::vector<std::uint8_t>;

namespace {
CannelloniDecodeResult decode(const Bytes& b, std::vector<CanFrame>& out) {
  out.assign(16, CanFrame{});
  auto r = cannelloni_decode(b, out);
  out.resize(r.ok ? r.frame_count : 0);
  return r;
}
}  // namespace

TEST_CASE("encode: header and one standard frame, byte-exact", "[cannelloni]") {
  const CanFrame f =
      CanFrame::standard(0x111, std::array<std::uint8_t, 8>{0x04, 0xB0, 0, 0, 0, 0, 0x01, 0x2C});
  std::array<std::uint8_t, 64> buf{};
  const std::size_t n = cannelloni_encode(std::span<const CanFrame>(&f, 1), 0x7E, buf);
  const Bytes expect{0x02, 0x00, 0x7E, 0x00, 0x01,                     // v2, DATA, seq, count
                     0x00, 0x00, 0x01, 0x11, 0x08,                     // can_id BE, len
                     0x04, 0xB0, 0x00, 0x00, 0x00, 0x00, 0x01, 0x2C};  // data
  CHECK(Bytes(buf.begin(), buf.begin() + static_cast<long>(n)) == expect);
}

TEST_CASE("encode: extended, RTR (no data section), error frame, DLC 0", "[cannelloni]") {
  const std::vector<CanFrame> frames{
      CanFrame::extended(0x1ABCDEF0 & 0x1FFFFFFF, std::array<std::uint8_t, 1>{0x55}),
      CanFrame::remote(0x7FF, 6), error_frame_for(BusEvent::kBusOff), CanFrame::standard(0x001)};
  std::array<std::uint8_t, 128> buf{};
  const std::size_t n = cannelloni_encode(frames, 0, buf);
  const Bytes expect{0x02, 0x00, 0x00, 0x00, 0x04,                             //
                     0x9A, 0xBC, 0xDE, 0xF0, 0x01, 0x55,                       // EFF
                     0x40, 0x00, 0x07, 0xFF, 0x06,                             // RTR dlc 6
                     0x20, 0x00, 0x00, 0x40, 0x08, 0,    0, 0, 0, 0, 0, 0, 0,  // ERR busoff
                     0x00, 0x00, 0x00, 0x01, 0x00};                            // dlc 0
  CHECK(Bytes(buf.begin(), buf.begin() + static_cast<long>(n)) == expect);
  std::vector<CanFrame> back;
  const auto r = decode(Bytes(buf.begin(), buf.begin() + static_cast<long>(n)), back);
  REQUIRE(r.ok);
  CHECK(back == frames);
}

TEST_CASE("encode refuses invalid frames, too many frames and small buffers", "[cannelloni]") {
  std::array<std::uint8_t, 2048> buf{};
  CanFrame bad;
  bad.can_id = 0x800;
  CHECK(cannelloni_encode(std::span<const CanFrame>(&bad, 1), 0, buf) == 0);
  std::vector<CanFrame> many(kCannelloniMaxFramesPerDatagram + 1, CanFrame::standard(1));
  CHECK(cannelloni_encode(many, 0, buf) == 0);
  many.pop_back();
  CHECK(cannelloni_encode(many, 0, buf) == 5 + 5 * many.size());
  const CanFrame f = CanFrame::standard(1, std::array<std::uint8_t, 8>{});
  std::array<std::uint8_t, 17> small{};
  CHECK(cannelloni_encode(std::span<const CanFrame>(&f, 1), 0, small) == 0);
  std::array<std::uint8_t, 18> exact{};
  CHECK(cannelloni_encode(std::span<const CanFrame>(&f, 1), 0, exact) == 18);
}

TEST_CASE("decode: several frames per datagram, count 0 keep-alive", "[cannelloni]") {
  std::vector<CanFrame> out;
  auto r = decode({0x02, 0x00, 0x05, 0x00, 0x00}, out);
  CHECK(r.ok);
  CHECK(r.seq_no == 5);
  CHECK(out.empty());
  r = decode({0x02, 0x00, 0x09, 0x00, 0x02, 0x00, 0x00, 0x02, 0x21, 0x02, 0xAB, 0xCD, 0x00, 0x00,
              0x02, 0x11, 0x01, 0xEE},
             out);
  REQUIRE(r.ok);
  REQUIRE(out.size() == 2);
  CHECK(out[0] == CanFrame::standard(0x221, std::array<std::uint8_t, 2>{0xAB, 0xCD}));
  CHECK(out[1] == CanFrame::standard(0x211, std::array<std::uint8_t, 1>{0xEE}));
}

TEST_CASE("decode: every malformed shape drops the whole datagram", "[cannelloni]") {
  struct C {
    Bytes b;
    std::size_t offset;
    const char* why;
  };
  const C cases[] = {
      {{}, 0, "datagram shorter than the 5-byte header"},
      {{0x02, 0x00, 0x00, 0x00}, 4, "datagram shorter than the 5-byte header"},
      {{0x01, 0x00, 0x00, 0x00, 0x00}, 0, "version is not 2"},
      {{0x02, 0x01, 0x00, 0x00, 0x00}, 1, "op code is not DATA (0)"},  // ACK
      {{0x02, 0x00, 0x00, 0x00, 0x01}, 5, "frame header runs past datagram end"},
      {{0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11}, 5, "frame header runs past datagram end"},
      {{0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11, 0x09, 0, 0, 0, 0, 0, 0, 0, 0, 0},
       9,
       "classic CAN length over 8"},
      {{0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11, 0x02, 0xAA},
       10,
       "data runs past datagram end"},
      {{0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 0x08, 0x00, 0x00},
       5,
       "standard id with bits above 0x7FF"},
      {{0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11, 0x00, 0xFF},
       10,
       "bytes left after the last frame"},
      {{0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11, 0xC1}, 9, "CAN FD length over 64"},
      {{0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11, 0x81},
       10,
       "CAN FD flags byte runs past datagram end"},
      // first frame fine, second truncated: nothing delivered
      {{0x02, 0x00, 0x00, 0x00, 0x02, 0, 0, 1, 0x11, 0x01, 0x01, 0, 0, 2, 0x11, 0x08, 0x01},
       16,
       "data runs past datagram end"},
      // count says 3, only 1 present
      {{0x02, 0x00, 0x00, 0x00, 0x03, 0, 0, 1, 0x11, 0x00},
       10,
       "frame header runs past datagram end"},
  };
  for (const C& c : cases) {
    std::vector<CanFrame> out(16, CanFrame::standard(0x7AA));
    const auto r = cannelloni_decode(c.b, out);
    INFO(r.describe());
    CHECK_FALSE(r.ok);
    CHECK(std::string(r.error) == c.why);
    CHECK(r.error_offset == c.offset);
    CHECK(r.frame_count == 0);
    CHECK(out[0] == CanFrame::standard(0x7AA));  // untouched
  }
}

TEST_CASE("decode: a well-formed CAN FD frame is skipped and counted", "[cannelloni]") {
  // FD frame len 12 with flags byte, then a classic frame.
  Bytes b{0x02, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x01, 0x23, 0x8C, 0x01};
  for (int i = 0; i < 12; ++i) {
    b.push_back(static_cast<std::uint8_t>(i));
  }
  for (const std::uint8_t x : {0x00, 0x00, 0x01, 0x24, 0x01, 0x77}) {
    b.push_back(x);
  }
  std::vector<CanFrame> out;
  const auto r = decode(b, out);
  REQUIRE(r.ok);
  CHECK(r.fd_frames_skipped == 1);
  REQUIRE(out.size() == 1);
  CHECK(out[0] == CanFrame::standard(0x124, std::array<std::uint8_t, 1>{0x77}));
}

TEST_CASE("decode: RTR frames read no data section even with a DLC", "[cannelloni]") {
  std::vector<CanFrame> out;
  const auto r = decode({0x02, 0x00, 0x00, 0x00, 0x01, 0x40, 0x00, 0x01, 0x23, 0x08}, out);
  REQUIRE(r.ok);
  REQUIRE(out.size() == 1);
  CHECK(out[0] == CanFrame::remote(0x123, 8));
}

TEST_CASE("decode: more frames than the output holds is an error, not an overflow",
          "[cannelloni]") {
  const std::vector<CanFrame> frames(5, CanFrame::standard(0x10));
  std::array<std::uint8_t, 64> buf{};
  const std::size_t n = cannelloni_encode(frames, 0, buf);
  std::array<CanFrame, 4> out{};
  const auto r = cannelloni_decode(std::span<const std::uint8_t>(buf.data(), n), out);
  CHECK_FALSE(r.ok);
  CHECK(std::string(r.error) == "more frames than the receive buffer holds");
}

TEST_CASE("sequence numbers: gaps, wrap-around, late datagrams", "[cannelloni]") {
  CannelloniSequence s;
  CHECK(s.observe(250).gap == 0);  // first one sets the expectation
  CHECK(s.observe(251).gap == 0);
  CHECK(s.observe(255).gap == 3);  // 252..254 missing
  CHECK(s.observe(0).gap == 0);    // wraps
  CHECK(s.observe(2).gap == 1);
  const auto late = s.observe(1);
  CHECK(late.gap == 0);
  CHECK(late.reordered);
  CHECK(s.observe(3).gap == 0);
}
