// hunter-can: encode/decode Hunter SE CAN frames and talk to either CAN backend from a shell.
//
//   hunter-can encode motion --speed MPS --steer RAD     -> 111#04B000000000012C
//   hunter-can encode mode [can|standby]                 -> 421#0100000000000000
//   hunter-can encode fault-clear [--code N]             -> 441#0000000000000000
//   hunter-can encode light (--front MODE [--rear MODE] [--front-custom N] [--rear-custom N]
//                            | --release) [--count N]    -> 121#...
//   hunter-can encode version-request                    -> 4A1#01
//   hunter-can decode < candump.log                      -> one JSON object per line
//   hunter-can dump BACKEND [--count N] [--timeout S]    -> candump -L lines
//   hunter-can send BACKEND FRAME...                     -> like cansend
// BACKEND is a CanPort uri: socketcan:IFACE or udp:LOCAL_PORT:PEER_HOST:PEER_PORT.
// Exit status: 0 ok, 1 runtime failure (send failed, port cannot open), 2 usage error.

#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/candump.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using namespace cahsor::bridge::hunter;

namespace {

constexpr const char* kUsage =
    "usage:\n"
    "  hunter-can encode motion --speed MPS --steer RAD\n"
    "  hunter-can encode mode [can|standby]\n"
    "  hunter-can encode fault-clear [--code N]\n"
    "  hunter-can encode light (--front MODE [--rear MODE] [--front-custom N] [--rear-custom N]"
    " | --release) [--count N]      MODE: off on breath custom\n"
    "  hunter-can encode version-request\n"
    "  hunter-can decode                      (candump lines on stdin, JSON lines on stdout)\n"
    "  hunter-can dump BACKEND [--count N] [--timeout SECONDS]\n"
    "  hunter-can send BACKEND FRAME...       (FRAME as cansend: 111#04B0..., 123#R)\n"
    "BACKEND: socketcan:IFACE | udp:LOCAL_PORT:PEER_HOST:PEER_PORT\n";

struct UsageError {
  std::string what;
};

// ---- argument helpers ----
using Options = std::map<std::string, std::string>;

Options parse_options(const std::vector<std::string>& args, std::size_t from,
                      const std::vector<std::string>& with_value,
                      const std::vector<std::string>& flags) {
  Options o;
  for (std::size_t i = from; i < args.size(); ++i) {
    const std::string& a = args[i];
    bool known = false;
    for (const auto& k : with_value) {
      if (a == k) {
        if (i + 1 >= args.size()) throw UsageError{a + " needs a value"};
        o[k] = args[++i];
        known = true;
      }
    }
    for (const auto& k : flags) {
      if (a == k) {
        o[k] = "1";
        known = true;
      }
    }
    if (!known) throw UsageError{"unknown argument '" + a + "'"};
  }
  return o;
}

double number(const Options& o, const std::string& key) {
  const auto it = o.find(key);
  if (it == o.end()) throw UsageError{key + " is required"};
  double v = 0;
  const std::string& s = it->second;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc{} || p != s.data() + s.size() || !std::isfinite(v)) {
    throw UsageError{key + " '" + s + "' is not a finite number"};
  }
  return v;
}

std::uint8_t byte_value(const Options& o, const std::string& key, std::uint8_t fallback) {
  const auto it = o.find(key);
  if (it == o.end()) return fallback;
  const std::string& s = it->second;
  unsigned v = 0;
  const bool hex = s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X');
  const char* b = s.data() + (hex ? 2 : 0);
  const auto [p, ec] = std::from_chars(b, s.data() + s.size(), v, hex ? 16 : 10);
  if (s.empty() || ec != std::errc{} || p != s.data() + s.size() || v > 255) {
    throw UsageError{key + " '" + s + "' is not a byte (0..255 or 0x00..0xFF)"};
  }
  return static_cast<std::uint8_t>(v);
}

std::uint8_t light_mode(const std::string& s) {
  if (s == "off") return static_cast<std::uint8_t>(LightMode::kOff);
  if (s == "on") return static_cast<std::uint8_t>(LightMode::kOn);
  if (s == "breath") return static_cast<std::uint8_t>(LightMode::kBreath);
  if (s == "custom") return static_cast<std::uint8_t>(LightMode::kCustom);
  throw UsageError{"light mode '" + s + "' is not off, on, breath or custom"};
}

