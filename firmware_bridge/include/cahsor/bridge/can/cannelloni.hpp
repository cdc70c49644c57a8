#pragma once
// cannelloni UDP format, version 2 — pure encoder/decoder, no sockets.
//
// Checked against cannelloni's own description and code (mguentner/cannelloni:
// doc/udp_format.md "cannelloni UDP/SCTP Format version 2", cannelloni.h
// CANNELLONI_FRAME_VERSION 2 / enum op_codes {DATA, ACK, NACK}, parser.cpp
// parseFrames/buildPacket):
//
//   header  : version u8 (= 2) | op_code u8 (DATA = 0) | seq_no u8 | count u16 BE
//   frame*  : can_id u32 BE (with EFF/RTR/ERR flag bits, linux/can.h)
//             len u8 (bit 0x80 set = CAN FD, then one flags byte follows)
//             data[len & 0x7F]   -- omitted entirely for RTR frames (len still carries the DLC)
//
// What this decoder does with what it is given (never trusts a length):
//  - datagram shorter than the 5-byte header, version != 2, op_code != DATA,
//    a frame header or data running past the datagram end, a classic frame with len > 8,
//    an FD frame with len > 64, or bytes left over after `count` frames: the WHOLE datagram is
//    malformed and no frame from it is delivered (a half-trusted datagram is worse than none).
//  - a well-formed CAN FD frame is skipped and counted in `fd_frames_skipped` (we are classic CAN).
//  - count == 0 is a valid keep-alive: no frames.
// Encoding never sets the FD bit and emits at most kCannelloniMaxFramesPerDatagram frames.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "cahsor/bridge/can/can_frame.hpp"

namespace cahsor::bridge {

inline constexpr std::uint8_t kCannelloniVersion = 2;
inline constexpr std::uint8_t kCannelloniOpData = 0;
inline constexpr std::size_t kCannelloniHeaderSize = 5;
inline constexpr std::size_t kCannelloniFrameBaseSize = 5;  // can_id + len
inline constexpr std::uint8_t kCannelloniFdFlag = 0x80;
inline constexpr std::size_t kCannelloniMaxFdLen = 64;
// Largest classic frame on the wire: 5 + 8 bytes.
inline constexpr std::size_t kCannelloniMaxFrameSize = kCannelloniFrameBaseSize + 8;
// We never build datagrams above this (fits a 1500-byte Ethernet MTU, as cannelloni's default).
inline constexpr std::size_t kCannelloniMaxDatagram = 1472;
inline constexpr std::size_t kCannelloniMaxFramesPerDatagram =
    (kCannelloniMaxDatagram - kCannelloniHeaderSize) / kCannelloniMaxFrameSize;  // 112

// Encodes `frames` (each must be valid(); at most kCannelloniMaxFramesPerDatagram) into `out`.
// Returns the number of bytes written, or 0 if `out` is too small / a frame is invalid / too many.
std::size_t cannelloni_encode(std::span<const CanFrame> frames, std::uint8_t seq_no,
                              std::span<std::uint8_t> out);

struct CannelloniDecodeResult {
  bool ok = false;
  std::uint8_t seq_no = 0;
  std::size_t frame_count = 0;        // classic frames written to the output span
  std::size_t fd_frames_skipped = 0;  // well-formed FD frames left out
  std::size_t error_offset = 0;       // byte offset of the problem when !ok
  const char* error = "";             // static text when !ok, e.g. "data runs past datagram end"
  std::string describe() const;       // "byte 17: data runs past datagram end"
};

// Decodes one datagram into `out` (which must hold the datagram's count; more frames than
// out.size() is an error "more frames than the receive buffer holds"). Pure, never reads past
// datagram.size(), never writes past out.size().
CannelloniDecodeResult cannelloni_decode(std::span<const std::uint8_t> datagram,
                                         std::span<CanFrame> out);

// Sequence-number bookkeeping (u8, wraps). Returns how many datagrams were skipped between the
// previous and this one: 0 in order; (seq - expected) mod 256 otherwise. A datagram that arrives
// late (within 128 behind) is counted as reordered, not as a gap.
class CannelloniSequence {
 public:
  struct Step {
    std::uint32_t gap = 0;
    bool reordered = false;
  };
  Step observe(std::uint8_t seq);

 private:
  bool started_ = false;
  std::uint8_t expected_ = 0;
};

}  // namespace cahsor::bridge
