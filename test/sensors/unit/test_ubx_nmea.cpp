// UBX and NMEA codecs against known vectors: the UBX poll frames every u-blox tool sends, the
// classic NMEA examples quoted everywhere, and a 100-byte NAV-PVT, a NAV-RELPOSNED and a ZED-F9P
// style NMEA set constructed from the u-blox Interface Description (checksums computed
// independently, in Python); the encoders reproduce the vectors byte for byte.
#include <catch2/catch.hpp>

#include <cmath>

#include "cahsor/bridge/gps/nmea.hpp"
#include "cahsor/bridge/gps/ubx.hpp"
#include "test_util.hpp"

using namespace cahsor::bridge::gps;
using sensors_test::hex;

namespace {
const char* kNavPvtHex =
    "B5 62 01 07 5C 00 90 94 DC 1C E8 07 05 0A 0E 1E 00 07 19 00 00 00 40 2B FE FF 03 83 E0 18 "
    "B0 D3 EB D1 E0 FC 24 17 28 68 01 00 74 E9 01 00 0E 00 00 00 0A 00 00 00 F4 03 00 00 09 FE "
    "FF FF 15 00 00 00 6A 04 00 00 90 FD FC 01 1E 00 00 00 55 F8 06 00 65 00 02 00 00 00 00 00 "
    "00 00 00 00 00 00 00 00 EE D6";
}

TEST_CASE("ubx: well-known polls have the documented checksums") {
  CHECK(ubx::encode_poll(0x0A, 0x04) == hex("B5 62 0A 04 00 00 0E 34"));  // MON-VER
  CHECK(ubx::encode_poll(0x01, 0x07) == hex("B5 62 01 07 00 00 08 19"));  // NAV-PVT poll
  CHECK(ubx::encode_poll(0x06, 0x00) == hex("B5 62 06 00 00 00 06 18"));  // CFG-PRT poll
  auto ck = ubx::checksum(hex("0A 04 00 00"));
  CHECK(ck[0] == 0x0E);
  CHECK(ck[1] == 0x34);
}

TEST_CASE("ubx: the constructed NAV-PVT decodes to every documented field") {
  auto frame = hex(kNavPvtHex);
  REQUIRE(frame.size() == 100);
  auto m = ubx::decode_nav_pvt(std::span<const std::uint8_t>(frame.data() + 6, 92));
  REQUIRE(m);
  CHECK(m->itow_ms == 484218000u);
  CHECK(m->year == 2024);
  CHECK(m->month == 5);
  CHECK(m->day == 10);
  CHECK(m->hour == 14);
  CHECK(m->min == 30);
  CHECK(m->sec == 0);
  CHECK(m->fix_type == 3);
  CHECK(m->flags == 0x83);
  CHECK(m->gnss_fix_ok());
  CHECK(m->diff_soln());
  CHECK(m->carr_soln() == 2);
  CHECK(m->num_sv == 24);
  CHECK(m->lon_1e7deg == -773074000);
  CHECK(m->lat_1e7deg == 388300000);
  CHECK(m->height_mm == 92200);
  CHECK(m->hmsl_mm == 125300);
  CHECK(m->h_acc_mm == 14u);
  CHECK(m->v_acc_mm == 10u);
  CHECK(m->vel_n_mmps == 1012);
  CHECK(m->vel_e_mmps == -503);
  CHECK(m->vel_d_mmps == 21);
  CHECK(m->g_speed_mmps == 1130);
  CHECK(m->head_mot_1e5deg == 33357200);  // 333.57200 deg: 1e-5 deg units, not 1e-4
  CHECK(m->s_acc_mmps == 30u);
  CHECK(m->head_acc_1e5deg == 456789u);
  CHECK(m->p_dop_0_01 == 101);
  CHECK(m->flags3 == 0x02);
  CHECK(m->last_correction_age() == 1);
  CHECK_FALSE(m->invalid_llh());
  // Encoder round trip: the same 100 bytes.
  CHECK(ubx::encode_nav_pvt(*m) == frame);
  // Wrong lengths are refused (84-byte NavPVT7, one byte short, one long).
  CHECK_FALSE(ubx::decode_nav_pvt(std::span<const std::uint8_t>(frame.data() + 6, 84)));
  CHECK_FALSE(ubx::decode_nav_pvt(std::span<const std::uint8_t>(frame.data() + 6, 91)));
  CHECK_FALSE(ubx::decode_nav_pvt(std::span<const std::uint8_t>(frame.data() + 6, 93)));
}

