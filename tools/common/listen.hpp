#pragma once
// The `listen` command of the sensor tools (cahsor-gps, cahsor-imu): its options, the poll loop
// that prints link state changes and stops on SIGINT/SIGTERM, a count or a time limit, and the
// link summary. Each tool brings its driver and counts the records it printed.
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <string_view>
#include <system_error>

#include "cahsor/bridge/serial/serial_port.hpp"

namespace cahsor::tools {

// Strict number parsing for options: the whole argument must be a number. Prints the error.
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

struct ListenOptions {
  long count = -1;      // stop after this many records; < 0: no limit
  double seconds = -1;  // stop after this long; < 0: no limit
};

enum class ParseResult { kOk, kUsage, kBadValue };

// Parses `[--baud N] [--count N] [--seconds S] [tool flags] PORT` into port (path, baud) and
// options. A flag that is not one of these is offered to tool_flag, which returns true when it is
// the tool's own. kUsage: unknown flag, missing value or no PORT; kBadValue: a value that is not a
// number or an unsupported baud rate (the message is printed, prefixed with tool).
ParseResult parse_listen_args(const char* tool, int argc, char** argv,
                              bridge::serial::SerialConfig& port, ListenOptions& options,
                              const std::function<bool(std::string_view)>& tool_flag = {});

// What listen() needs of a sensor driver (GpsDriver, ImuDriver).
struct ListenDriver {
  std::function<bridge::serial::LinkState(int timeout_ms)> poll;
  const bridge::serial::SerialLink* link = nullptr;
  std::function<std::uint64_t()> records;  // records printed so far (fixes, samples)
  const char* records_name = "records";    // their key in the link summary
};

// Polls (100 ms steps) until SIGINT/SIGTERM, options.count records or options.seconds. Prints
// {"type":"link","state":...,"port":...,"error":...} to stdout on every state change, flushes
// stdout every step, and ends with {"type":"link_summary",...} on stderr. Returns the exit code.
int listen(const ListenDriver& driver, const std::string& port_path, const ListenOptions& options);

}  // namespace cahsor::tools
