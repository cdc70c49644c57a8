#pragma once
// The backends the contract suite runs against. Each gives a pair of ports (a, b) on one bus:
// what a sends, b receives. A backend that cannot run here says why (-> CAHSOR_SKIP).
#include <arpa/inet.h>
#include <linux/can.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/socketcan_port.hpp"
#include "cahsor/bridge/can/udp_can_port.hpp"

namespace cahsor::test {

using bridge::CanPort;
using bridge::CanPortOptions;
using PortPair = std::pair<std::unique_ptr<CanPort>, std::unique_ptr<CanPort>>;

// A free loopback UDP port (bound and released; the tests run in a private network namespace
// under tools/netns-run, so nothing else competes for it).
inline std::uint16_t free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("bind");
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

struct UdpBackend {
  static constexpr const char* kName = "udp";
  static std::optional<std::string> unavailable() { return std::nullopt; }
  // The UDP peer vanishes when its socket closes: ICMP port unreachable comes back.
  static std::optional<std::string> cannot_take_down() { return std::nullopt; }
  static int take_down(PortPair& p) {
    p.second.reset();
    return ECONNREFUSED;
  }
  static void bring_back() {}
  static PortPair make_pair(const CanPortOptions& oa = {}, const CanPortOptions& ob = {}) {
    const std::uint16_t pa = free_udp_port();
    const std::uint16_t pb = free_udp_port();
    auto a =
        bridge::open_can_port("udp:" + std::to_string(pa) + ":127.0.0.1:" + std::to_string(pb), oa);
    auto b =
        bridge::open_can_port("udp:" + std::to_string(pb) + ":127.0.0.1:" + std::to_string(pa), ob);
    return {std::move(a), std::move(b)};
  }
};

// Sets the interface's IFF_UP flag (SIOCSIFFLAGS: needs CAP_NET_ADMIN); returns 0 or the errno.
inline int set_link_up(const std::string& iface, bool up) {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return errno;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, iface.c_str(), IFNAMSIZ - 1);
  int err = 0;
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) != 0) {
    err = errno;
  } else {
    ifr.ifr_flags = static_cast<short>(up ? (ifr.ifr_flags | IFF_UP) : (ifr.ifr_flags & ~IFF_UP));
    if (::ioctl(fd, SIOCSIFFLAGS, &ifr) != 0) err = errno;
  }
  ::close(fd);
  return err;
}

struct SocketCanBackend {
  static constexpr const char* kName = "socketcan";
  static std::string iface() {
    const char* e = std::getenv("CAHSOR_TEST_CAN_IFACE");  // NOLINT(concurrency-mt-unsafe)
    return e != nullptr ? e : "vcan0";
  }
  static std::optional<std::string> unavailable() {
    if (!bridge::socketcan_available()) return "kernel has no AF_CAN (socket(PF_CAN) failed)";
    try {
      (void)bridge::open_can_port("socketcan:" + iface());
    } catch (const bridge::CanPortError& e) {
      return std::string("no usable ") + iface() + ": " + e.what();
    }
    return std::nullopt;
  }
  static PortPair make_pair(const CanPortOptions& oa = {}, const CanPortOptions& ob = {}) {
    return {bridge::open_can_port("socketcan:" + iface(), oa),
            bridge::open_can_port("socketcan:" + iface(), ob)};
  }
  // A CAN bus has no peer socket to close: the interface itself goes down (as when the adapter is
  // unplugged or `ip link set can0 down`). Setting the flag it already has tells whether we may.
  static std::optional<std::string> cannot_take_down() {
    if (const int err = set_link_up(iface(), true); err != 0) {
      return "socketcan: cannot set " + iface() +
             " down and up (SIOCSIFFLAGS: " + std::strerror(err) + "; needs CAP_NET_ADMIN)";
    }
    return std::nullopt;
  }
  static int take_down(PortPair&) {
    if (set_link_up(iface(), false) != 0) throw std::runtime_error("cannot set the link down");
    return ENETDOWN;
  }
  static void bring_back() { (void)set_link_up(iface(), true); }
};

// Brings the backend's link back at the end of a scope, whatever failed inside it.
template <typename Backend>
struct LinkRestorer {
  LinkRestorer() = default;
  LinkRestorer(const LinkRestorer&) = delete;
  LinkRestorer& operator=(const LinkRestorer&) = delete;
  ~LinkRestorer() { Backend::bring_back(); }
};

}  // namespace cahsor::test

// Skips (or fails with CAHSOR_REQUIRE_SOCKETCAN=1) when the backend cannot run here.
#define CAHSOR_REQUIRE_BACKEND(Backend)                                                   \
  do {                                                                                    \
    if (const auto why = Backend::unavailable()) {                                        \
      CAHSOR_SKIP("CAHSOR_REQUIRE_SOCKETCAN", std::string(Backend::kName) + ": " + *why); \
    }                                                                                     \
  } while (0)