TEST_CASE("ubx: NAV-RELPOSNED v1 and v0 round trip") {
  ubx::NavRelPosNed r;
  r.version = 1;
  r.ref_station_id = 7;
  r.itow_ms = 484218000;
  r.rel_pos_n_cm = 55;
  r.rel_pos_e_cm = -12;
  r.rel_pos_d_cm = 3;
  r.rel_pos_hp_n_0_1mm = -42;
  r.rel_pos_length_cm = 56;
  r.rel_pos_heading_1e5deg = 34767890;
  r.acc_heading_1e5deg = 120000;
  r.flags = 0x1 | 0x2 | 0x4 | (2u << 3) | 0x20 | 0x100;
  auto frame = ubx::encode_nav_relposned(r);
  REQUIRE(frame.size() == 64 + 8);
  CHECK(frame[2] == 0x01);
  CHECK(frame[3] == 0x3C);
  auto d = ubx::decode_nav_relposned(std::span<const std::uint8_t>(frame.data() + 6, 64));
  REQUIRE(d);
  CHECK(d->rel_pos_heading_1e5deg == 34767890);
  CHECK(d->rel_pos_n_m() == Approx(0.55 - 0.0042));
  CHECK(d->carr_soln() == 2);
  CHECK(d->rel_pos_heading_valid());
  CHECK(d->is_moving());
  CHECK(ubx::encode_nav_relposned(*d) == frame);
  r.version = 0;
  auto f0 = ubx::encode_nav_relposned(r);
  REQUIRE(f0.size() == 40 + 8);
  auto d0 = ubx::decode_nav_relposned(std::span<const std::uint8_t>(f0.data() + 6, 40));
  REQUIRE(d0);
  CHECK(d0->version == 0);
  CHECK(d0->rel_pos_e_cm == -12);
  CHECK(d0->rel_pos_heading_1e5deg == 0);  // v0 has no heading
  CHECK_FALSE(d0->rel_pos_heading_valid());
  // A version byte that does not match the length is refused.
  auto bad = std::vector<std::uint8_t>(f0.begin() + 6, f0.end() - 2);
  bad[0] = 1;
  CHECK_FALSE(ubx::decode_nav_relposned(bad));
}

TEST_CASE("ubx: lengths are bounded per class and id") {
  CHECK(ubx::max_payload(0x01, 0x07) == 92);
  CHECK(ubx::max_payload(0x05, 0x01) == 2);
  CHECK(ubx::max_payload(0x01, 0x35) >= 8 + 12 * 100);
  for (int cls = 0; cls < 256; ++cls) {
    for (int id = 0; id < 256; ++id) {
      CHECK(ubx::max_payload(static_cast<std::uint8_t>(cls), static_cast<std::uint8_t>(id)) <
            0xFFFF);
    }
  }
}

TEST_CASE("nmea: classic sentences verify and parse") {
  auto b = nmea::verify("$GPGGA,092750.000,5321.6802,N,00630.3372,W,1,8,1.03,61.7,M,55.2,M,,*76");
  REQUIRE(b);
  auto g = nmea::parse_gga(*b);
  REQUIRE(g);
  CHECK(g->talker == "GP");
  CHECK(g->time->hour == 9);
  CHECK(g->time->minute == 27);
  CHECK(g->time->second == Approx(50.0));
  CHECK(*g->lat_deg == Approx(53 + 21.6802 / 60).epsilon(1e-12));
  CHECK(*g->lon_deg == Approx(-(6 + 30.3372 / 60)).epsilon(1e-12));
  CHECK(g->quality == 1);
  CHECK(*g->num_sv == 8);
  CHECK(*g->hdop == Approx(1.03));
  CHECK(*g->alt_msl_m == Approx(61.7));
  CHECK(*g->geoid_sep_m == Approx(55.2));
  CHECK_FALSE(g->diff_age_s);

  auto g2 = nmea::parse_gga(
      *nmea::verify("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47"));
  REQUIRE(g2);
  CHECK(*g2->lat_deg == Approx(48 + 7.038 / 60).epsilon(1e-12));
  CHECK(*g2->lon_deg == Approx(11 + 31.0 / 60).epsilon(1e-12));

  auto r = nmea::parse_rmc(
      *nmea::verify("$GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W*6A"));
  REQUIRE(r);
  CHECK(r->valid);
  CHECK(*r->speed_knots == Approx(22.4));
  CHECK(*r->course_deg == Approx(84.4));
  CHECK(r->date->year == 1994);
  CHECK(r->date->month == 3);
  CHECK(r->date->day == 23);
  CHECK(*r->mag_var_deg == Approx(-3.1));
  CHECK(r->pos_mode == 0);

  auto v = nmea::parse_vtg(*nmea::verify("$GPVTG,054.7,T,034.4,M,005.5,N,010.2,K*48"));
  REQUIRE(v);
  CHECK(*v->course_true_deg == Approx(54.7));
  CHECK(*v->course_mag_deg == Approx(34.4));
  CHECK(*v->speed_knots == Approx(5.5));
  CHECK(*v->speed_kmh == Approx(10.2));

  auto s = nmea::parse_gst(
      *nmea::verify("$GPGST,172814.0,0.006,0.023,0.020,273.6,0.023,0.020,0.031*6A"));
  REQUIRE(s);
  CHECK(*s->range_rms_m == Approx(0.006));
  CHECK(*s->orient_deg == Approx(273.6));
  CHECK(*s->std_lat_m == Approx(0.023));
  CHECK(*s->std_alt_m == Approx(0.031));
}

