// libFuzzer: the dataset builder's lcm-logger log reader (tools/dataset lcm_log.hpp) and the
// decoding of a log's raw channels (recording.hpp). Invariants: events come out in file order,
// whole, inside the input and not overlapping; event_at() finds each again; damage is reported
// at increasing offsets inside the input; the bytes of the events and of the reported damage
// never exceed the input; decoding whatever the events hold never crashes, reports at least the
// log's own damage, and gives no NaN sample times and no frame outside the input.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "cahsor/dataset/lcm_log.hpp"
#include "cahsor/dataset/recording.hpp"

namespace ds = cahsor::dataset;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {  // NOLINT
  const std::span<const std::uint8_t> in(data, size);
  ds::LogParser p(in, "fuzz.lcmlog");
  ds::LogEvent ev;
  std::uint64_t end = 0, used = 0;
  while (p.next(ev)) {
    const std::uint64_t len = ds::kLcmEventHeader + ev.channel.size() + ev.data.size();
    if (ev.offset < end || ev.offset + len > size) std::abort();
    if (ev.channel.empty() || ev.data.data() != data + ev.data_offset()) std::abort();
    for (const char c : ev.channel)
      if (c < 0x21 || c > 0x7E) std::abort();
    ds::LogEvent again;
    if (!p.event_at(ev.offset, again) || again.channel != ev.channel ||
        again.data.size() != ev.data.size())
      std::abort();
    end = ev.offset + len;
    used += len;
  }
  std::uint64_t prev = 0;
  for (const ds::LogError& e : p.errors()) {
    if (e.offset >= size || e.offset < prev || e.what.empty()) std::abort();
    prev = e.offset;
  }
  if (used > size) std::abort();

  ds::LogParser again(in, "fuzz.lcmlog");
  const ds::Recording rec = ds::read_recording(again, ds::RecordingOptions{});
  if (rec.errors.size() < p.errors().size()) std::abort();
  for (const ds::ImuRecord& s : rec.imu)
    if (std::isnan(s.t) || std::isnan(s.rx_t)) std::abort();
  for (const ds::FrameRecord& f : rec.frames)
    if (f.event_offset >= size) std::abort();
  return 0;
}
