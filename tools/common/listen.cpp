#include "listen.hpp"

#include <chrono>
#include <csignal>

namespace cahsor::tools {

namespace serial = bridge::serial;

namespace {
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}
}  // namespace

ParseResult parse_listen_args(const char* tool, int argc, char** argv, serial::SerialConfig& port,
                              ListenOptions& options,
                              const std::function<bool(std::string_view)>& tool_flag) {
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--baud" || a == "--count" || a == "--seconds") {
      if (i + 1 >= argc) return ParseResult::kUsage;
      const char* v = argv[++i];
      const bool ok = a == "--baud"    ? parse_option(a, v, port.baud)
                      : a == "--count" ? parse_option(a, v, options.count)
                                       : parse_option(a, v, options.seconds);
      if (!ok) return ParseResult::kBadValue;
    } else if (!a.empty() && a[0] == '-') {
      if (!tool_flag || !tool_flag(a)) return ParseResult::kUsage;
    } else {
      port.path = a;
    }
  }
  if (port.path.empty()) return ParseResult::kUsage;
  unsigned speed = 0;
  if (!serial::baud_to_speed(port.baud, speed)) {
    std::fprintf(stderr, "%s: unsupported baud rate %d\n", tool, port.baud);
    return ParseResult::kBadValue;
  }
  return ParseResult::kOk;
}

int listen(const ListenDriver& driver, const std::string& port_path, const ListenOptions& options) {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  serial::LinkState last = serial::LinkState::kClosed;
  const auto t0 = std::chrono::steady_clock::now();
  while (!g_stop) {
    const serial::LinkState st = driver.poll(100);
    if (st != last) {
      std::printf("{\"type\":\"link\",\"state\":\"%s\",\"port\":\"%s\",\"error\":\"%s\"}\n",
                  serial::to_string(st), port_path.c_str(),
                  st == serial::LinkState::kOpen ? "" : driver.link->last_error().c_str());
      last = st;
    }
    std::fflush(stdout);
    if (options.count >= 0 && driver.records() >= static_cast<std::uint64_t>(options.count)) break;
    if (options.seconds >= 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() >=
            options.seconds) {
      break;
    }
  }
  const auto& c = driver.link->counters();
  std::fprintf(stderr,
               "{\"type\":\"link_summary\",\"bytes_rx\":%llu,\"packets\":%llu,"
               "\"packet_errors\":%llu,\"hangups\":%llu,\"opens\":%llu,\"%s\":%llu}\n",
               static_cast<unsigned long long>(c.bytes_rx),
               static_cast<unsigned long long>(c.packets),
               static_cast<unsigned long long>(c.packet_errors),
               static_cast<unsigned long long>(c.hangups), static_cast<unsigned long long>(c.opens),
               driver.records_name, static_cast<unsigned long long>(driver.records()));
  return 0;
}

}  // namespace cahsor::tools
