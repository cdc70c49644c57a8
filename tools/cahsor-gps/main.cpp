// cahsor-gps: decode u-blox UBX + NMEA receiver bytes into one JSON object per fix.
//   cahsor-gps decode [--gpsd-log] [--all] [FILE|-]   raw bytes from a file or stdin
//   cahsor-gps listen [--baud N] [--count N] [--seconds S] PORT
// Output (stdout, one JSON object per line): {"type":"fix",...}, {"type":"relposned",...},
// {"type":"bad_bytes","offset":N,"length":L,"error":"..."} for skipped bytes (offsets count from
// the first byte read, after the --gpsd-log header), {"type":"link",...} for port state changes
// (listen). A summary object goes to stderr at the end.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/gps/gps_driver.hpp"
#include "cahsor/bridge/gps/local_frame.hpp"
#include "listen.hpp"

namespace {

using namespace cahsor::bridge;
using namespace cahsor::bridge::gps;
namespace tools = cahsor::tools;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string num(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

class JsonOut final : public FixListener {
 public:
  std::uint64_t frame_offset = 0;  // offset of the frame being decoded
  std::uint64_t fixes = 0, bad_runs = 0, bad_bytes = 0, decode_errors = 0;
  LocalFrameTracker local;

  void on_fix(const GnssFix& f) override {
    ++fixes;
    std::string s = "{\"type\":\"fix\",\"offset\":" + std::to_string(frame_offset);
    s += std::string(",\"source\":\"") +
         (f.source == FixSource::kUbxNavPvt ? "ubx_nav_pvt" : "nmea") + "\"";
    if (f.date_valid || f.time_valid) {
      // Rounded to the millisecond (NAV-PVT's nano can make sec + nano = 24.9999996 s).
      long long tod_ms = std::llround(((f.hour * 60.0 + f.minute) * 60.0 + f.second) * 1000.0);
      tod_ms = std::clamp<long long>(tod_ms, 0, 86399999);
      char t[64];
      std::snprintf(t, sizeof t, "%04d-%02d-%02dT%02lld:%02lld:%02lld.%03lldZ", f.year, f.month,
                    f.day, tod_ms / 3600000, (tod_ms / 60000) % 60, (tod_ms / 1000) % 60,
                    tod_ms % 1000);
      s += std::string(",\"utc\":\"") + t + "\"";
      s += std::string(",\"date_valid\":") + (f.date_valid ? "true" : "false");
    }
    if (f.itow_valid) s += ",\"itow_ms\":" + std::to_string(f.itow_ms);
    s += std::string(",\"fix_type\":\"") + to_string(f.fix_type) + "\"";
    s += std::string(",\"status\":\"") + to_string(f.status) + "\"";
    s += std::string(",\"position_valid\":") + (f.position_valid ? "true" : "false");
    s += ",\"lat_deg\":" + num(f.lat_deg, 9) + ",\"lon_deg\":" + num(f.lon_deg, 9);
    if (f.height_valid) {
      s += ",\"height_ellipsoid_m\":" + num(f.height_ellipsoid_m, 3) +
           ",\"height_msl_m\":" + num(f.height_msl_m, 3);
    }
    if (f.h_acc_valid) s += ",\"h_acc_m\":" + num(f.h_acc_m, 3);
    if (f.v_acc_valid) s += ",\"v_acc_m\":" + num(f.v_acc_m, 3);
    s += ",\"num_sv\":" + std::to_string(f.num_sv);
    if (f.pdop > 0) s += ",\"pdop\":" + num(f.pdop, 2);
    if (f.hdop > 0) s += ",\"hdop\":" + num(f.hdop, 2);
    if (f.correction_age_s >= 0) s += ",\"correction_age_s\":" + num(f.correction_age_s, 1);
    if (f.speed_valid) s += ",\"ground_speed_mps\":" + num(f.ground_speed_mps, 3);
    if (f.velocity_valid) {
      s += ",\"vel_ned_mps\":[" + num(f.vel_ned_mps[0], 3) + "," + num(f.vel_ned_mps[1], 3) + "," +
           num(f.vel_ned_mps[2], 3) + "]";
    }
    if (f.motion_heading_valid) {
      s += ",\"motion_heading_deg\":" + num(f.motion_heading_rad * kRadToDeg, 5);
    }
    if (f.vehicle_heading_valid) {
      s += ",\"vehicle_heading_deg\":" + num(f.vehicle_heading_rad * kRadToDeg, 5);
    }
    LocalFix lf;
    if (local.convert(f, lf)) {
      s += ",\"enu_m\":[" + num(lf.enu_m[0], 3) + "," + num(lf.enu_m[1], 3) + "," +
           num(lf.enu_m[2], 3) + "]";
    }
    s += "}\n";
    std::fputs(s.c_str(), stdout);
  }
  void on_relposned(const ubx::NavRelPosNed& r, cahsor::MonoTime) override {
    std::string s = "{\"type\":\"relposned\",\"offset\":" + std::to_string(frame_offset);
    s += ",\"version\":" + std::to_string(r.version) + ",\"itow_ms\":" + std::to_string(r.itow_ms);
    s += ",\"rel_pos_ned_m\":[" + num(r.rel_pos_n_m(), 4) + "," + num(r.rel_pos_e_m(), 4) + "," +
         num(r.rel_pos_d_m(), 4) + "]";
    s += ",\"rel_pos_heading_deg\":" + num(r.rel_pos_heading_1e5deg * 1e-5, 5);
    s += std::string(",\"rel_pos_valid\":") + (r.rel_pos_valid() ? "true" : "false");
    s += std::string(",\"heading_valid\":") + (r.rel_pos_heading_valid() ? "true" : "false");
    s +=
        ",\"carr_soln\":" + std::to_string(r.carr_soln()) + ",\"flags\":" + std::to_string(r.flags);
    s += "}\n";
    std::fputs(s.c_str(), stdout);
  }
  void on_frame_skip(const FrameSkip& k) override {
    ++bad_runs;
    bad_bytes += k.length;
    std::printf("{\"type\":\"bad_bytes\",\"offset\":%llu,\"length\":%zu,\"error\":\"%s\"}\n",
                static_cast<unsigned long long>(k.stream_offset), k.length, to_string(k.error));
  }
  void on_decode_error(const Frame& f, const char* what) override {
    ++decode_errors;
    std::printf("{\"type\":\"decode_error\",\"offset\":%llu,\"length\":%zu,\"error\":\"%s\"}\n",
                static_cast<unsigned long long>(f.stream_offset), f.bytes.size(), what);
  }
};

// Records each frame's offset, then hands it to the decoder.
class Tap final : public FrameListener {
 public:
  Tap(JsonOut& out, GnssDecoder& dec) : out_(&out), dec_(&dec) {}
  void on_frame(const Frame& f) override {
    out_->frame_offset = f.stream_offset;
    dec_->on_frame(f);
  }
  void on_skip(const FrameSkip& s) override { dec_->on_skip(s); }

 private:
  JsonOut* out_;
  GnssDecoder* dec_;
};

void summary(const GnssDecoder& d, const GnssFramer& fr, const JsonOut& o) {
  const auto& s = d.stats();
  const auto& f = fr.stats();
  std::fprintf(stderr,
               "{\"type\":\"summary\",\"bytes\":%llu,\"fixes\":%llu,\"nav_pvt\":%llu,"
               "\"nav_relposned\":%llu,\"gga\":%llu,\"rmc\":%llu,\"vtg\":%llu,\"gst\":%llu,"
               "\"ubx_frames\":%llu,\"nmea_frames\":%llu,\"rtcm_frames\":%llu,"
               "\"bad_bytes\":%llu,\"ubx_checksum_errors\":%llu,\"ubx_oversize\":%llu,"
               "\"nmea_checksum_errors\":%llu,\"nmea_malformed\":%llu,\"rtcm_crc_errors\":%llu,"
               "\"decode_errors\":%llu}\n",
               (unsigned long long)f.bytes, (unsigned long long)o.fixes,
               (unsigned long long)s.nav_pvt, (unsigned long long)s.nav_relposned,
               (unsigned long long)s.gga, (unsigned long long)s.rmc, (unsigned long long)s.vtg,
               (unsigned long long)s.gst, (unsigned long long)f.ubx_frames,
               (unsigned long long)f.nmea_frames, (unsigned long long)f.rtcm_frames,
               (unsigned long long)f.skipped_bytes, (unsigned long long)f.ubx_checksum_errors,
               (unsigned long long)f.ubx_oversize, (unsigned long long)f.nmea_checksum_errors,
               (unsigned long long)f.nmea_malformed, (unsigned long long)f.rtcm_crc_errors,
               (unsigned long long)s.decode_errors);
}

// gpsd regression logs start with '#' comment lines (test/data/gpsd-captures/README.md): strip
// exactly the leading run of lines whose first byte is '#'.
std::size_t gpsd_header_length(const std::vector<std::uint8_t>& d) {
  std::size_t i = 0;
  while (i < d.size() && d[i] == '#') {
    while (i < d.size() && d[i] != '\n') {
      ++i;
    }
    if (i < d.size()) ++i;
  }
  return i;
}

int usage() {
  std::fprintf(stderr,
               "usage: cahsor-gps decode [--gpsd-log] [--all] [FILE|-]\n"
               "       cahsor-gps listen [--baud N] [--count N] [--seconds S] [--all] PORT\n"
               "  --gpsd-log  strip the leading '#' comment lines of a gpsd regression log\n"
               "  --all       also emit NMEA fixes when UBX NAV-PVT is present\n");
  return 2;
}

int decode(int argc, char** argv) {
  bool gpsd_log = false, all = false;
  std::string path = "-";
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--gpsd-log") {
      gpsd_log = true;
    } else if (a == "--all") {
      all = true;
    } else if (a.size() > 1 && a[0] == '-') {
      return usage();
    } else {
      path = a;
    }
  }
  std::vector<std::uint8_t> data;
  if (path == "-") {
    data.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
  } else {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "cahsor-gps: cannot open %s: %s\n", path.c_str(),
                   cahsor::bridge::serial::errno_text(errno).c_str());
      return 1;
    }
    data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::size_t start = gpsd_log ? gpsd_header_length(data) : 0;
  JsonOut out;
  GnssDecoderConfig cfg;
  cfg.prefer_ubx = !all;
  GnssDecoder dec(out, cfg);
  GnssFramer framer;
  Tap tap(out, dec);
  framer.feed(std::span<const std::uint8_t>(data.data() + start, data.size() - start), {}, tap);
  framer.finish(tap);
  summary(dec, framer, out);
  return 0;
}

int listen(int argc, char** argv) {
  GpsConfig cfg;
  tools::ListenOptions options;
  const auto parsed = tools::parse_listen_args("cahsor-gps", argc, argv, cfg.port, options,
                                               [&](std::string_view a) {
                                                 if (a != "--all") return false;
                                                 cfg.decoder.prefer_ubx = false;
                                                 return true;
                                               });
  if (parsed == tools::ParseResult::kUsage) return usage();
  if (parsed == tools::ParseResult::kBadValue) return 2;
  JsonOut out;
  GpsDriver driver(cfg, out);
  return tools::listen({[&](int timeout_ms) { return driver.poll(timeout_ms); }, &driver.link(),
                        [&] { return out.fixes; }, "fixes"},
                       cfg.port.path, options);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  std::string cmd = argv[1];
  if (cmd == "decode") return decode(argc - 2, argv + 2);
  if (cmd == "listen") return listen(argc - 2, argv + 2);
  return usage();
}
