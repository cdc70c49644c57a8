// Frames -> GnssFix: fix type and status mapping (RTK float/fixed), NMEA epoch merging, motion
// heading vs vehicle heading (headVeh, moving-base RELPOSNED), local ENU and vehicle velocity.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/gps/local_frame.hpp"
#include "test_util.hpp"

using namespace cahsor;
using namespace cahsor::bridge::gps;
using sensors_test::bytes;
using sensors_test::hex;

namespace {

struct Fixes final : FixListener {
  std::vector<GnssFix> fixes;
  std::vector<ubx::NavRelPosNed> relpos;
  std::size_t decode_errors = 0;
  void on_fix(const GnssFix& f) override { fixes.push_back(f); }
  void on_relposned(const ubx::NavRelPosNed& r, MonoTime) override { relpos.push_back(r); }
  void on_decode_error(const Frame&, const char*) override { ++decode_errors; }
};

constexpr double kDeg = std::numbers::pi / 180.0;

ubx::NavPvt reference_pvt() {
  auto frame = hex(
      "B5 62 01 07 5C 00 90 94 DC 1C E8 07 05 0A 0E 1E 00 07 19 00 00 00 40 2B FE FF 03 83 E0 18 "
      "B0 D3 EB D1 E0 FC 24 17 28 68 01 00 74 E9 01 00 0E 00 00 00 0A 00 00 00 F4 03 00 00 09 FE "
      "FF FF 15 00 00 00 6A 04 00 00 90 FD FC 01 1E 00 00 00 55 F8 06 00 65 00 02 00 00 00 00 00 "
      "00 00 00 00 00 00 00 00 EE D6");
  return *ubx::decode_nav_pvt(std::span<const std::uint8_t>(frame.data() + 6, 92));
}

}  // namespace

TEST_CASE("gnss: the constructed NAV-PVT becomes an RTK-fixed fix in SI units") {
  Fixes out;
  GnssDecoder dec(out);
  const MonoTime t{std::chrono::seconds(5)};
  dec.feed(ubx::encode_nav_pvt(reference_pvt()), t);
  REQUIRE(out.fixes.size() == 1);
  const auto& f = out.fixes[0];
  CHECK(f.rx_time == t);
  CHECK(f.source == FixSource::kUbxNavPvt);
  CHECK(f.fix_type == FixType::k3D);
  CHECK(f.status == FixStatus::kRtkFixed);
  CHECK(f.position_valid);
  CHECK(f.itow_ms == 484218000u);
  CHECK(f.date_valid);
  CHECK(f.time_valid);
  CHECK(f.year == 2024);
  CHECK(f.hour == 14);
  CHECK(f.lat_deg == Approx(38.83).epsilon(1e-12));
  CHECK(f.lon_deg == Approx(-77.3074).epsilon(1e-12));
  CHECK(f.height_ellipsoid_m == Approx(92.2));
  CHECK(f.height_msl_m == Approx(125.3));
  CHECK(f.h_acc_m == Approx(0.014));
  CHECK(f.v_acc_m == Approx(0.010));
  CHECK(f.vel_ned_mps[0] == Approx(1.012));
  CHECK(f.vel_ned_mps[1] == Approx(-0.503));
  CHECK(f.vel_ned_mps[2] == Approx(0.021));
  CHECK(f.ground_speed_mps == Approx(1.130));
  CHECK(f.speed_acc_mps == Approx(0.030));
  CHECK(f.motion_heading_valid);
  CHECK(f.motion_heading_rad == Approx(333.572 * kDeg));
  CHECK(f.motion_heading_acc_rad == Approx(4.56789 * kDeg));
  CHECK_FALSE(f.vehicle_heading_valid);  // headVehValid is not set: no vehicle heading
  CHECK(f.pdop == Approx(1.01));
  CHECK(f.num_sv == 24);
  CHECK(f.correction_age_s == Approx(1.0));
}

