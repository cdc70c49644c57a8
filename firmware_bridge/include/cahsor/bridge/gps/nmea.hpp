#pragma once
// NMEA 0183: $ttSSS,fields*hh\r\n, hh = XOR of the bytes between $ and *. GGA, RMC, VTG and GST
// decoders (any talker: GP, GN, GL, ...) and encoders that produce sentences with correct
// checksums. References: the NMEA 0183 standard and the NMEA section of the u-blox ZED-F9P
// Interface Description (what an F9P sends: the GN talker, more digits in high-precision mode).
// Empty fields decode as "absent" (std::optional) rather than as zero.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace cahsor::bridge::gps::nmea {

inline constexpr std::size_t kMaxSentence = 160;  // standard says 82; high-precision modes add

// XOR over body (the bytes between '$' and '*').
std::uint8_t checksum(std::string_view body);

// Checks framing and checksum of one sentence ("$...*hh", optional trailing CR/LF) and returns
// the body between '$' and '*'. nullopt on a missing '$', '*', bad hex or wrong checksum.
std::optional<std::string_view> verify(std::string_view sentence);

// "GNGGA" -> talker "GN", type "GGA". Works on a body from verify().
std::string_view sentence_type(std::string_view body);  // the 3 letters after the talker

struct UtcTime {  // hhmmss.sss
  int hour = 0, minute = 0;
  double second = 0;
  double seconds_of_day() const { return hour * 3600.0 + minute * 60.0 + second; }
};
struct Date {  // ddmmyy -> full year (yy < 80 -> 20yy)
  int year = 0, month = 0, day = 0;
};

struct Gga {
  std::string talker = "GN";
  std::optional<UtcTime> time;
  std::optional<double> lat_deg, lon_deg;  // signed (S and W negative)
  int quality = 0;  // 0 none, 1 GNSS, 2 DGNSS, 3 PPS, 4 RTK fixed, 5 RTK float, 6 DR, 7, 8
  std::optional<int> num_sv;
  std::optional<double> hdop;
  std::optional<double> alt_msl_m;
  std::optional<double> geoid_sep_m;
  std::optional<double> diff_age_s;
  std::optional<std::string> diff_station;
};
struct Rmc {
  std::string talker = "GN";
  std::optional<UtcTime> time;
  bool valid = false;  // status A
  std::optional<double> lat_deg, lon_deg;
  std::optional<double> speed_knots;
  std::optional<double> course_deg;  // course over ground, true
  std::optional<Date> date;
  std::optional<double> mag_var_deg;  // signed (W negative)
  char pos_mode = 0;                  // N E A D F R M S P, 0 when absent (NMEA < 2.3)
  char nav_status = 0;                // NMEA 4.10+, 0 when absent
};
struct Vtg {
  std::string talker = "GN";
  std::optional<double> course_true_deg, course_mag_deg;
  std::optional<double> speed_knots, speed_kmh;
  char pos_mode = 0;
};
struct Gst {
  std::string talker = "GN";
  std::optional<UtcTime> time;
  std::optional<double> range_rms_m, std_major_m, std_minor_m, orient_deg;
  std::optional<double> std_lat_m, std_lon_m, std_alt_m;
};

// Parse a verified body (from verify()). nullopt when the type differs or a field is malformed.
std::optional<Gga> parse_gga(std::string_view body);
std::optional<Rmc> parse_rmc(std::string_view body);
std::optional<Vtg> parse_vtg(std::string_view body);
std::optional<Gst> parse_gst(std::string_view body);

// Encoders: "$" body "*hh\r\n". Positions with lat_decimals/lon_decimals minute decimals.
struct Format {
  int minute_decimals = 5;  // 5 like the ZED-F9P; 4 like older receivers
  int time_decimals = 2;
};
std::string encode_gga(const Gga& m, const Format& f = {});
std::string encode_rmc(const Rmc& m, const Format& f = {});
std::string encode_vtg(const Vtg& m);
std::string encode_gst(const Gst& m, const Format& f = {});
// Wraps any body: "$" + body + "*hh\r\n".
std::string wrap(std::string_view body);

}  // namespace cahsor::bridge::gps::nmea
