// Real receiver captures from gpsd's regression suite (test/data/gpsd-captures): every
// NAV-PVT / GGA is found (counts from the table in its README.md), and every gpsd TPV record with
// lat/lon has a fix of ours at the same UTC time that agrees within 1e-7 deg, with the same status
// (gpsd: 1 normal, 2 DGPS, 3 RTK fixed, 4 RTK float, 7 time) where gpsd reports one.
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <string>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "test_util.hpp"

using namespace cahsor::bridge::gps;

namespace {

const std::string kDir = std::string(CAHSOR_TEST_DATA) + "/gpsd-captures/";

struct Fixes final : FixListener {
  std::vector<GnssFix> fixes;
  void on_fix(const GnssFix& f) override { fixes.push_back(f); }
};

// Strips the leading '#' comment lines exactly as the README says.
std::vector<std::uint8_t> payload(const std::string& file) {
  auto d = sensors_test::read_file(kDir + file);
  INFO("capture " << kDir + file);
  REQUIRE(!d.empty());
  std::size_t i = 0;
  while (i < d.size() && d[i] == '#') {
    while (i < d.size() && d[i] != '\n')
      ++i;
    if (i < d.size()) ++i;
  }
  return std::vector<std::uint8_t>(d.begin() + static_cast<std::ptrdiff_t>(i), d.end());
}

struct Tpv {
  std::optional<double> tod_s;  // seconds of day
  double lat = 0, lon = 0;
  std::optional<int> status, mode;
  std::optional<double> speed;
};

std::optional<double> field(const std::string& line, const std::string& key) {
  std::smatch m;
  std::regex re("\"" + key + "\":(-?[0-9.]+)");
  if (std::regex_search(line, m, re)) return std::stod(m[1].str());
  return std::nullopt;
}

std::vector<Tpv> tpvs(const std::string& file) {
  std::ifstream in(kDir + file + ".chk");
  INFO("gpsd output " << kDir + file + ".chk");
  REQUIRE(in.is_open());
  std::vector<Tpv> out;
  std::string line;
  std::regex time_re("\"time\":\"[0-9-]+T([0-9]+):([0-9]+):([0-9.]+)Z\"");
  while (std::getline(in, line)) {
    if (line.rfind("{\"class\":\"TPV\"", 0) != 0) continue;
    auto lat = field(line, "lat"), lon = field(line, "lon");
    if (!lat || !lon) continue;
    Tpv t;
    t.lat = *lat;
    t.lon = *lon;
    std::smatch m;
    if (std::regex_search(line, m, time_re)) {
      t.tod_s =
          std::stoi(m[1].str()) * 3600.0 + std::stoi(m[2].str()) * 60.0 + std::stod(m[3].str());
    }
    if (auto s = field(line, "status")) t.status = static_cast<int>(*s);
    if (auto s = field(line, "mode")) t.mode = static_cast<int>(*s);
    t.speed = field(line, "speed");
    out.push_back(t);
  }
  return out;
}

bool status_agrees(int gpsd, FixStatus s) {
  switch (gpsd) {
    case 1:
      return s == FixStatus::kAutonomous;
    case 2:
      return s == FixStatus::kDgnss;
    case 3:
      return s == FixStatus::kRtkFixed;
    case 4:
      return s == FixStatus::kRtkFloat;
    case 5:
      return s == FixStatus::kDeadReckoning;
    case 7:
      return s == FixStatus::kTimeOnly;
    default:
      return true;
  }
}

struct Expect {
  const char* file;
  std::uint64_t nav_pvt, gga, tpvs;
  bool all;  // NMEA fixes too (the mixed capture: gpsd reports both protocols)
};

}  // namespace