TEST_CASE("gnss: NAV-PVT fix classification") {
  auto m = reference_pvt();
  auto st = [&](std::uint8_t fix_type, std::uint8_t flags, std::uint8_t flags3 = 0) {
    m.fix_type = fix_type;
    m.flags = flags;
    m.flags3 = flags3;
    return status_from_nav_pvt(m);
  };
  CHECK(st(3, 0x01) == FixStatus::kAutonomous);
  CHECK(st(3, 0x03) == FixStatus::kDgnss);
  CHECK(st(3, 0x43) == FixStatus::kRtkFloat);
  CHECK(st(3, 0x83) == FixStatus::kRtkFixed);
  CHECK(st(2, 0x01) == FixStatus::kAutonomous);
  CHECK(st(4, 0x83) == FixStatus::kRtkFixed);
  CHECK(st(3, 0x00) == FixStatus::kInvalid);        // gnssFixOK clear
  CHECK(st(3, 0x83, 0x01) == FixStatus::kInvalid);  // invalidLlh
  CHECK(st(0, 0x01) == FixStatus::kInvalid);
  CHECK(st(1, 0x01) == FixStatus::kDeadReckoning);
  CHECK(st(5, 0x01) == FixStatus::kTimeOnly);
  m.fix_type = 3;
  m.flags = 0x00;
  CHECK_FALSE(fix_from_nav_pvt(m, {}).position_valid);
  m.flags = 0x01;
  m.flags3 = 0x01;
  CHECK_FALSE(fix_from_nav_pvt(m, {}).position_valid);
  // GGA quality and RMC/VTG mode letters.
  CHECK(status_from_gga_quality(4) == FixStatus::kRtkFixed);
  CHECK(status_from_gga_quality(5) == FixStatus::kRtkFloat);
  CHECK(status_from_gga_quality(2) == FixStatus::kDgnss);
  CHECK(status_from_gga_quality(0) == FixStatus::kInvalid);
  CHECK(status_from_pos_mode('R') == FixStatus::kRtkFixed);
  CHECK(status_from_pos_mode('F') == FixStatus::kRtkFloat);
  CHECK(status_from_pos_mode('N') == FixStatus::kInvalid);
}

TEST_CASE("gnss: vehicle heading is never taken from the motion heading") {
  auto m = reference_pvt();
  m.head_veh_1e5deg = 9000000;  // 90 deg
  Fixes out;
  GnssDecoder dec(out);
  dec.feed(ubx::encode_nav_pvt(m), {});  // headVehValid clear: ignored
  m.flags |= 0x20;
  dec.feed(ubx::encode_nav_pvt(m), {});
  REQUIRE(out.fixes.size() == 2);
  CHECK_FALSE(out.fixes[0].vehicle_heading_valid);
  CHECK(out.fixes[1].vehicle_heading_valid);
  CHECK(out.fixes[1].vehicle_heading_rad == Approx(90 * kDeg));
  CHECK(out.fixes[1].motion_heading_rad == Approx(333.572 * kDeg));
}

TEST_CASE("gnss: moving-base RELPOSNED supplies the vehicle heading of the same epoch") {
  ubx::NavRelPosNed r;
  r.version = 1;
  r.itow_ms = 484218000;
  r.rel_pos_heading_1e5deg = 4500000;  // 45 deg
  r.acc_heading_1e5deg = 50000;
  r.flags = 0x1 | 0x2 | 0x4 | (2u << 3) | 0x20 | 0x100;
  GnssDecoderConfig cfg;
  cfg.relpos.baseline_yaw_offset_rad = 5 * kDeg;  // antennas mounted 5 deg off the axis
  Fixes out;
  GnssDecoder dec(out, cfg);
  dec.feed(ubx::encode_nav_relposned(r), {});
  dec.feed(ubx::encode_nav_pvt(reference_pvt()), {});
  REQUIRE(out.fixes.size() == 1);
  REQUIRE(out.relpos.size() == 1);
  CHECK(out.fixes[0].vehicle_heading_valid);
  CHECK(out.fixes[0].vehicle_heading_rad == Approx(40 * kDeg));
  CHECK(out.fixes[0].vehicle_heading_acc_rad == Approx(0.5 * kDeg));
  CHECK(out.fixes[0].motion_heading_rad == Approx(333.572 * kDeg));
  // A float baseline (or an old one) is not used by default.
  r.flags = 0x1 | 0x2 | 0x4 | (1u << 3) | 0x100;
  r.itow_ms += 1000;
  auto pvt = reference_pvt();
  pvt.itow_ms += 1000;
  Fixes out2;
  GnssDecoder dec2(out2);
  dec2.feed(ubx::encode_nav_relposned(r), {});
  dec2.feed(ubx::encode_nav_pvt(pvt), {});
  REQUIRE(out2.fixes.size() == 1);
  CHECK_FALSE(out2.fixes[0].vehicle_heading_valid);
  r.flags = 0x1 | 0x2 | 0x4 | (2u << 3) | 0x100;
  r.itow_ms -= 1000;  // one second older than the PVT
  Fixes out3;
  GnssDecoder dec3(out3);
  dec3.feed(ubx::encode_nav_relposned(r), {});
  dec3.feed(ubx::encode_nav_pvt(pvt), {});
  CHECK_FALSE(out3.fixes[0].vehicle_heading_valid);
}