// ---- encode ----
int cmd_encode(const std::vector<std::string>& args) {
  if (args.size() < 3) throw UsageError{"encode needs a frame kind"};
  const std::string& kind = args[2];
  EncodeResult r;
  if (kind == "motion") {
    const Options o = parse_options(args, 3, {"--speed", "--steer"}, {});
    r = HunterCodec::encode(MotionCommand{number(o, "--speed"), number(o, "--steer")});
    if (r.clamped) {
      std::cerr << "hunter-can: clamped to the Hunter SE limits (+-4.8 m/s, +-0.4 rad)\n";
    }
  } else if (kind == "mode") {
    if (args.size() > 4) throw UsageError{"encode mode takes one of: can, standby"};
    const std::string m = args.size() == 4 ? args[3] : "can";
    if (m != "can" && m != "standby") throw UsageError{"mode '" + m + "' is not can or standby"};
    r = HunterCodec::encode(ControlModeCommand{m == "can" ? kControlModeCan : kControlModeStandby});
  } else if (kind == "fault-clear") {
    const Options o = parse_options(args, 3, {"--code"}, {});
    r = HunterCodec::encode(FaultClearCommand{byte_value(o, "--code", kFaultClearAllSe)});
  } else if (kind == "light") {
    const Options o =
        parse_options(args, 3, {"--front", "--rear", "--front-custom", "--rear-custom", "--count"},
                      {"--release"});
    LightCommand l;
    l.enable = o.count("--release") == 0;
    if (l.enable && o.count("--front") == 0) throw UsageError{"light needs --front or --release"};
    if (!l.enable && o.size() > 2) throw UsageError{"--release takes only --count"};
    if (l.enable) {
      l.front_mode = light_mode(o.at("--front"));
      l.rear_mode = o.count("--rear") != 0 ? light_mode(o.at("--rear")) : 0;
      l.front_custom = byte_value(o, "--front-custom", 0);
      l.rear_custom = byte_value(o, "--rear-custom", 0);
    }
    l.count = byte_value(o, "--count", 0);
    r = HunterCodec::encode(l);
  } else if (kind == "version-request") {
    if (args.size() != 3) throw UsageError{"version-request takes no arguments"};
    r = HunterCodec::encode(VersionRequest{});
  } else {
    throw UsageError{"unknown frame kind '" + kind +
                     "' (motion, mode, fault-clear, light, version-request)"};
  }
  std::cout << format_candump(r.frame) << "\n";
  return 0;
}

// ---- JSON output ----
class Json {
 public:
  Json& str(std::string_view key, std::string_view v) {
    sep(key);
    quote(v);
    return *this;
  }
  Json& num(std::string_view key, double v) {
    sep(key);
    char buf[64];
    const auto [p, ec] = std::to_chars(buf, buf + sizeof buf, v);
    out_.append(buf, ec == std::errc{} ? p : buf);
    return *this;
  }
  Json& integer(std::string_view key, long long v) {
    sep(key);
    out_ += std::to_string(v);
    return *this;
  }
  Json& boolean(std::string_view key, bool v) {
    sep(key);
    out_ += v ? "true" : "false";
    return *this;
  }
  Json& strings(std::string_view key, const std::vector<std::string>& v) {
    sep(key);
    out_ += '[';
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i != 0) out_ += ',';
      quote(v[i]);
    }
    out_ += ']';
    return *this;
  }
  std::string done() { return out_ + "}"; }

 private:
  void sep(std::string_view key) {
    out_ += out_.size() == 1 ? "" : ",";
    quote(key);
    out_ += ':';
  }
  void quote(std::string_view s) {
    out_ += '"';
    for (const char c : s) {
      switch (c) {
        case '"':
          out_ += "\\\"";
          break;
        case '\\':
          out_ += "\\\\";
          break;
        case '\n':
          out_ += "\\n";
          break;
        case '\r':
          out_ += "\\r";
          break;
        case '\t':
          out_ += "\\t";
          break;
        default:
          if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7F) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned char>(c));
            out_ += buf;
          } else {
            out_ += c;
          }
      }
    }
    out_ += '"';
  }
  std::string out_ = "{";
};

std::string hex(unsigned v, int width) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%0*X", width, v);
  return buf;
}

