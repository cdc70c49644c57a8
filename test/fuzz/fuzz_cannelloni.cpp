// libFuzzer: the cannelloni UDP v2 datagram decoder (the bytes a network peer controls).
// Checks beyond "no crash": a decoded datagram re-encodes to exactly the same bytes when it holds
// no CAN FD frames and fits one of our datagrams, every frame is valid(), and nothing is written
// past the output span.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "cahsor/bridge/can/cannelloni.hpp"

using namespace cahsor::bridge;

// NOLINTNEXTLINE(readability-identifier-naming): the name libFuzzer calls
extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  // A small output buffer too, so "more frames than the receive buffer holds" gets exercised.
  std::vector<CanFrame> out((size % 2 == 0) ? 8 : 4096);
  const CannelloniDecodeResult r = cannelloni_decode(in, out);
  if (!r.ok) {
    if (r.frame_count != 0 || r.error_offset > size) std::abort();
    return 0;
  }
  if (r.frame_count > out.size()) std::abort();
  for (std::size_t i = 0; i < r.frame_count; ++i) {
    if (!out[i].valid()) std::abort();
  }
  if (r.fd_frames_skipped == 0 && r.frame_count <= kCannelloniMaxFramesPerDatagram) {
    std::vector<std::uint8_t> again(size + 16);
    const std::size_t n =
        cannelloni_encode(std::span<const CanFrame>(out.data(), r.frame_count), r.seq_no, again);
    if (n != size) std::abort();
    for (std::size_t i = 0; i < n; ++i) {
      if (again[i] != data[i]) std::abort();
    }
  }
  return 0;
}
