// cahsor-imu: decode WitMotion IMU bytes into one JSON object per sample (one output period).
//   cahsor-imu decode [--accel-range-g G] [--gyro-range-dps D] [FILE|-]
//   cahsor-imu listen [--baud N] [--count N] [--seconds S] PORT
// stdout, one JSON object per line: {"type":"sample",...} (sensor frame, SI units in the field
// names), {"type":"bad_bytes","offset":N,"length":L,"error":"..."} for skipped bytes,
// {"type":"link",...} for port state changes (listen). A summary goes to stderr at the end.

#include <charconv>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/bridge/imu/imu_driver.hpp"
#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"

namespace {

using namespace cahsor::bridge;
using namespace cahsor::bridge::imu;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

std::string num(double v, int d) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", d, v);
  return b;
}

class JsonSamples final : public SampleListener {
 public:
  std::uint64_t samples = 0;
  std::uint64_t offset = 0;  // stream offset of the period's first packet
  void on_sample(const ImuSample& s) override {
    ++samples;
    std::string o = "{\"type\":\"sample\",\"offset\":" + std::to_string(offset) +
                    ",\"seq\":" + std::to_string(s.seq);
    if (s.present & field::kAccel) {
      o += ",\"accel_mps2\":[" + num(s.accel_mps2[0], 5) + "," + num(s.accel_mps2[1], 5) + "," +
           num(s.accel_mps2[2], 5) + "]";
    }
    if (s.present & field::kGyro) {
      o += ",\"gyro_rads\":[" + num(s.gyro_rads[0], 6) + "," + num(s.gyro_rads[1], 6) + "," +
           num(s.gyro_rads[2], 6) + "]";
    }
    if (s.present & (field::kAttitude | field::kQuaternion)) {
      o += ",\"roll_rad\":" + num(s.roll_rad, 6) + ",\"pitch_rad\":" + num(s.pitch_rad, 6) +
           ",\"yaw_rad\":" + num(s.yaw_rad, 6);
      o += ",\"quat_wxyz\":[" + num(s.quat_wxyz[0], 6) + "," + num(s.quat_wxyz[1], 6) + "," +
           num(s.quat_wxyz[2], 6) + "," + num(s.quat_wxyz[3], 6) + "]";
    }
    if (s.present & field::kMag) {
      o += ",\"mag_raw\":[" + std::to_string(s.mag_raw[0]) + "," + std::to_string(s.mag_raw[1]) +
           "," + std::to_string(s.mag_raw[2]) + "]";
    }
    if (s.present & field::kTemperature) o += ",\"temperature_c\":" + num(s.temperature_c, 2);
    if (s.present & field::kDeviceTime) {
      char t[64];
      const auto& d = s.device_time;
      std::snprintf(t, sizeof t, "%04d-%02d-%02dT%02d:%02d:%02d.%03d", d.year, d.month, d.day,
                    d.hour, d.minute, d.second, d.millisecond);
      o += std::string(",\"device_time\":\"") + t + "\"";
    }
    o += "}\n";
    std::fputs(o.c_str(), stdout);
  }
};

// Tracks packet offsets and prints skipped bytes, then hands packets to the assembler.
class Tap final : public witmotion::PacketListener {
 public:
  Tap(ImuAssembler& a, JsonSamples& j) : asm_(&a), json_(&j) {}
  std::uint64_t bad_bytes = 0;
  void on_packet(const witmotion::Packet& p) override {
    if (fresh_) period_start_ = p.stream_offset;
    json_->offset = period_start_;
    const std::uint64_t before = json_->samples;
    asm_->on_packet(p);
    if (json_->samples == before) {
      fresh_ = false;
    } else if (p.type == asm_->last_type()) {
      fresh_ = true;  // p closed the period
    } else {
      period_start_ = p.stream_offset;  // p repeated a type: it opens the next period
      fresh_ = false;
    }
  }
  void on_skip(const witmotion::Skip& s) override {
    bad_bytes += s.length;
    asm_->on_skip(s);
    std::printf("{\"type\":\"bad_bytes\",\"offset\":%llu,\"length\":%zu,\"error\":\"%s\"}\n",
                static_cast<unsigned long long>(s.stream_offset), s.length, to_string(s.reason));
  }

 private:
  ImuAssembler* asm_;
  JsonSamples* json_;
  bool fresh_ = true;
  std::uint64_t period_start_ = 0;
};