TEST_CASE("gpsd captures: frame counts and every TPV position, status and speed") {
  const Expect expect[] = {
      {"ublox-neo-m8p.log", 59, 0, 58, false},           {"ublox-zed-f9p-rtk.log", 10, 0, 9, false},
      {"ublox-zed-f9p-hp.log", 29, 0, 28, false},        {"ublox-neo-m8n.log", 24, 0, 22, false},
      {"ublox-lea-m8f.log", 28, 0, 22, false},           {"ublox-neo-f9v.log", 4, 0, 4, false},
      {"ublox-zed-f9t-ubx_nmea_l5.log", 9, 9, 18, true}, {"nmea-rtk.log", 0, 122, 123, false},
      {"ublox-zed-f9p-nmea.log", 0, 29, 35, false},
  };
  std::size_t total_tpvs = 0, total_status = 0;
  for (const auto& e : expect) {
    INFO(e.file);
    auto data = payload(e.file);
    REQUIRE(!data.empty());
    // Byte at a time and in one piece must agree (the parser is chunking-independent).
    for (int mode : {0, 1}) {
      Fixes out;
      GnssDecoderConfig cfg;
      cfg.prefer_ubx = !e.all;
      GnssDecoder dec(out, cfg);
      sensors_test::chunked(data, mode, 1, [&](auto s) { dec.feed(s, {}); });
      dec.finish();
      CHECK(dec.stats().nav_pvt == e.nav_pvt);
      CHECK(dec.stats().gga == e.gga);
      CHECK(dec.framer_stats().ubx_checksum_errors == 0);
      CHECK(dec.framer_stats().nmea_checksum_errors == 0);
      if (mode == 1) continue;
      auto expected = tpvs(e.file);
      CHECK(expected.size() == e.tpvs);
      std::size_t matched = 0;
      for (const auto& t : expected) {
        bool ok = false;
        for (const auto& f : out.fixes) {
          if (t.tod_s) {
            if (!f.time_valid) continue;
            const double tod = (f.hour * 60.0 + f.minute) * 60.0 + f.second;
            if (std::abs(tod - *t.tod_s) > 0.0015) continue;
          }
          if (std::abs(f.lat_deg - t.lat) > 1.0e-7 + 1e-10) continue;
          if (std::abs(f.lon_deg - t.lon) > 1.0e-7 + 1e-10) continue;
          if (t.status && !status_agrees(*t.status, f.status)) continue;
          if (t.mode && f.source == FixSource::kUbxNavPvt &&
              (f.fix_type == FixType::k2D || f.fix_type == FixType::k3D) &&
              *t.mode != static_cast<int>(f.fix_type)) {
            continue;
          }
          if (t.speed && f.speed_valid && std::abs(f.ground_speed_mps - *t.speed) > 0.0015)
            continue;
          ok = true;
          break;
        }
        if (t.status) ++total_status;
        if (!ok) {
          UNSCOPED_INFO("unmatched TPV lat " << t.lat << " lon " << t.lon);
        }
        matched += ok;
      }
      CHECK(matched == expected.size());
      total_tpvs += matched;
    }
  }
  CHECK(total_tpvs == 319);
  CHECK(total_status > 150);
}

TEST_CASE("gpsd captures: RTK float from the ZED-F9P, DGPS and RTK fixed from NMEA") {
  {
    Fixes out;
    GnssDecoder dec(out);
    dec.feed(payload("ublox-zed-f9p-rtk.log"), {});
    REQUIRE(out.fixes.size() == 10);
    for (const auto& f : out.fixes)
      CHECK(f.status == FixStatus::kRtkFloat);
  }
  {
    Fixes out;
    GnssDecoder dec(out);
    dec.feed(payload("nmea-rtk.log"), {});
    std::map<FixStatus, int> n;
    for (const auto& f : out.fixes)
      ++n[f.status];
    CHECK(n[FixStatus::kDgnss] == 104);
    CHECK(n[FixStatus::kRtkFixed] == 18);
  }
  {
    // The M8P's RELPOSNED v0 frames: parsed, flags 0x1, never a heading.
    struct Rel final : FixListener {
      int relpos = 0, heading = 0;
      void on_fix(const GnssFix& f) override { heading += f.vehicle_heading_valid; }
      void on_relposned(const ubx::NavRelPosNed& r, cahsor::MonoTime) override {
        ++relpos;
        CHECK(r.version == 0);
        CHECK(r.flags == 0x1);
      }
    } out;
    GnssDecoder dec(out);
    dec.feed(payload("ublox-neo-m8p.log"), {});
    CHECK(out.relpos == 59);
    CHECK(out.heading == 0);
  }
}
