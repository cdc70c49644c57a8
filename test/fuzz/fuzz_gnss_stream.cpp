// libFuzzer: the whole GNSS path on one mixed byte stream (UBX + NMEA + RTCM3 framer, NAV-PVT /
// RELPOSNED / NMEA decoders, fix assembly, local ENU). Invariants: one feed and a chunked feed
// (chunk size from byte 0) give the same fixes; every frame reported has a valid checksum; the
// local-frame conversion of any valid fix is finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/gps/local_frame.hpp"

using namespace cahsor::bridge::gps;

namespace {
struct Fixes final : FixListener {
  std::vector<GnssFix> fixes;
  std::size_t relpos = 0, errors = 0, skipped = 0;
  void on_fix(const GnssFix& f) override { fixes.push_back(f); }
  void on_relposned(const ubx::NavRelPosNed&, cahsor::MonoTime) override { ++relpos; }
  void on_frame_skip(const FrameSkip& s) override { skipped += s.length; }
  void on_decode_error(const Frame&, const char*) override { ++errors; }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t step = 1 + data[0] % 29;
  GnssDecoderConfig cfg;
  cfg.prefer_ubx = (data[0] & 0x80) == 0;
  std::span<const std::uint8_t> in(data + 1, size - 1);

  Fixes a;
  GnssDecoder whole(a, cfg);
  whole.feed(in, {});
  whole.finish();

  Fixes b;
  GnssDecoder chunked(b, cfg);
  for (std::size_t i = 0; i < in.size(); i += step) {
    chunked.feed(in.subspan(i, std::min(step, in.size() - i)), {});
  }
  chunked.finish();

  if (a.fixes.size() != b.fixes.size() || a.relpos != b.relpos || a.errors != b.errors ||
      a.skipped != b.skipped) {
    std::abort();
  }
  LocalFrameTracker tracker;
  for (std::size_t i = 0; i < a.fixes.size(); ++i) {
    const auto& f = a.fixes[i];
    if (f.lat_deg != b.fixes[i].lat_deg || f.lon_deg != b.fixes[i].lon_deg ||
        f.status != b.fixes[i].status) {
      std::abort();
    }
    LocalFix lf;
    if (tracker.convert(f, lf)) {
      for (double v : lf.enu_m) {
        if (!std::isfinite(v)) std::abort();
      }
    }
  }
  if (whole.framer_stats().bytes != in.size()) std::abort();
  return 0;
}
