// cahsor-imu: decode WitMotion IMU bytes into one JSON object per sample (one output period).
//   cahsor-imu decode [--accel-range-g G] [--gyro-range-dps D] [FILE|-]
//   cahsor-imu listen [--baud N] [--count N] [--seconds S] PORT
// stdout, one JSON object per line: {"type":"sample",...} (sensor frame, SI units in the field
// names), {"type":"bad_bytes","offset":N,"length":L,"error":"..."} for skipped bytes,
// {"type":"link",...} for port state changes (listen). A summary goes to stderr at the end.

#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <string>
#include <vector>

#include "cahsor/bridge/imu/imu_driver.hpp"
#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "listen.hpp"

namespace {

using namespace cahsor::bridge;
using namespace cahsor::bridge::imu;
namespace tools = cahsor::tools;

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
      if (!tools::parse_option(a, argv[++i], v) || v <= 0) return usage();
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
  tools::ListenOptions options;
  const auto parsed = tools::parse_listen_args("cahsor-imu", argc, argv, cfg.port, options);
  if (parsed == tools::ParseResult::kUsage) return usage();
  if (parsed == tools::ParseResult::kBadValue) return 2;
  JsonSamples json;
  ImuDriver driver(cfg, json);
  return tools::listen({[&](int timeout_ms) { return driver.poll(timeout_ms); }, &driver.link(),
                        [&] { return json.samples; }, "samples"},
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