// Strict number parsing for options: the whole argument must be a number.
template <typename T>
bool parse_option(const std::string& name, const char* text, T& out) {
  const std::string_view s(text);
  auto r = std::from_chars(s.data(), s.data() + s.size(), out);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size()) {
    std::fprintf(stderr, "invalid value '%s' for %s\n", text, name.c_str());
    return false;
  }
  return true;
}

int usage() {
  std::fprintf(stderr,
               "usage: cahsor-imu decode [--accel-range-g G] [--gyro-range-dps D] [FILE|-]\n"
               "       cahsor-imu listen [--baud N] [--count N] [--seconds S] PORT\n");
  return 2;
}

int decode(int argc, char** argv) {
  AssemblerConfig cfg;
  std::string path = "-";
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    if ((a == "--accel-range-g" || a == "--gyro-range-dps") && i + 1 < argc) {
      double v = 0;
      if (!parse_option(a, argv[++i], v) || v <= 0) return usage();
      (a == "--accel-range-g" ? cfg.scale.accel_range_g : cfg.scale.gyro_range_dps) = v;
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
      std::fprintf(stderr, "cahsor-imu: cannot open %s: %s\n", path.c_str(),
                   cahsor::bridge::serial::errno_text(errno).c_str());
      return 1;
    }
    data.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  JsonSamples json;
  ImuAssembler assembler(json, cfg);
  Tap tap(assembler, json);
  witmotion::WitMotionParser parser;
  parser.feed(data, {}, tap);
  parser.finish(tap);
  assembler.flush();
  const auto& st = parser.stats();
  std::fprintf(stderr,
               "{\"type\":\"summary\",\"bytes\":%llu,\"packets\":%llu,\"samples\":%llu,"
               "\"bad_bytes\":%llu,\"checksum_errors\":%llu,\"bad_types\":%llu,"
               "\"sync_losses\":%llu}\n",
               (unsigned long long)st.bytes, (unsigned long long)st.packets,
               (unsigned long long)json.samples, (unsigned long long)st.skipped_bytes,
               (unsigned long long)st.checksum_errors, (unsigned long long)st.bad_types,
               (unsigned long long)st.sync_losses);
  return 0;
}

int listen(int argc, char** argv) {
  ImuConfig cfg;
  long count = -1;
  double seconds = -1;
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--baud" || a == "--count" || a == "--seconds") {
      const char* v = next();
      if (!v) return usage();
      const bool ok = a == "--baud"    ? parse_option(a, v, cfg.port.baud)
                      : a == "--count" ? parse_option(a, v, count)
                                       : parse_option(a, v, seconds);
      if (!ok) return 2;
    } else if (!a.empty() && a[0] == '-') {
      return usage();
    } else {
      cfg.port.path = a;
    }
  }
  if (cfg.port.path.empty()) return usage();
  unsigned speed = 0;
  if (!serial::baud_to_speed(cfg.port.baud, speed)) {
    std::fprintf(stderr, "cahsor-imu: unsupported baud rate %d\n", cfg.port.baud);
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  JsonSamples json;
  ImuDriver driver(cfg, json);
  serial::LinkState last = serial::LinkState::kClosed;
  const auto t0 = std::chrono::steady_clock::now();
  while (!g_stop) {
    serial::LinkState st = driver.poll(100);
    if (st != last) {
      std::printf("{\"type\":\"link\",\"state\":\"%s\",\"port\":\"%s\",\"error\":\"%s\"}\n",
                  serial::to_string(st), cfg.port.path.c_str(),
                  st == serial::LinkState::kOpen ? "" : driver.link().last_error().c_str());
      last = st;
    }
    std::fflush(stdout);
    if (count >= 0 && static_cast<long>(json.samples) >= count) break;
    if (seconds >= 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >= seconds) {
      break;
    }
  }
  const auto& c = driver.link().counters();
  std::fprintf(stderr,
               "{\"type\":\"link_summary\",\"bytes_rx\":%llu,\"packets\":%llu,"
               "\"packet_errors\":%llu,\"hangups\":%llu,\"opens\":%llu,\"samples\":%llu}\n",
               (unsigned long long)c.bytes_rx, (unsigned long long)c.packets,
               (unsigned long long)c.packet_errors, (unsigned long long)c.hangups,
               (unsigned long long)c.opens, (unsigned long long)json.samples);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  std::string cmd = argv[1];
  if (cmd == "decode") return decode(argc - 2, argv + 2);
  if (cmd == "listen") return listen(argc - 2, argv + 2);
  return usage();
}