TEST_CASE("gnss: NMEA epoch RMC, VTG, GGA, GST merges into one RTK fix per GGA") {
  std::string epoch =
      "$GNRMC,143000.00,A,3849.80000,N,07718.44400,W,2.197,333.57,100524,,,R,V*00\r\n"
      "$GNVTG,333.57,T,,M,2.197,N,4.068,K,R*36\r\n"
      "$GNGGA,143000.00,3849.80000,N,07718.44400,W,4,12,0.58,125.3,M,-33.1,M,1.0,0000*58\r\n"
      "$GNGST,143000.00,11,0.010,0.007,47.3,0.008,0.009,0.015*52\r\n"
      "$GNGGA,143000.20,3849.80012,N,07718.44391,W,5,11,0.71,125.4,M,-33.1,M,2.0,0000*5B\r\n";
  Fixes out;
  GnssDecoder dec(out);
  for (int mode = 0; mode < 3; ++mode) {
    out.fixes.clear();
    GnssDecoder d(out);
    auto data = bytes(epoch);
    sensors_test::chunked(
        data, mode, 3, [&](auto s) { d.feed(s, {}); }, 7);
    // RMC comes before any GGA and so produces a fix of its own; then one per GGA.
    REQUIRE(out.fixes.size() == 3);
  }
  const auto& rmc_fix = out.fixes[0];
  CHECK(rmc_fix.status == FixStatus::kRtkFixed);  // from posMode R
  const auto& f = out.fixes[1];
  CHECK(f.source == FixSource::kNmea);
  CHECK(f.status == FixStatus::kRtkFixed);
  CHECK(f.fix_type == FixType::k3D);
  CHECK(f.position_valid);
  CHECK(f.lat_deg == Approx(38.83).epsilon(1e-12));
  CHECK(f.height_msl_m == Approx(125.3));
  CHECK(f.height_ellipsoid_m == Approx(125.3 - 33.1));
  CHECK(f.date_valid);
  CHECK(f.year == 2024);
  CHECK(f.day == 10);
  CHECK(f.speed_valid);
  CHECK(f.ground_speed_mps == Approx(2.197 * 1852.0 / 3600.0));
  CHECK(f.motion_heading_rad == Approx(333.57 * kDeg));
  CHECK(f.vel_ned_mps[0] == Approx(1.13 * std::cos(333.57 * kDeg)).margin(1e-3));
  CHECK(f.correction_age_s == Approx(1.0));
  CHECK(f.num_sv == 12);
  CHECK(f.hdop == Approx(0.58));
  CHECK_FALSE(f.h_acc_valid);  // the GST of this epoch comes after its GGA
  const auto& g = out.fixes[2];
  CHECK(g.status == FixStatus::kRtkFloat);
  CHECK(g.h_acc_valid);  // GST 0.2 s older
  CHECK(g.h_acc_m == Approx(std::hypot(0.008, 0.009)));
  CHECK(g.v_acc_m == Approx(0.015));
  CHECK_FALSE(g.speed_valid);  // the RMC has another time and the VTG was consumed
}