TEST_CASE("nmea: wrong checksum, missing star, bad hex and junk are rejected") {
  CHECK_FALSE(nmea::verify("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48"));
  CHECK_FALSE(nmea::verify("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"));
  CHECK_FALSE(nmea::verify("$GPGGA,123519*G7"));
  CHECK_FALSE(nmea::verify("GPGGA,123519*47"));
  CHECK_FALSE(nmea::verify(""));
  CHECK(nmea::verify("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n"));
  // Right checksum, malformed field: the parser refuses it rather than returning zeros.
  CHECK_FALSE(nmea::parse_gga(
      *nmea::verify(nmea::wrap("GPGGA,123519,48x7.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"))));
  CHECK_FALSE(nmea::parse_gga(
      *nmea::verify(nmea::wrap("GPGGA,126019,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"))));
  CHECK_FALSE(nmea::parse_rmc(*nmea::verify(
      nmea::wrap("GPRMC,123519,A,4807.038,Q,01131.000,E,022.4,084.4,230394,003.1,W"))));
}

TEST_CASE("nmea: the constructed ZED-F9P set verifies, parses and is reproduced by the encoders") {
  const std::string gga_fixed =
      "$GNGGA,143000.00,3849.80000,N,07718.44400,W,4,12,0.58,125.3,M,-33.1,M,1.0,0000*58\r\n";
  const std::string gga_float =
      "$GNGGA,143000.20,3849.80012,N,07718.44391,W,5,11,0.71,125.4,M,-33.1,M,2.0,0000*5B\r\n";
  const std::string rmc =
      "$GNRMC,143000.00,A,3849.80000,N,07718.44400,W,2.197,333.57,100524,,,R,V*00\r\n";
  const std::string vtg = "$GNVTG,333.57,T,,M,2.197,N,4.068,K,R*36\r\n";
  const std::string gst = "$GNGST,143000.00,11,0.010,0.007,47.3,0.008,0.009,0.015*52\r\n";

  auto g = nmea::parse_gga(*nmea::verify(gga_fixed));
  REQUIRE(g);
  CHECK(g->quality == 4);
  CHECK(*g->lat_deg == Approx(38.83).epsilon(1e-12));
  CHECK(*g->lon_deg == Approx(-77.3074).epsilon(1e-12));
  CHECK(*g->diff_age_s == Approx(1.0));
  CHECK(*g->diff_station == "0000");
  CHECK(nmea::encode_gga(*g) == gga_fixed);
  auto gf = nmea::parse_gga(*nmea::verify(gga_float));
  REQUIRE(gf);
  CHECK(gf->quality == 5);
  CHECK(gf->time->second == Approx(0.2));
  CHECK(nmea::encode_gga(*gf) == gga_float);
  auto r = nmea::parse_rmc(*nmea::verify(rmc));
  REQUIRE(r);
  CHECK(r->pos_mode == 'R');
  CHECK(r->nav_status == 'V');
  CHECK(r->date->year == 2024);
  CHECK(nmea::checksum(rmc.substr(1, rmc.size() - 6)) == 0x00);  // *00 is a legal checksum
  CHECK(nmea::encode_rmc(*r) == rmc);
  auto v = nmea::parse_vtg(*nmea::verify(vtg));
  REQUIRE(v);
  CHECK(v->pos_mode == 'R');
  CHECK_FALSE(v->course_mag_deg);
  CHECK(nmea::encode_vtg(*v) == vtg);
  auto s = nmea::parse_gst(*nmea::verify(gst));
  REQUIRE(s);
  CHECK(*s->range_rms_m == Approx(11.0));
  CHECK(nmea::encode_gst(*s) == gst);
}

TEST_CASE("nmea: encoder -> parser round trip keeps 1e-7 deg over the globe") {
  for (double lat : {-89.9999999, -45.877525, -0.0000001, 0.0, 12.3456789, 38.83, 89.9999999}) {
    for (double lon : {-179.9999999, -77.3074, -0.5, 0.0, 15.2120432, 179.9999999}) {
      nmea::Gga g;
      g.time = nmea::UtcTime{23, 59, 59.99};
      g.lat_deg = lat;
      g.lon_deg = lon;
      g.quality = 1;
      g.num_sv = 7;
      auto s = nmea::encode_gga(g, nmea::Format{7, 2});
      auto body = nmea::verify(s);
      REQUIRE(body);
      auto d = nmea::parse_gga(*body);
      REQUIRE(d);
      CHECK(*d->lat_deg == Approx(lat).margin(2e-9));
      CHECK(*d->lon_deg == Approx(lon).margin(2e-9));
      CHECK(d->time->seconds_of_day() == Approx(86399.99));
    }
  }
}
