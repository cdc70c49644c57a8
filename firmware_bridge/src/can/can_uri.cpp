#include <arpa/inet.h>

#include <charconv>
#include <string>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/socketcan_port.hpp"
#include "cahsor/bridge/can/udp_can_port.hpp"

namespace cahsor::bridge {

namespace {
constexpr const char* kForms = " (expected socketcan:IFACE or udp:LOCAL_PORT:PEER_HOST:PEER_PORT)";

[[noreturn]] void fail(std::string_view uri, const std::string& what) {
  throw CanPortError("can uri '" + std::string(uri) + "': " + what);
}

std::uint16_t parse_port(std::string_view uri, std::string_view part, const char* name,
                         bool allow_zero) {
  unsigned value = 0;
  const auto* end = part.data() + part.size();
  const auto [p, ec] = std::from_chars(part.data(), end, value);
  if (part.empty() || ec != std::errc{} || p != end || value > 65535 ||
      (!allow_zero && value == 0)) {
    fail(uri, std::string(name) + " '" + std::string(part) + "' is not a port number (" +
                  (allow_zero ? "0" : "1") + "..65535)");
  }
  return static_cast<std::uint16_t>(value);
}
}  // namespace

CanUri parse_can_uri(std::string_view uri) {
  const auto colon = uri.find(':');
  if (colon == std::string_view::npos) fail(uri, std::string("no scheme") + kForms);
  const std::string_view scheme = uri.substr(0, colon);
  const std::string_view rest = uri.substr(colon + 1);
  CanUri out;
  if (scheme == "socketcan") {
    out.kind = CanUri::Kind::kSocketCan;
    if (rest.empty()) fail(uri, "IFACE is empty");
    if (rest.size() > 15) fail(uri, "IFACE '" + std::string(rest) + "' is longer than 15 chars");
    for (const char c : rest) {
      if (c == '/' || c == ':' || c <= ' ' || c > '~') {
        fail(uri, "IFACE '" + std::string(rest) + "' contains an invalid character");
      }
    }
    out.socketcan.interface = std::string(rest);
    return out;
  }
  if (scheme == "udp") {
    out.kind = CanUri::Kind::kUdp;
    const auto c1 = rest.find(':');
    const auto c2 = c1 == std::string_view::npos ? c1 : rest.find(':', c1 + 1);
    if (c2 == std::string_view::npos || rest.find(':', c2 + 1) != std::string_view::npos) {
      fail(uri, "udp needs exactly LOCAL_PORT:PEER_HOST:PEER_PORT");
    }
    out.udp.local_port = parse_port(uri, rest.substr(0, c1), "LOCAL_PORT", true);
    const std::string host(rest.substr(c1 + 1, c2 - c1 - 1));
    in_addr a{};
    if (host != "localhost" && inet_pton(AF_INET, host.c_str(), &a) != 1) {
      fail(uri, "PEER_HOST '" + host + "' is not a dotted IPv4 address or localhost");
    }
    out.udp.peer_host = host;
    out.udp.peer_port = parse_port(uri, rest.substr(c2 + 1), "PEER_PORT", false);
    return out;
  }
  fail(uri, "scheme '" + std::string(scheme) + "' is unknown" + kForms);
}

std::unique_ptr<CanPort> open_can_port(std::string_view uri, const CanPortOptions& options) {
  const CanUri u = parse_can_uri(uri);
  if (u.kind == CanUri::Kind::kSocketCan) {
    return std::make_unique<SocketCanPort>(u.socketcan, options, std::string(uri));
  }
  return std::make_unique<UdpCanPort>(u.udp, options, std::string(uri));
}

}  // namespace cahsor::bridge