TEST_CASE("Defect 12: a dead-reckoning GGA (quality 6) is not a valid GNSS position") {
  auto sentence = [](const std::string& body) {
    char cs[4];
    std::snprintf(cs, sizeof cs, "%02X", unsigned{nmea::checksum(body)});
    return "$" + body + "*" + cs + "\r\n";
  };
  Fixes out;
  GnssDecoder d(out);
  const auto dr =
      bytes(sentence("GNGGA,143000.00,3849.80000,N,07718.44400,W,6,12,0.58,125.3,M,-33.1,M,,"));
  d.feed(dr, {});
  REQUIRE(out.fixes.size() == 1);
  CHECK(out.fixes[0].status == FixStatus::kDeadReckoning);
  CHECK(out.fixes[0].fix_type == FixType::kDeadReckoning);
  CHECK_FALSE(out.fixes[0].position_valid);
  const auto gnss =
      bytes(sentence("GNGGA,143000.20,3849.80000,N,07718.44400,W,1,12,0.58,125.3,M,-33.1,M,,"));
  d.feed(gnss, {});
  REQUIRE(out.fixes.size() == 2);
  CHECK(out.fixes[1].position_valid);
}

TEST_CASE("gnss: NMEA is ignored while NAV-PVT is present unless asked for") {
  std::vector<std::uint8_t> s = ubx::encode_nav_pvt(reference_pvt());
  auto gga = bytes(
      "$GNGGA,143000.00,3849.80000,N,07718.44400,W,4,12,0.58,125.3,M,-33.1,M,1.0,0000*58\r\n");
  s.insert(s.end(), gga.begin(), gga.end());
  Fixes a;
  GnssDecoder d1(a);
  d1.feed(s, {});
  CHECK(a.fixes.size() == 1);
  Fixes b;
  GnssDecoderConfig cfg;
  cfg.prefer_ubx = false;
  GnssDecoder d2(b, cfg);
  d2.feed(s, {});
  CHECK(b.fixes.size() == 2);
  CHECK(d2.stats().gga == 1);
}

TEST_CASE("gnss: a checksummed NAV-PVT with a wrong length is a decode error, not a fix") {
  std::vector<std::uint8_t> payload(84, 0);
  Fixes out;
  GnssDecoder dec(out);
  dec.feed(ubx::encode_frame(0x01, 0x07, payload), {});
  CHECK(out.fixes.empty());
  CHECK(out.decode_errors == 1);
  CHECK(dec.stats().decode_errors == 1);
}

TEST_CASE("local frame: WGS-84 round trips and known distances") {
  const Geodetic o{38.83, -77.3074, 92.2};
  LocalEnuFrame frame(o);
  auto z = frame.to_enu(o);
  CHECK(std::abs(z[0]) < 1e-6);
  CHECK(std::abs(z[1]) < 1e-6);
  CHECK(std::abs(z[2]) < 1e-6);
  // 0.001 deg of latitude = meridian radius M * dlat; M = a(1-e2)/(1-e2 sin^2)^1.5.
  const double e2 = kWgs84F * (2 - kWgs84F);
  const double s = std::sin(38.8305 * kDeg);
  const double m_radius = kWgs84A * (1 - e2) / std::pow(1 - e2 * s * s, 1.5);
  auto n = frame.to_enu({38.831, -77.3074, 92.2});
  CHECK(n[1] == Approx((m_radius + 92.2) * 0.001 * kDeg).margin(1e-4));
  CHECK(std::abs(n[0]) < 1e-6);
  CHECK(n[2] == Approx(-n[1] * n[1] / (2 * 6378137.0)).margin(2e-3));  // earth curvature drop
  // East: prime-vertical radius N cos(lat) per radian of longitude.
  const double so = std::sin(38.83 * kDeg);
  const double n_radius = kWgs84A / std::sqrt(1 - e2 * so * so);
  auto e = frame.to_enu({38.83, -77.3064, 92.2});
  CHECK(e[0] == Approx((n_radius + 92.2) * std::cos(38.83 * kDeg) * 0.001 * kDeg).margin(1e-4));
  // Round trips over a few km in every direction and height.
  for (double de : {-3000.0, -10.0, 0.0, 250.5, 4000.0}) {
    for (double dn : {-4000.0, 0.0, 1234.5}) {
      for (double du : {-50.0, 0.0, 300.0}) {
        auto g = frame.to_geodetic({de, dn, du});
        auto back = frame.to_enu(g);
        CHECK(back[0] == Approx(de).margin(1e-6));
        CHECK(back[1] == Approx(dn).margin(1e-6));
        CHECK(back[2] == Approx(du).margin(1e-6));
      }
    }
  }
  // ECEF <-> geodetic near the poles and the antimeridian.
  for (Geodetic g : {Geodetic{89.9999, 10, 5}, Geodetic{-89.99, -179.99, 1000}, Geodetic{0, 180, 0},
                     Geodetic{-45.877525, 170.5001, 29.3}}) {
    auto b = ecef_to_geodetic(geodetic_to_ecef(g));
    CHECK(b.lat_deg == Approx(g.lat_deg).margin(1e-10));
    CHECK(std::remainder(b.lon_deg - g.lon_deg, 360.0) == Approx(0).margin(1e-10));
    CHECK(b.height_m == Approx(g.height_m).margin(1e-5));
  }
}

