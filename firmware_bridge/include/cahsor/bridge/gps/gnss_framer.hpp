#pragma once
// Demultiplexes one receiver byte stream that carries UBX (B5 62, Fletcher), NMEA ($, XOR) and
// RTCM3 (D3, 10-bit length, CRC-24Q) interleaved. A byte-wise state machine: any chunking gives
// the same frames; after any error it resynchronises on the byte after the failed start, so a
// corrupt length or checksum loses at most that frame. Lengths are bounded per UBX class/id
// (ubx::max_payload), NMEA to nmea::kMaxSentence, RTCM3 to 1023. Allocation-free after
// construction; frames are delivered to a listener and valid only during the call.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge::gps {

enum class FrameKind : std::uint8_t { kUbx, kNmea, kRtcm3 };

struct Frame {
  FrameKind kind = FrameKind::kUbx;
  std::span<const std::uint8_t> bytes;  // the whole frame incl. sync and checksum (NMEA: $..*hh)
  MonoTime rx_time{};                   // reception time of the chunk that completed it
  std::uint64_t stream_offset = 0;      // offset of its first byte in the bytes fed so far
  // UBX only:
  std::uint8_t ubx_class = 0, ubx_id = 0;
  std::span<const std::uint8_t> ubx_payload;
  // RTCM3 only:
  std::uint16_t rtcm_type = 0;
};

enum class FrameError : std::uint8_t {
  kGarbage,  // bytes that start no frame
  kUbxBadChecksum,
  kUbxOversize,  // length above the bound for that class/id
  kNmeaBadChecksum,
  kNmeaMalformed,  // no '*hh', bad character, or too long
  kRtcmBadCrc,
  kRtcmBadHeader,  // reserved bits set
  kTruncated,      // the stream ended inside a frame (finish())
};
const char* to_string(FrameError e);

struct FrameSkip {
  std::uint64_t stream_offset = 0;
  std::size_t length = 0;
  FrameError error = FrameError::kGarbage;
};

class FrameListener {
 public:
  virtual ~FrameListener() = default;
  virtual void on_frame(const Frame& f) = 0;
  virtual void on_skip(const FrameSkip&) {}
};

struct FramerStats {
  std::uint64_t bytes = 0;
  std::uint64_t ubx_frames = 0, nmea_frames = 0, rtcm_frames = 0;
  std::uint64_t skipped_bytes = 0;
  std::uint64_t ubx_checksum_errors = 0, ubx_oversize = 0;
  std::uint64_t nmea_checksum_errors = 0, nmea_malformed = 0;
  std::uint64_t rtcm_crc_errors = 0;
};

std::uint32_t crc24q(std::span<const std::uint8_t> bytes);

class GnssFramer {
 public:
  static constexpr std::size_t kMaxFrame = 8192 + 8;  // largest bounded UBX frame

  void feed(std::span<const std::uint8_t> bytes, MonoTime rx_time, FrameListener& out);
  // End of stream: the bytes of an unfinished frame are reported (kTruncated) and dropped.
  void finish(FrameListener& out);
  void reset();
  const FramerStats& stats() const { return stats_; }

 private:
  void process(MonoTime rx_time, FrameListener& out);
  // Drops n bytes from the front; reports them as one skip of kind e (kGarbage runs merge).
  void drop(std::size_t n, FrameError e, FrameListener& out);
  void flush_garbage(FrameListener& out);
  void emit(FrameKind kind, std::size_t n, MonoTime rx_time, FrameListener& out);

  std::array<std::uint8_t, kMaxFrame> buf_{};
  // The candidate is buf_[head_, head_ + len_): dropping bytes moves head_ instead of copying,
  // so a resync after a large bad frame costs O(frame) rather than O(frame^2).
  std::uint8_t* cand() { return buf_.data() + head_; }
  std::size_t head_ = 0;
  std::size_t len_ = 0;
  std::uint64_t buf_offset_ = 0;  // stream offset of the candidate's first byte
  std::size_t nmea_scanned_ = 1;  // NMEA candidate: bytes already checked
  FrameSkip garbage_{};           // pending merged garbage run
  FramerStats stats_;
};

}  // namespace cahsor::bridge::gps
