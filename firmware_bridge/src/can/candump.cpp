#include "cahsor/bridge/can/candump.hpp"

#include <charconv>
#include <cstdio>
#include <string>

namespace cahsor::bridge {

namespace {
int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

CandumpParseResult error_at(std::size_t col, std::string msg) {
  CandumpParseResult r;
  r.error_column = col;
  r.error = std::move(msg);
  return r;
}

std::string quote(char c) {
  if (c >= ' ' && c <= '~') return std::string("'") + c + "'";
  char buf[8];
  std::snprintf(buf, sizeof buf, "0x%02X", static_cast<unsigned char>(c));
  return buf;
}

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}
}  // namespace

CandumpParseResult parse_candump_line(std::string_view text) {
  std::size_t pos = 0;
  std::size_t end = text.size();
  while (pos < end && is_space(text[pos])) {
    ++pos;
  }
  while (end > pos && is_space(text[end - 1])) {
    --end;
  }
  if (pos == end) return error_at(pos, "empty line");

  CandumpLine line;
  // Optional "(timestamp) iface " prefix of candump -L.
  if (text[pos] == '(') {
    const std::size_t close = text.find(')', pos);
    if (close == std::string_view::npos || close >= end) {
      return error_at(pos, "timestamp '(' without ')'");
    }
    const std::string ts(text.substr(pos + 1, close - pos - 1));
    double t = 0.0;
    const auto [p, ec] = std::from_chars(ts.data(), ts.data() + ts.size(), t);
    if (ts.empty() || ec != std::errc{} || p != ts.data() + ts.size()) {
      return error_at(pos + 1, "timestamp '" + ts + "' is not a number");
    }
    line.timestamp_s = t;
    pos = close + 1;
    if (pos >= end || !is_space(text[pos])) return error_at(pos, "expected ' ' after timestamp");
    while (pos < end && is_space(text[pos])) {
      ++pos;
    }
    const std::size_t iface_begin = pos;
    while (pos < end && !is_space(text[pos])) {
      ++pos;
    }
    if (pos >= end) return error_at(iface_begin, "expected 'IFACE FRAME' after timestamp");
    line.interface = std::string(text.substr(iface_begin, pos - iface_begin));
    while (pos < end && is_space(text[pos])) {
      ++pos;
    }
  }

  const std::string_view body = text.substr(pos, end - pos);
  const std::size_t hash = body.find('#');
  if (hash == std::string_view::npos) return error_at(pos, "no '#' between id and data");
  for (std::size_t i = 0; i < body.size(); ++i) {
    if (is_space(body[i])) return error_at(pos + i, "unexpected space inside the frame");
  }
  const std::string_view id_text = body.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    return error_at(
        pos, "id '" + std::string(id_text) + "' must have 3 (standard) or 8 (extended) hex digits");
  }
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < id_text.size(); ++i) {
    const int v = hex_value(id_text[i]);
    if (v < 0) return error_at(pos + i, "id: " + quote(id_text[i]) + " is not a hex digit");
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  CanFrame& f = line.frame;
  if (id_text.size() == 3) {
    if (id > kCanSffMask) return error_at(pos, "standard id '" + std::string(id_text) + "' > 7FF");
    f.can_id = id;
  } else if ((id & kCanErrFlag) != 0) {
    f.can_id = id & (kCanErrFlag | kCanErrMask);  // error frame, as candump prints them
  } else {
    f.can_id = (id & kCanEffMask) | kCanEffFlag;
    if ((id & ~kCanEffMask) != 0) {
      return error_at(pos, "extended id '" + std::string(id_text) + "' > 1FFFFFFF");
    }
  }

  std::size_t i = hash + 1;
  if (i < body.size() && body[i] == '#') {
    return error_at(pos + i, "CAN FD frames are not supported");
  }
  if (i < body.size() && (body[i] == 'R' || body[i] == 'r')) {
    if ((f.can_id & kCanErrFlag) != 0) return error_at(pos + i, "an error frame cannot be RTR");
    f.can_id |= kCanRtrFlag;
    ++i;
    if (i < body.size()) {
      const char c = body[i];
      if (c < '0' || c > '8' || i + 1 != body.size()) {
        return error_at(pos + i, "RTR length must be one digit 0..8");
      }
      f.dlc = static_cast<std::uint8_t>(c - '0');
    }
    CandumpParseResult r;
    r.line = std::move(line);
    return r;
  }
  std::uint8_t n = 0;
  while (i < body.size()) {
    if (body[i] == '.') {
      ++i;
      continue;
    }
    if (body[i] == '_') return error_at(pos + i, "the '_' len8_dlc suffix is not supported");
    if (n == kCanMaxDlc) return error_at(pos + i, "more than 8 data bytes");
    const int hi = hex_value(body[i]);
    if (hi < 0) {
      return error_at(pos + i, "data byte " + std::to_string(n) + ": " + quote(body[i]) +
                                   " is not a hex digit");
    }
    if (i + 1 >= body.size()) {
      return error_at(pos + i, "data byte " + std::to_string(n) + ": odd number of hex digits");
    }
    const int lo = hex_value(body[i + 1]);
    if (lo < 0) {
      return error_at(pos + i + 1, "data byte " + std::to_string(n) + ": " + quote(body[i + 1]) +
                                       " is not a hex digit");
    }
    f.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    i += 2;
  }
  f.dlc = n;
  CandumpParseResult r;
  r.line = std::move(line);
  return r;
}

std::string format_candump(const CanFrame& f) {
  char buf[40];
  int len = 0;
  if (f.is_error()) {
    len = std::snprintf(buf, sizeof buf, "%08X#",
                        static_cast<unsigned>(f.can_id & (kCanErrFlag | kCanErrMask)));
  } else if (f.is_extended()) {
    len = std::snprintf(buf, sizeof buf, "%08X#", static_cast<unsigned>(f.can_id & kCanEffMask));
  } else {
    len = std::snprintf(buf, sizeof buf, "%03X#", static_cast<unsigned>(f.can_id & kCanSffMask));
  }
  std::string out(buf, static_cast<std::size_t>(len));
  if (f.is_rtr()) {
    out += 'R';
    if (f.dlc != 0) out += static_cast<char>('0' + std::min<int>(f.dlc, 8));
    return out;
  }
  static constexpr char kHex[] = "0123456789ABCDEF";
  for (const std::uint8_t b : f.payload()) {
    out += kHex[b >> 4];
    out += kHex[b & 0xF];
  }
  return out;
}

std::string format_candump_log(const CanFrame& f, double timestamp_s, std::string_view iface) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "(%.6f) ", timestamp_s);
  return std::string(buf) + std::string(iface) + " " + format_candump(f);
}

}  // namespace cahsor::bridge
