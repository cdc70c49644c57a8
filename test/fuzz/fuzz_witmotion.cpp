// libFuzzer: the WitMotion parser and sample assembler. Invariants: any chunking gives the same
// packets as one feed; every packet reported re-encodes to bytes with a valid checksum; the
// bytes reported as packets plus skipped bytes plus the held tail account for every input byte.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"

namespace wt = cahsor::bridge::imu::witmotion;
namespace imu = cahsor::bridge::imu;

namespace {
struct Collect final : wt::PacketListener {
  std::vector<wt::Packet> packets;
  std::size_t skipped = 0;
  void on_packet(const wt::Packet& p) override { packets.push_back(p); }
  void on_skip(const wt::Skip& s) override { skipped += s.length; }
};
struct Sink final : imu::SampleListener {
  std::size_t n = 0;
  void on_sample(const imu::ImuSample&) override { ++n; }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t step = 1 + data[0] % 13;
  std::span<const std::uint8_t> in(data + 1, size - 1);

  wt::WitMotionParser whole;
  Collect a;
  whole.feed(in, {}, a);
  whole.finish(a);

  wt::WitMotionParser chunked;
  Collect b;
  for (std::size_t i = 0; i < in.size(); i += step) {
    chunked.feed(in.subspan(i, std::min(step, in.size() - i)), {}, b);
  }
  chunked.finish(b);

  if (a.packets.size() != b.packets.size()) std::abort();
  for (std::size_t i = 0; i < a.packets.size(); ++i) {
    const auto& p = a.packets[i];
    if (p.type != b.packets[i].type || p.data != b.packets[i].data ||
        p.stream_offset != b.packets[i].stream_offset) {
      std::abort();
    }
    auto bytes = wt::encode_packet(p.type, p.data);
    for (std::size_t k = 0; k < wt::kPacketSize; ++k) {
      if (in[p.stream_offset + k] != bytes[k]) std::abort();
    }
  }
  if (a.packets.size() * wt::kPacketSize + a.skipped != in.size()) std::abort();

  // The assembler must accept any packet sequence.
  Sink sink;
  imu::ImuAssembler assembler(sink);
  for (const auto& p : a.packets)
    assembler.on_packet(p);
  assembler.flush();
  return 0;
}
