#include "cahsor/bridge/can/cannelloni.hpp"

#include <algorithm>
#include <string>

namespace cahsor::bridge {

namespace {
void put_u32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}

CannelloniDecodeResult fail(std::size_t offset, const char* why) {
  CannelloniDecodeResult r;
  r.ok = false;
  r.error_offset = offset;
  r.error = why;
  return r;
}
}  // namespace

std::size_t cannelloni_encode(std::span<const CanFrame> frames, std::uint8_t seq_no,
                              std::span<std::uint8_t> out) {
  if (frames.size() > kCannelloniMaxFramesPerDatagram) return 0;
  std::size_t need = kCannelloniHeaderSize;
  for (const CanFrame& f : frames) {
    if (!f.valid()) return 0;
    need += kCannelloniFrameBaseSize + (f.is_rtr() ? 0 : f.dlc);
  }
  if (need > out.size()) return 0;
  std::uint8_t* p = out.data();
  p[0] = kCannelloniVersion;
  p[1] = kCannelloniOpData;
  p[2] = seq_no;
  p[3] = static_cast<std::uint8_t>(frames.size() >> 8);
  p[4] = static_cast<std::uint8_t>(frames.size());
  p += kCannelloniHeaderSize;
  for (const CanFrame& f : frames) {
    put_u32(p, f.can_id);
    p[4] = f.dlc;  // classic CAN: FD bit clear, no flags byte
    p += kCannelloniFrameBaseSize;
    if (!f.is_rtr()) {  // RTR frames carry a DLC but no data section (cannelloni parser.cpp)
      std::copy_n(f.data.begin(), f.dlc, p);
      p += f.dlc;
    }
  }
  return need;
}

CannelloniDecodeResult cannelloni_decode(std::span<const std::uint8_t> datagram,
                                         std::span<CanFrame> out) {
  const std::size_t n = datagram.size();
  const std::uint8_t* d = datagram.data();
  if (n < kCannelloniHeaderSize) return fail(n, "datagram shorter than the 5-byte header");
  if (d[0] != kCannelloniVersion) return fail(0, "version is not 2");
  if (d[1] != kCannelloniOpData) return fail(1, "op code is not DATA (0)");
  const std::size_t count = (std::size_t{d[3]} << 8) | d[4];

  // First pass validates everything without writing; the second copies. So a bad datagram
  // delivers nothing and `out` is only touched for a good one.
  std::size_t pos = kCannelloniHeaderSize;
  std::size_t classic = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (n - pos < kCannelloniFrameBaseSize) return fail(pos, "frame header runs past datagram end");
    const std::uint32_t can_id = get_u32(d + pos);
    const std::uint8_t len_byte = d[pos + 4];
    pos += kCannelloniFrameBaseSize;
    const bool fd = (len_byte & kCannelloniFdFlag) != 0;
    const std::size_t len = len_byte & static_cast<std::uint8_t>(~kCannelloniFdFlag);
    if (fd) {
      if (len > kCannelloniMaxFdLen) return fail(pos - 1, "CAN FD length over 64");
      if (n - pos < 1) return fail(pos, "CAN FD flags byte runs past datagram end");
      pos += 1;
    } else if (len > kCanMaxDlc) {
      return fail(pos - 1, "classic CAN length over 8");
    } else if ((can_id & (kCanEffFlag | kCanErrFlag)) == 0 &&
               (can_id & kCanEffMask & ~kCanSffMask) != 0) {
      return fail(pos - kCannelloniFrameBaseSize, "standard id with bits above 0x7FF");
    }
    if ((can_id & kCanRtrFlag) == 0) {
      if (n - pos < len) return fail(pos, "data runs past datagram end");
      pos += len;
    }
    if (!fd) ++classic;
  }
  if (pos != n) return fail(pos, "bytes left after the last frame");
  if (classic > out.size()) return fail(0, "more frames than the receive buffer holds");

  CannelloniDecodeResult r;
  r.ok = true;
  r.seq_no = d[2];
  pos = kCannelloniHeaderSize;
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint32_t can_id = get_u32(d + pos);
    const std::uint8_t len_byte = d[pos + 4];
    pos += kCannelloniFrameBaseSize;
    const bool fd = (len_byte & kCannelloniFdFlag) != 0;
    const std::size_t len = len_byte & static_cast<std::uint8_t>(~kCannelloniFdFlag);
    if (fd) pos += 1;
    const bool rtr = (can_id & kCanRtrFlag) != 0;
    if (fd) {
      ++r.fd_frames_skipped;
    } else {
      CanFrame& f = out[r.frame_count++];
      f = CanFrame{};
      f.can_id = can_id;
      f.dlc = static_cast<std::uint8_t>(len);
      if (!rtr) std::copy_n(d + pos, len, f.data.begin());
    }
    if (!rtr) pos += len;
  }
  return r;
}

std::string CannelloniDecodeResult::describe() const {
  if (ok) return "ok";
  return "byte " + std::to_string(error_offset) + ": " + error;
}

CannelloniSequence::Step CannelloniSequence::observe(std::uint8_t seq) {
  Step s;
  if (!started_) {
    started_ = true;
    expected_ = static_cast<std::uint8_t>(seq + 1);
    return s;
  }
  const auto diff = static_cast<std::uint8_t>(seq - expected_);
  if (diff == 0) {
    expected_ = static_cast<std::uint8_t>(seq + 1);
  } else if (diff < 128) {  // ahead: datagrams were lost
    s.gap = diff;
    expected_ = static_cast<std::uint8_t>(seq + 1);
  } else {  // behind: a late (reordered or duplicated) datagram; keep expecting the same
    s.reordered = true;
  }
  return s;
}

}  // namespace cahsor::bridge
