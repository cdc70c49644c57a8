#include "cahsor/bridge/gps/nmea.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>

namespace cahsor::bridge::gps::nmea {

namespace {

constexpr std::size_t kMaxFields = 40;

struct Fields {
  std::array<std::string_view, kMaxFields> f{};
  std::size_t n = 0;
  std::string_view operator[](std::size_t i) const { return i < n ? f[i] : std::string_view{}; }
};

Fields split(std::string_view body) {
  Fields out;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= body.size(); ++i) {
    if (i == body.size() || body[i] == ',') {
      if (out.n < kMaxFields) out.f[out.n++] = body.substr(start, i - start);
      start = i + 1;
    }
  }
  return out;
}

// Parses a whole field as a number; empty -> absent (ok stays true); malformed -> ok = false.
std::optional<double> num(std::string_view s, bool& ok) {
  if (s.empty()) return std::nullopt;
  double v = 0;
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (*b == '+') ++b;
  // Fixed notation only: NMEA never uses exponents, and "1e300" or "nan" is not a value.
  auto r = std::from_chars(b, e, v, std::chars_format::fixed);
  if (r.ec != std::errc{} || r.ptr != e || !std::isfinite(v)) {
    ok = false;
    return std::nullopt;
  }
  return v;
}

std::optional<int> integer(std::string_view s, bool& ok) {
  if (s.empty()) return std::nullopt;
  int v = 0;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (r.ec != std::errc{} || r.ptr != s.data() + s.size()) {
    ok = false;
    return std::nullopt;
  }
  return v;
}

bool digits(std::string_view s, std::size_t from, std::size_t n, int& out) {
  if (s.size() < from + n) return false;
  int v = 0;
  for (std::size_t i = from; i < from + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + (s[i] - '0');
  }
  out = v;
  return true;
}

std::optional<UtcTime> time_field(std::string_view s, bool& ok) {
  if (s.empty()) return std::nullopt;
  UtcTime t;
  int sec_int = 0;
  if (!digits(s, 0, 2, t.hour) || !digits(s, 2, 2, t.minute) || !digits(s, 4, 2, sec_int) ||
      t.hour > 23 || t.minute > 59 || sec_int > 60) {
    ok = false;
    return std::nullopt;
  }
  t.second = sec_int;
  if (s.size() > 6) {
    if (s[6] != '.') {
      ok = false;
      return std::nullopt;
    }
    double f = 0, scale = 0.1;
    for (std::size_t i = 7; i < s.size(); ++i) {
      if (s[i] < '0' || s[i] > '9') {
        ok = false;
        return std::nullopt;
      }
      f += (s[i] - '0') * scale;
      scale *= 0.1;
    }
    t.second += f;
  }
  return t;
}

std::optional<Date> date_field(std::string_view s, bool& ok) {
  if (s.empty()) return std::nullopt;
  Date d;
  int yy = 0;
  if (s.size() != 6 || !digits(s, 0, 2, d.day) || !digits(s, 2, 2, d.month) ||
      !digits(s, 4, 2, yy) || d.month < 1 || d.month > 12 || d.day < 1 || d.day > 31) {
    ok = false;
    return std::nullopt;
  }
  d.year = yy < 80 ? 2000 + yy : 1900 + yy;
  return d;
}

// ddmm.mmmm (lat) / dddmm.mmmm (lon) plus hemisphere.
std::optional<double> angle_field(std::string_view v, std::string_view hemi, bool is_lat,
                                  bool& ok) {
  if (v.empty() && hemi.empty()) return std::nullopt;
  if (v.empty() || hemi.size() != 1) {
    ok = false;
    return std::nullopt;
  }
  const std::size_t deg_digits = is_lat ? 2 : 3;
  int deg = 0;
  if (!digits(v, 0, deg_digits, deg)) {
    ok = false;
    return std::nullopt;
  }
  bool mok = true;
  auto minutes = num(v.substr(deg_digits), mok);
  if (!mok || !minutes || *minutes < 0 || *minutes >= 60.0 || v[deg_digits] == '-') {
    ok = false;
    return std::nullopt;
  }
  double d = deg + *minutes / 60.0;
  const char h = hemi[0];
  if (is_lat ? (h != 'N' && h != 'S') : (h != 'E' && h != 'W')) {
    ok = false;
    return std::nullopt;
  }
  if (d > (is_lat ? 90.0 : 180.0)) {
    ok = false;
    return std::nullopt;
  }
  return (h == 'S' || h == 'W') ? -d : d;
}

char mode_field(std::string_view s) {
  return s.size() == 1 ? s[0] : 0;
}

std::string_view talker_of(std::string_view id) {
  return id.size() >= 5 ? id.substr(0, 2) : "";
}

int hexval(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Formatting helpers (C locale, fixed decimals).
void append_fixed(std::string& out, double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  out += b;
}
void append_opt(std::string& out, const std::optional<double>& v, int decimals) {
  if (v) append_fixed(out, *v, decimals);
}
// Up to max_decimals, trailing zeros trimmed ("11", "1.8").
void append_trimmed(std::string& out, double v, int max_decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", max_decimals, v);
  std::string s = b;
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') {
      s.pop_back();
    }
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  out += s;
}
std::string zero_pad(long long v, int width) {
  std::string s = std::to_string(v);
  if (static_cast<int>(s.size()) < width) {
    s.insert(0, static_cast<std::size_t>(width) - s.size(), '0');
  }
  return s;
}
void append_time(std::string& out, const std::optional<UtcTime>& t, int decimals) {
  if (!t) return;
  decimals = std::clamp(decimals, 0, 6);
  long long scale = 1;
  for (int i = 0; i < decimals; ++i) {
    scale *= 10;
  }
  long long total = std::llround(t->seconds_of_day() * static_cast<double>(scale));
  const long long per_min = 60 * scale;
  total %= 24LL * 60 * per_min;
  out += zero_pad(total / (60 * per_min), 2);
  out += zero_pad((total / per_min) % 60, 2);
  const long long sub = total % per_min;
  out += zero_pad(sub / scale, 2);
  if (decimals > 0) {
    out += '.';
    out += zero_pad(sub % scale, decimals);
  }
}
void append_angle(std::string& out, const std::optional<double>& v, bool is_lat, int decimals) {
  if (!v) {
    out += ",";
    return;
  }
  decimals = std::clamp(decimals, 0, 10);
  long long scale = 1;
  for (int i = 0; i < decimals; ++i) {
    scale *= 10;
  }
  const long long per_deg = 60 * scale;
  const long long total = std::llround(std::abs(*v) * 60.0 * static_cast<double>(scale));
  out += zero_pad(total / per_deg, is_lat ? 2 : 3);
  const long long rem = total % per_deg;
  out += zero_pad(rem / scale, 2);
  if (decimals > 0) {
    out += '.';
    out += zero_pad(rem % scale, decimals);
  }
  out += ',';
  out += is_lat ? (*v < 0 ? 'S' : 'N') : (*v < 0 ? 'W' : 'E');
}

}  // namespace

