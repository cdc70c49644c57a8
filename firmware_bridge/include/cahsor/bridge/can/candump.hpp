#pragma once
// candump / cansend text format (can-utils lib.c), as pure functions.
// Accepted lines:
//   111#04B000000000012C           standard id (3 hex digits), 0..8 data bytes
//   1FFFFFFF#0102                  extended id (8 hex digits, EFF flag set)
//   20000040#0000000000000000      8 digits with the ERR flag bit: an error frame (as candump
//                                  prints them and cansend accepts them)
//   123#R  123#R4                  remote request, optional DLC digit 0..8
//   11.22.33 bytes may be separated by '.', as cansend allows
//   (1.500000) can0 111#...        candump -L log line (timestamp and interface are kept)
// Leading/trailing whitespace and a trailing '\r' are ignored. Not supported (precise error):
// CAN FD "##", the "_" len8_dlc suffix, candump's default "can0  111   [8]  04 B0 ..." layout.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "cahsor/bridge/can/can_frame.hpp"

namespace cahsor::bridge {

struct CandumpLine {
  CanFrame frame;
  std::optional<double> timestamp_s;  // "(1.5)"
  std::string interface;              // "can0" or empty
};

struct CandumpParseResult {
  std::optional<CandumpLine> line;  // set on success
  std::size_t error_column = 0;     // 0-based offset into the input line on failure
  std::string error;                // e.g. "data byte 3: 'G' is not a hex digit"
  bool ok() const { return line.has_value(); }
};

CandumpParseResult parse_candump_line(std::string_view text);

// "111#04B000000000012C", "1FFFFFFF#", "123#R4", "20000040#00...": what cansend accepts.
std::string format_candump(const CanFrame& f);
// "(1.500000) can0 111#04B0..." (candump -L).
std::string format_candump_log(const CanFrame& f, double timestamp_s, std::string_view iface);

}  // namespace cahsor::bridge