void fields(Json& j, const HunterMessage& msg) {
  std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, MotionCommand> || std::is_same_v<T, MotionState>) {
          j.num("speed_mps", m.speed_mps).num("steer_rad", m.steer_rad);
        } else if constexpr (std::is_same_v<T, ControlModeCommand>) {
          j.integer("mode", m.mode)
              .str("mode_name", m.mode == kControlModeCan       ? "can"
                                : m.mode == kControlModeStandby ? "standby"
                                                                : "unknown");
        } else if constexpr (std::is_same_v<T, FaultClearCommand>) {
          j.str("code", hex(m.code, 2));
        } else if constexpr (std::is_same_v<T, LightCommand> || std::is_same_v<T, LightState>) {
          j.boolean("enable", m.enable)
              .integer("front_mode", m.front_mode)
              .integer("front_custom", m.front_custom)
              .integer("rear_mode", m.rear_mode)
              .integer("rear_custom", m.rear_custom)
              .integer("count", m.count);
        } else if constexpr (std::is_same_v<T, VersionRequest>) {
          j.str("request_id", hex(m.id, 3));
        } else if constexpr (std::is_same_v<T, VersionChunk>) {
          j.str("text", m.printable());
        } else if constexpr (std::is_same_v<T, SystemState>) {
          j.str("vehicle_state", to_string(m.vehicle_state))
              .integer("vehicle_state_raw", m.vehicle_state_raw)
              .str("control_mode", to_string(m.control_mode))
              .integer("control_mode_raw", m.control_mode_raw)
              .num("battery_voltage_v", m.battery_voltage_v)
              .str("error_code", hex(m.error_code, 4))
              .strings("errors", se_error_names(m.error_code))
              .integer("count", m.count);
        } else if constexpr (std::is_same_v<T, RcState>) {
          j.str("swa", to_string(m.swa))
              .str("swb", to_string(m.swb))
              .str("swc", to_string(m.swc))
              .str("swd", to_string(m.swd))
              .integer("right_h_pct", m.right_h)
              .integer("right_v_pct", m.right_v)
              .integer("left_v_pct", m.left_v)
              .integer("left_h_pct", m.left_h)
              .integer("var_a_pct", m.var_a)
              .integer("count", m.count);
        } else if constexpr (std::is_same_v<T, ActuatorHs>) {
          j.integer("motor", m.motor)
              .integer("speed_rpm", m.speed_rpm)
              .num("current_a", m.current_a)
              .integer("position_pulses", m.position_pulses);
        } else if constexpr (std::is_same_v<T, ActuatorLs>) {
          j.integer("motor", m.motor)
              .num("driver_voltage_v", m.driver_voltage_v)
              .integer("driver_temp_c", m.driver_temp_c)
              .integer("motor_temp_c", m.motor_temp_c)
              .str("driver_state", hex(m.driver_state, 2));
        } else if constexpr (std::is_same_v<T, Odometry>) {
          j.num("left_m", m.left_m).num("right_m", m.right_m);
        } else if constexpr (std::is_same_v<T, BmsBasic>) {
          j.integer("soc_pct", m.soc_pct)
              .integer("soh_pct", m.soh_pct)
              .num("voltage_v", m.voltage_v)
              .num("current_a", m.current_a)
              .num("temperature_c", m.temperature_c);
        } else if constexpr (std::is_same_v<T, BmsStatus>) {
          j.str("alarm1", hex(m.alarm1, 2))
              .str("alarm2", hex(m.alarm2, 2))
              .str("warning1", hex(m.warning1, 2))
              .str("warning2", hex(m.warning2, 2));
        }
      },
      msg);
}

std::string decode_line(std::string_view text, std::size_t line_no) {
  Json j;
  j.integer("line", static_cast<long long>(line_no));
  const CandumpParseResult p = parse_candump_line(text);
  if (!p.ok()) {
    return j.str("error", p.error)
        .integer("column", static_cast<long long>(p.error_column))
        .str("input", text)
        .done();
  }
  const CandumpLine& l = *p.line;
  if (l.timestamp_s) j.num("timestamp_s", *l.timestamp_s);
  if (!l.interface.empty()) j.str("interface", l.interface);
  const DecodeResult d = HunterCodec::decode_frame(l.frame);
  if (l.frame.is_error()) {
    j.str("id", hex(l.frame.can_id, 8));  // with the ERR flag, as candump prints it
  } else {
    j.str("id", hex(d.id, l.frame.is_extended() ? 8 : 3));
  }
  if (!d.ok()) {
    if (l.frame.is_error()) {
      const auto ev = bus_event_from_error_frame(l.frame);
      j.str("frame", "error_frame").str("bus_event", ev ? to_string(*ev) : "none");
      return j.done();
    }
    return j.str("error", d.describe()).str("input", format_candump(l.frame)).done();
  }
  j.str("frame", frame_name(d.id));
  fields(j, *d.message);
  return j.done();
}