std::uint8_t checksum(std::string_view body) {
  std::uint8_t c = 0;
  for (char ch : body) {
    c ^= static_cast<std::uint8_t>(ch);
  }
  return c;
}

std::optional<std::string_view> verify(std::string_view s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  if (s.size() < 4 || s[0] != '$' || s.size() > kMaxSentence) return std::nullopt;
  if (s[s.size() - 3] != '*') return std::nullopt;
  int hi = hexval(s[s.size() - 2]), lo = hexval(s[s.size() - 1]);
  if (hi < 0 || lo < 0) return std::nullopt;
  std::string_view body = s.substr(1, s.size() - 4);
  for (char ch : body) {
    if (ch < 0x20 || ch > 0x7E || ch == '$' || ch == '*') return std::nullopt;
  }
  if (checksum(body) != static_cast<std::uint8_t>((hi << 4) | lo)) return std::nullopt;
  return body;
}

std::string_view sentence_type(std::string_view body) {
  std::size_t comma = body.find(',');
  std::string_view id = body.substr(0, comma);
  if (id.size() == 5) return id.substr(2, 3);
  return id;
}

std::optional<Gga> parse_gga(std::string_view body) {
  Fields f = split(body);
  if (sentence_type(body) != "GGA" || f.n < 7) return std::nullopt;
  bool ok = true;
  Gga m;
  m.talker = std::string(talker_of(f[0]));
  m.time = time_field(f[1], ok);
  m.lat_deg = angle_field(f[2], f[3], true, ok);
  m.lon_deg = angle_field(f[4], f[5], false, ok);
  auto q = integer(f[6], ok);
  m.quality = q.value_or(0);
  m.num_sv = integer(f[7], ok);
  m.hdop = num(f[8], ok);
  m.alt_msl_m = num(f[9], ok);
  m.geoid_sep_m = num(f[11], ok);
  m.diff_age_s = num(f[13], ok);
  if (!f[14].empty()) m.diff_station = std::string(f[14]);
  if (!ok || m.quality < 0 || m.quality > 9) return std::nullopt;
  return m;
}

std::optional<Rmc> parse_rmc(std::string_view body) {
  Fields f = split(body);
  if (sentence_type(body) != "RMC" || f.n < 10) return std::nullopt;
  bool ok = true;
  Rmc m;
  m.talker = std::string(talker_of(f[0]));
  m.time = time_field(f[1], ok);
  if (f[2] != "A" && f[2] != "V") ok = false;
  m.valid = f[2] == "A";
  m.lat_deg = angle_field(f[3], f[4], true, ok);
  m.lon_deg = angle_field(f[5], f[6], false, ok);
  m.speed_knots = num(f[7], ok);
  m.course_deg = num(f[8], ok);
  m.date = date_field(f[9], ok);
  auto mv = num(f[10], ok);
  if (mv) m.mag_var_deg = f[11] == "W" ? -*mv : *mv;
  m.pos_mode = mode_field(f[12]);
  m.nav_status = mode_field(f[13]);
  if (!ok) return std::nullopt;
  return m;
}

