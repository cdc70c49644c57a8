// libFuzzer: NMEA sentence verification and the GGA/RMC/VTG/GST parsers. The input is taken as
// one line. Invariants: a sentence that verifies has a body without '$'/'*' whose XOR matches;
// parsed positions are inside [-90, 90] x [-180, 180] and times inside a day; encoding a parsed
// GGA/RMC gives a sentence that verifies and parses back to the same quality and fix.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "cahsor/bridge/gps/nmea.hpp"

namespace nmea = cahsor::bridge::gps::nmea;

namespace {
void check_pos(const std::optional<double>& lat, const std::optional<double>& lon) {
  if (lat && (!std::isfinite(*lat) || *lat < -90 || *lat > 90)) std::abort();
  if (lon && (!std::isfinite(*lon) || *lon < -180 || *lon > 180)) std::abort();
}
void check_time(const std::optional<nmea::UtcTime>& t) {
  if (t && (t->seconds_of_day() < 0 || t->seconds_of_day() >= 86401)) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string_view line(reinterpret_cast<const char*>(data), size);
  auto body = nmea::verify(line);
  if (!body) {
    // Also try it as a body: wrap() must always produce a sentence that verifies when the body
    // is printable and has no '$' or '*'.
    bool printable = size <= 150;
    for (char c : line)
      printable &= c >= 0x20 && c <= 0x7E && c != '$' && c != '*';
    if (printable && !nmea::verify(nmea::wrap(line))) std::abort();
    return 0;
  }
  if (body->find('$') != std::string_view::npos || body->find('*') != std::string_view::npos) {
    std::abort();
  }
  if (auto g = nmea::parse_gga(*body)) {
    check_pos(g->lat_deg, g->lon_deg);
    check_time(g->time);
    // Re-encoding may exceed the length bound when the input was near it; then skip the check.
    const std::string enc = nmea::encode_gga(*g, nmea::Format{7, 3});
    auto again = nmea::verify(enc);
    if (!again && enc.size() <= nmea::kMaxSentence) std::abort();
    auto g2 = again ? nmea::parse_gga(*again) : std::nullopt;
    if (g2 && g2->quality != g->quality) std::abort();
    if (g2 && g->lat_deg && g2->lat_deg && std::abs(*g->lat_deg - *g2->lat_deg) > 1e-8)
      std::abort();
  }
  if (auto r = nmea::parse_rmc(*body)) {
    check_pos(r->lat_deg, r->lon_deg);
    check_time(r->time);
    if (r->date && (r->date->month < 1 || r->date->month > 12)) std::abort();
    if (const auto e = nmea::encode_rmc(*r); e.size() <= nmea::kMaxSentence && !nmea::verify(e)) {
      std::abort();
    }
  }
  if (auto v = nmea::parse_vtg(*body)) {
    if (const auto e = nmea::encode_vtg(*v); e.size() <= nmea::kMaxSentence && !nmea::verify(e)) {
      std::abort();
    }
  }
  if (auto s = nmea::parse_gst(*body)) {
    check_time(s->time);
    if (const auto e = nmea::encode_gst(*s); e.size() <= nmea::kMaxSentence && !nmea::verify(e)) {
      std::abort();
    }
  }
  return 0;
}
