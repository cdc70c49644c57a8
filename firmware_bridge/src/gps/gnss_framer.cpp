#include "cahsor/bridge/gps/gnss_framer.hpp"

#include <cstring>

#include "cahsor/bridge/gps/nmea.hpp"
#include "cahsor/bridge/gps/ubx.hpp"

namespace cahsor::bridge::gps {

namespace {
constexpr std::uint8_t kRtcmPreamble = 0xD3;
constexpr std::size_t kRtcmMaxPayload = 1023;

bool is_start(std::uint8_t b) {
  return b == ubx::kSync1 || b == '$' || b == kRtcmPreamble;
}
}  // namespace

const char* to_string(FrameError e) {
  switch (e) {
    case FrameError::kGarbage:
      return "garbage";
    case FrameError::kUbxBadChecksum:
      return "ubx_bad_checksum";
    case FrameError::kUbxOversize:
      return "ubx_oversize";
    case FrameError::kNmeaBadChecksum:
      return "nmea_bad_checksum";
    case FrameError::kNmeaMalformed:
      return "nmea_malformed";
    case FrameError::kRtcmBadCrc:
      return "rtcm_bad_crc";
    case FrameError::kRtcmBadHeader:
      return "rtcm_bad_header";
    case FrameError::kTruncated:
      return "truncated";
  }
  return "?";
}

std::uint32_t crc24q(std::span<const std::uint8_t> bytes) {
  std::uint32_t crc = 0;
  for (std::uint8_t b : bytes) {
    crc ^= static_cast<std::uint32_t>(b) << 16;
    for (int i = 0; i < 8; ++i) {
      crc <<= 1;
      if (crc & 0x1000000) crc ^= 0x1864CFB;
    }
  }
  return crc & 0xFFFFFF;
}

void GnssFramer::reset() {
  head_ = 0;
  len_ = 0;
  buf_offset_ = stats_.bytes;
  nmea_scanned_ = 1;
  garbage_ = {};
}

void GnssFramer::flush_garbage(FrameListener& out) {
  if (garbage_.length > 0) {
    out.on_skip(garbage_);
    garbage_ = {};
  }
}

void GnssFramer::drop(std::size_t n, FrameError e, FrameListener& out) {
  if (n > len_) n = len_;
  if (n == 0) return;
  stats_.skipped_bytes += n;
  if (e == FrameError::kGarbage) {
    if (garbage_.length > 0 && garbage_.stream_offset + garbage_.length != buf_offset_) {
      flush_garbage(out);
    }
    if (garbage_.length == 0) {
      garbage_.stream_offset = buf_offset_;
      garbage_.error = FrameError::kGarbage;
    }
    garbage_.length += n;
  } else {
    flush_garbage(out);
    switch (e) {
      case FrameError::kUbxBadChecksum:
        ++stats_.ubx_checksum_errors;
        break;
      case FrameError::kUbxOversize:
        ++stats_.ubx_oversize;
        break;
      case FrameError::kNmeaBadChecksum:
        ++stats_.nmea_checksum_errors;
        break;
      case FrameError::kNmeaMalformed:
        ++stats_.nmea_malformed;
        break;
      case FrameError::kRtcmBadCrc:
      case FrameError::kRtcmBadHeader:
        ++stats_.rtcm_crc_errors;
        break;
      default:
        break;
    }
    out.on_skip(FrameSkip{buf_offset_, n, e});
  }
  head_ += n;
  len_ -= n;
  if (len_ == 0) head_ = 0;
  buf_offset_ += n;
  nmea_scanned_ = 1;
}

void GnssFramer::emit(FrameKind kind, std::size_t n, MonoTime rx_time, FrameListener& out) {
  flush_garbage(out);
  const std::uint8_t* b = cand();
  Frame f;
  f.kind = kind;
  f.bytes = std::span<const std::uint8_t>(b, n);
  f.rx_time = rx_time;
  f.stream_offset = buf_offset_;
  if (kind == FrameKind::kUbx) {
    f.ubx_class = b[2];
    f.ubx_id = b[3];
    f.ubx_payload = std::span<const std::uint8_t>(b + 6, n - 8);
    ++stats_.ubx_frames;
  } else if (kind == FrameKind::kRtcm3) {
    if (n >= 8) f.rtcm_type = static_cast<std::uint16_t>((b[3] << 4) | (b[4] >> 4));
    ++stats_.rtcm_frames;
  } else {
    // Hand over "$...*hh" without the line ending.
    std::size_t m = n;
    while (m > 0 && (b[m - 1] == '\n' || b[m - 1] == '\r')) {
      --m;
    }
    f.bytes = std::span<const std::uint8_t>(b, m);
    ++stats_.nmea_frames;
  }
  out.on_frame(f);
  // The listener has seen the bytes; now they may go.
  head_ += n;
  len_ -= n;
  if (len_ == 0) head_ = 0;
  buf_offset_ += n;
  nmea_scanned_ = 1;
}

void GnssFramer::process(MonoTime rx_time, FrameListener& out) {
  for (;;) {
    if (len_ == 0) return;
    const std::uint8_t* b = cand();
    const std::uint8_t b0 = b[0];
    if (!is_start(b0)) {
      std::size_t k = 1;
      while (k < len_ && !is_start(b[k])) {
        ++k;
      }
      drop(k, FrameError::kGarbage, out);
      continue;
    }
    if (b0 == ubx::kSync1) {
      if (len_ < 2) return;
      if (b[1] != ubx::kSync2) {
        drop(1, FrameError::kGarbage, out);
        continue;
      }
      if (len_ < 6) return;
      const std::size_t length = b[4] | (static_cast<std::size_t>(b[5]) << 8);
      if (length > ubx::max_payload(b[2], b[3])) {
        drop(1, FrameError::kUbxOversize, out);
        continue;
      }
      const std::size_t need = length + ubx::kOverhead;
      if (len_ < need) return;
      auto ck = ubx::checksum(std::span<const std::uint8_t>(b + 2, need - 4));
      if (ck[0] != b[need - 2] || ck[1] != b[need - 1]) {
        drop(1, FrameError::kUbxBadChecksum, out);
        continue;
      }
      emit(FrameKind::kUbx, need, rx_time, out);
      continue;
    }
    if (b0 == kRtcmPreamble) {
      if (len_ < 3) return;
      if ((b[1] & 0xFC) != 0) {
        drop(1, FrameError::kRtcmBadHeader, out);
        continue;
      }
      const std::size_t length = ((b[1] & 0x03u) << 8) | b[2];
      const std::size_t need = length + 6;
      if (length > kRtcmMaxPayload) {  // cannot happen with 10 bits; kept for clarity
        drop(1, FrameError::kRtcmBadHeader, out);
        continue;
      }
      if (len_ < need) return;
      const std::uint32_t crc = crc24q(std::span<const std::uint8_t>(b, need - 3));
      const std::uint32_t got = (static_cast<std::uint32_t>(b[need - 3]) << 16) |
                                (static_cast<std::uint32_t>(b[need - 2]) << 8) | b[need - 1];
      if (crc != got) {
        drop(1, FrameError::kRtcmBadCrc, out);
        continue;
      }
      emit(FrameKind::kRtcm3, need, rx_time, out);
      continue;
    }
    // NMEA: '$' then printable characters up to '\n' (optionally preceded by '\r').
    std::size_t i = nmea_scanned_;
    bool done = false;
    for (; i < len_; ++i) {
      const std::uint8_t c = b[i];
      if (c == '\n') {
        done = true;
        break;
      }
      const bool cr_ok = c == '\r' && (i + 1 == len_ || b[i + 1] == '\n');
      if (!cr_ok && (c < 0x20 || c > 0x7E || c == '$')) break;
    }
    if (done) {
      std::string_view line(reinterpret_cast<const char*>(b), i + 1);
      if (nmea::verify(line)) {
        emit(FrameKind::kNmea, i + 1, rx_time, out);
      } else {
        // A complete printable line: a corrupt sentence, dropped whole.
        const bool has_star = i >= 4 && b[i - (b[i - 1] == '\r' ? 4 : 3)] == '*';
        drop(i + 1, has_star ? FrameError::kNmeaBadChecksum : FrameError::kNmeaMalformed, out);
      }
      continue;
    }
    if (i < len_) {
      // A byte that cannot be in a sentence: this '$' started none. Rescan after it.
      drop(1, FrameError::kNmeaMalformed, out);
      continue;
    }
    nmea_scanned_ = len_;
    if (len_ > nmea::kMaxSentence + 2) {
      drop(1, FrameError::kNmeaMalformed, out);
      continue;
    }
    return;
  }
}

void GnssFramer::feed(std::span<const std::uint8_t> bytes, MonoTime rx_time, FrameListener& out) {
  for (std::uint8_t byte : bytes) {
    if (head_ + len_ == buf_.size()) {  // compact: the candidate moves to the front
      std::memmove(buf_.data(), buf_.data() + head_, len_);
      head_ = 0;
    }
    buf_[head_ + len_++] = byte;
    ++stats_.bytes;
    process(rx_time, out);
  }
  // Garbage is reported once the run ends, or here when nothing is pending (so a live stream
  // of noise is still visible while it lasts).
  if (len_ == 0) flush_garbage(out);
}

void GnssFramer::finish(FrameListener& out) {
  if (len_ > 0) drop(len_, FrameError::kTruncated, out);
  flush_garbage(out);
}

}  // namespace cahsor::bridge::gps