std::optional<Vtg> parse_vtg(std::string_view body) {
  Fields f = split(body);
  if (sentence_type(body) != "VTG" || f.n < 9) return std::nullopt;
  bool ok = true;
  Vtg m;
  m.talker = std::string(talker_of(f[0]));
  m.course_true_deg = num(f[1], ok);
  m.course_mag_deg = num(f[3], ok);
  m.speed_knots = num(f[5], ok);
  m.speed_kmh = num(f[7], ok);
  m.pos_mode = mode_field(f[9]);
  if (!ok) return std::nullopt;
  return m;
}

std::optional<Gst> parse_gst(std::string_view body) {
  Fields f = split(body);
  if (sentence_type(body) != "GST" || f.n < 9) return std::nullopt;
  bool ok = true;
  Gst m;
  m.talker = std::string(talker_of(f[0]));
  m.time = time_field(f[1], ok);
  m.range_rms_m = num(f[2], ok);
  m.std_major_m = num(f[3], ok);
  m.std_minor_m = num(f[4], ok);
  m.orient_deg = num(f[5], ok);
  m.std_lat_m = num(f[6], ok);
  m.std_lon_m = num(f[7], ok);
  m.std_alt_m = num(f[8], ok);
  if (!ok) return std::nullopt;
  return m;
}

std::string wrap(std::string_view body) {
  std::string s;
  s.reserve(body.size() + 6);
  s += '$';
  s += body;
  char b[8];
  std::snprintf(b, sizeof b, "*%02X\r\n", checksum(body));
  s += b;
  return s;
}

std::string encode_gga(const Gga& m, const Format& fmt) {
  std::string b = m.talker + "GGA,";
  append_time(b, m.time, fmt.time_decimals);
  b += ',';
  append_angle(b, m.lat_deg, true, fmt.minute_decimals);
  b += ',';
  append_angle(b, m.lon_deg, false, fmt.minute_decimals);
  b += ',';
  b += std::to_string(m.quality);
  b += ',';
  if (m.num_sv) {
    char t[16];
    std::snprintf(t, sizeof t, "%02d", *m.num_sv);
    b += t;
  }
  b += ',';
  append_opt(b, m.hdop, 2);
  b += ',';
  append_opt(b, m.alt_msl_m, 1);
  b += ",M,";
  append_opt(b, m.geoid_sep_m, 1);
  b += ",M,";
  append_opt(b, m.diff_age_s, 1);
  b += ',';
  if (m.diff_station) b += *m.diff_station;
  return wrap(b);
}

std::string encode_rmc(const Rmc& m, const Format& fmt) {
  std::string b = m.talker + "RMC,";
  append_time(b, m.time, fmt.time_decimals);
  b += m.valid ? ",A," : ",V,";
  append_angle(b, m.lat_deg, true, fmt.minute_decimals);
  b += ',';
  append_angle(b, m.lon_deg, false, fmt.minute_decimals);
  b += ',';
  append_opt(b, m.speed_knots, 3);
  b += ',';
  append_opt(b, m.course_deg, 2);
  b += ',';
  if (m.date) {
    char t[16];
    std::snprintf(t, sizeof t, "%02d%02d%02d", m.date->day % 100, m.date->month % 100,
                  m.date->year % 100);
    b += t;
  }
  b += ',';
  if (m.mag_var_deg) {
    append_fixed(b, std::abs(*m.mag_var_deg), 1);
    b += *m.mag_var_deg < 0 ? ",W" : ",E";
  } else {
    b += ',';
  }
  if (m.pos_mode) {
    b += ',';
    b += m.pos_mode;
    if (m.nav_status) {
      b += ',';
      b += m.nav_status;
    }
  }
  return wrap(b);
}

std::string encode_vtg(const Vtg& m) {
  std::string b = m.talker + "VTG,";
  append_opt(b, m.course_true_deg, 2);
  b += ",T,";
  append_opt(b, m.course_mag_deg, 2);
  b += ",M,";
  append_opt(b, m.speed_knots, 3);
  b += ",N,";
  append_opt(b, m.speed_kmh, 3);
  b += ",K";
  if (m.pos_mode) {
    b += ',';
    b += m.pos_mode;
  }
  return wrap(b);
}

std::string encode_gst(const Gst& m, const Format& fmt) {
  std::string b = m.talker + "GST,";
  append_time(b, m.time, fmt.time_decimals);
  b += ',';
  if (m.range_rms_m) append_trimmed(b, *m.range_rms_m, 3);
  for (const auto* v : {&m.std_major_m, &m.std_minor_m}) {
    b += ',';
    append_opt(b, *v, 3);
  }
  b += ',';
  append_opt(b, m.orient_deg, 1);
  for (const auto* v : {&m.std_lat_m, &m.std_lon_m, &m.std_alt_m}) {
    b += ',';
    append_opt(b, *v, 3);
  }
  return wrap(b);
}

}  // namespace cahsor::bridge::gps::nmea