TEST_CASE("local frame: heading conventions and velocity in the vehicle frame") {
  CHECK(yaw_enu_from_heading_ned(0.0) == Approx(std::numbers::pi / 2));                // north
  CHECK(yaw_enu_from_heading_ned(std::numbers::pi / 2) == Approx(0.0).margin(1e-12));  // east
  CHECK(yaw_enu_from_heading_ned(std::numbers::pi) == Approx(-std::numbers::pi / 2));
  CHECK(heading_ned_from_yaw_enu(0.0) == Approx(std::numbers::pi / 2));
  CHECK(heading_ned_from_yaw_enu(std::numbers::pi / 2) == Approx(0.0).margin(1e-12));
  CHECK(wrap_pi(3 * std::numbers::pi) == Approx(std::numbers::pi));
  CHECK(wrap_pi(-std::numbers::pi) == Approx(std::numbers::pi));
  // Driving north-east at 2 m/s, vehicle pointing north-east: all forward.
  const double v = 2.0 / std::sqrt(2.0);
  auto enu = enu_from_ned({v, v, 0.1});
  CHECK(enu[2] == Approx(-0.1));
  auto body = vehicle_velocity(enu, std::numbers::pi / 4);
  CHECK(body[0] == Approx(2.0));
  CHECK(body[1] == Approx(0.0).margin(1e-12));
  // Same motion, vehicle pointing north: sliding to the right (negative left component).
  auto slide = vehicle_velocity(enu, std::numbers::pi / 2);
  CHECK(slide[0] == Approx(v));
  CHECK(slide[1] == Approx(-v));
}

TEST_CASE("local frame: first valid fix becomes the origin unless one is configured") {
  auto pvt = reference_pvt();
  GnssFix f = fix_from_nav_pvt(pvt, {});
  LocalFrameTracker tracker;
  LocalFix lf;
  GnssFix invalid = f;
  invalid.position_valid = false;
  CHECK_FALSE(tracker.convert(invalid, lf));
  CHECK_FALSE(tracker.has_origin());
  REQUIRE(tracker.convert(f, lf));
  CHECK(std::abs(lf.enu_m[0]) < 1e-6);
  CHECK(lf.velocity_valid);
  CHECK(lf.vel_enu_mps[0] == Approx(-0.503));
  CHECK(lf.vel_enu_mps[1] == Approx(1.012));
  GnssFix g = f;
  g.lat_deg += 0.001;
  REQUIRE(tracker.convert(g, lf));
  CHECK(lf.enu_m[1] == Approx(111.0).margin(0.2));
  LocalFrameConfig cfg;
  cfg.origin = Geodetic{38.829, -77.3074, 92.2};
  LocalFrameTracker fixed(cfg);
  REQUIRE(fixed.convert(f, lf));
  CHECK(lf.enu_m[1] == Approx(111.0).margin(0.2));
}
