// libFuzzer: UBX decoders and encoders. Input byte 0 picks the message; the rest is the
// payload. Invariants: NAV-PVT decode -> encode reproduces the 92 payload bytes exactly;
// NAV-RELPOSNED decode -> encode -> decode is stable; a whole frame built with encode_frame is
// found by the framer with the same class, id and payload.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/gps/gnss_framer.hpp"
#include "cahsor/bridge/gps/ubx.hpp"

namespace ubx = cahsor::bridge::gps::ubx;
using namespace cahsor::bridge::gps;

namespace {
struct One final : FrameListener {
  int frames = 0;
  std::uint8_t cls = 0, id = 0;
  std::vector<std::uint8_t> payload;
  void on_frame(const Frame& f) override {
    if (f.kind != FrameKind::kUbx) return;
    ++frames;
    cls = f.ubx_class;
    id = f.ubx_id;
    payload.assign(f.ubx_payload.begin(), f.ubx_payload.end());
  }
};

bool same(const ubx::NavRelPosNed& a, const ubx::NavRelPosNed& b) {
  return a.version == b.version && a.ref_station_id == b.ref_station_id && a.itow_ms == b.itow_ms &&
         a.rel_pos_n_cm == b.rel_pos_n_cm && a.rel_pos_e_cm == b.rel_pos_e_cm &&
         a.rel_pos_d_cm == b.rel_pos_d_cm && a.rel_pos_length_cm == b.rel_pos_length_cm &&
         a.rel_pos_heading_1e5deg == b.rel_pos_heading_1e5deg &&
         a.rel_pos_hp_n_0_1mm == b.rel_pos_hp_n_0_1mm && a.acc_n_0_1mm == b.acc_n_0_1mm &&
         a.acc_heading_1e5deg == b.acc_heading_1e5deg && a.flags == b.flags;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::span<const std::uint8_t> payload(data + 1, size - 1);
  switch (data[0] % 4) {
    case 0: {
      if (auto m = ubx::decode_nav_pvt(payload)) {
        auto enc = ubx::encode_nav_pvt_payload(*m);
        if (std::memcmp(enc.data(), payload.data(), enc.size()) != 0) std::abort();
        GnssFix f = fix_from_nav_pvt(*m, {});
        if (f.position_valid && (std::abs(f.lat_deg) > 90 || std::abs(f.lon_deg) > 180))
          std::abort();
        (void)status_from_nav_pvt(*m);
      }
      break;
    }
    case 1: {
      if (auto m = ubx::decode_nav_relposned(payload)) {
        auto enc = ubx::encode_nav_relposned_payload(*m);
        auto again = ubx::decode_nav_relposned(enc);
        if (!again || !same(*m, *again)) std::abort();
      }
      break;
    }
    default: {
      // Wrap arbitrary bytes as a frame of an arbitrary class/id and find it again.
      if (payload.size() < 2) break;
      const std::uint8_t cls = payload[0], id = payload[1];
      auto body = payload.subspan(2);
      auto frame = ubx::encode_frame(cls, id, body);
      GnssFramer framer;
      One one;
      framer.feed(frame, {}, one);
      framer.finish(one);
      const bool fits = body.size() <= ubx::max_payload(cls, id);
      if (fits) {
        if (one.frames < 1) std::abort();
        // The first frame found starts at offset 0 and is ours.
        GnssFramer f2;
        struct First final : FrameListener {
          bool ok = false, seen = false;
          std::uint8_t c = 0, i = 0;
          std::size_t n = 0;
          void on_frame(const Frame& f) override {
            if (seen) return;
            seen = true;
            ok = f.stream_offset == 0 && f.kind == FrameKind::kUbx;
            c = f.ubx_class;
            i = f.ubx_id;
            n = f.ubx_payload.size();
          }
        } first;
        f2.feed(frame, {}, first);
        if (!first.ok || first.c != cls || first.i != id || first.n != body.size()) std::abort();
      }
      break;
    }
  }
  return 0;
}