int cmd_decode(const std::vector<std::string>& args) {
  if (args.size() != 2) throw UsageError{"decode reads stdin and takes no arguments"};
  std::string line;
  std::size_t n = 0;
  while (std::getline(std::cin, line)) {
    ++n;
    std::string_view v = line;
    if (v.find_first_not_of(" \t\r") == std::string_view::npos) continue;  // blank
    std::cout << decode_line(v, n) << "\n";
  }
  return 0;
}

// ---- dump / send ----
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

std::string iface_label(const std::string& uri) {
  const CanUri u = parse_can_uri(uri);
  return u.kind == CanUri::Kind::kSocketCan ? u.socketcan.interface : "udp";
}

int cmd_dump(const std::vector<std::string>& args) {
  if (args.size() < 3) throw UsageError{"dump needs a BACKEND"};
  const Options o = parse_options(args, 3, {"--count", "--timeout"}, {});
  long count = -1;
  if (o.count("--count") != 0) {
    count = static_cast<long>(number(o, "--count"));
    if (count < 1) throw UsageError{"--count must be at least 1"};
  }
  std::optional<double> timeout;
  if (o.count("--timeout") != 0) timeout = number(o, "--timeout");
  auto port = open_can_port(args[2]);
  const std::string label = iface_label(args[2]);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::cerr << "hunter-can: listening on " << args[2] << std::endl;  // scripts wait for this
  const Duration slice = std::chrono::milliseconds(100);
  Duration silent{};
  long got = 0;
  while (g_stop == 0 && (count < 0 || got < count)) {
    const auto rx = port->receive(slice);
    if (!rx) {
      silent += slice;
      if (timeout && silent >= std::chrono::duration<double>(*timeout)) break;
      continue;
    }
    silent = Duration::zero();
    ++got;
    const double t = std::chrono::duration<double>(rx->rx_time.time_since_epoch()).count();
    std::cout << format_candump_log(rx->frame, t, label) << std::endl;
    while (const auto ev = port->next_bus_event()) {
      std::cerr << "hunter-can: bus " << to_string(ev->event) << "\n";
    }
  }
  const CanPortCounters c = port->counters();
  if (c.malformed != 0 || c.dropped != 0 || c.sequence_gaps != 0) {
    std::cerr << "hunter-can: malformed " << c.malformed << ", dropped " << c.dropped
              << ", sequence gaps " << c.sequence_gaps << "\n";
  }
  return (count > 0 && got < count) ? 1 : 0;
}

int cmd_send(const std::vector<std::string>& args) {
  if (args.size() < 4) throw UsageError{"send needs a BACKEND and at least one FRAME"};
  std::vector<CanFrame> frames;
  for (std::size_t i = 3; i < args.size(); ++i) {
    const auto p = parse_candump_line(args[i]);
    if (!p.ok()) {
      throw UsageError{"FRAME '" + args[i] + "': " + p.error + " (column " +
                       std::to_string(p.error_column) + ")"};
    }
    frames.push_back(p.line->frame);
  }
  auto port = open_can_port(args[2]);
  for (const CanFrame& f : frames) {
    const SendResult r = port->send(f);
    if (!r.ok()) {
      std::cerr << "hunter-can: send " << format_candump(f) << ": " << r.message() << "\n";
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv, argv + argc);
  try {
    if (args.size() < 2 || args[1] == "-h" || args[1] == "--help") {
      std::cout << kUsage;
      return args.size() < 2 ? 2 : 0;
    }
    const std::string& cmd = args[1];
    if (cmd == "encode") return cmd_encode(args);
    if (cmd == "decode") return cmd_decode(args);
    if (cmd == "dump") return cmd_dump(args);
    if (cmd == "send") return cmd_send(args);
    throw UsageError{"unknown command '" + cmd + "'"};
  } catch (const UsageError& e) {
    std::cerr << "hunter-can: " << e.what << "\n" << kUsage;
    return 2;
  } catch (const CanPortError& e) {
    std::cerr << "hunter-can: " << e.what() << "\n";
    return 1;
  }
}
