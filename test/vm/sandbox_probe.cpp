// cahsor-sandbox-probe: tries what cahsord.service must not allow (and what it must), and says
// what happened, one line a check. test/vm/systemd.sh runs it twice in the systemd guest: as root
// outside any unit (everything it tries works there: the checks can tell a sandbox from none) and
// as an ExecStartPre= of cahsord.service as installed, which runs under every setting of the unit.
//   cahsor-sandbox-probe --expect open|sandboxed --world-writable DIR --off-host IPV4
// --world-writable: a mode-1777 directory outside the state directory (root's permissions would
// not stop a dynamic user there; only a read-only file system does). --off-host: an address that
// is routed but not loopback (the guest gives it to a dummy interface). Exit status 1 when any
// outcome differs from --expect, 2 on bad arguments.
#include <arpa/inet.h>
#include <fcntl.h>
#include <linux/can.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace {

struct Outcome {
  bool allowed;
  int err;  // errno when denied
};

bool g_sandboxed = false;
int g_unexpected = 0;

// One line: the check, what happened, whether that is what --expect said.
void report(const char* check, Outcome got, bool allowed_when_sandboxed) {
  const bool expected = g_sandboxed ? allowed_when_sandboxed : true;
  const bool ok = got.allowed == expected;
  if (!ok) ++g_unexpected;
  std::printf("probe: %-36s %-7s %-16s %s\n", check, got.allowed ? "allowed" : "denied",
              got.allowed ? "" : strerrorname_np(got.err), ok ? "ok" : "UNEXPECTED");
}

Outcome write_file(const std::string& dir) {
  const std::string path = dir + "/cahsor-probe-" + std::to_string(::getpid());
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return {false, errno};
  ::close(fd);
  ::unlink(path.c_str());
  return {true, 0};
}

Outcome open_socket(int family, int type, int protocol) {
  const int fd = ::socket(family, type | SOCK_CLOEXEC, protocol);
  if (fd < 0) return {false, errno};
  ::close(fd);
  return {true, 0};
}

Outcome udp_send(const char* ipv4) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return {false, errno};
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(9);  // discard
  if (::inet_pton(AF_INET, ipv4, &to.sin_addr) != 1) {
    std::fprintf(stderr, "cahsor-sandbox-probe: '%s' is not an IPv4 address\n", ipv4);
    std::exit(2);
  }
  const char byte = 0;
  const bool sent =
      ::sendto(fd, &byte, 1, 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) == 1;
  const int err = errno;
  ::close(fd);
  return {sent, sent ? 0 : err};
}

// What LCM does (udpm, ttl=0): join the group, send to it, hear the datagram looped back. The
// looped-back datagram carries the source address the kernel chose, which is the host's own
// non-loopback address whenever it has one: IPAddressAllow= must let that in.
Outcome multicast_loop(const char* group, std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return {false, errno};
  const int one = 1;
  const unsigned char ttl = 0;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  ::setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  ip_mreq mreq{};
  ::inet_pton(AF_INET, group, &mreq.imr_multiaddr);
  int err = 0;
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0 ||
      ::setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
    err = errno;
  } else {
    a.sin_addr = mreq.imr_multiaddr;
    const char byte = 1;
    if (::sendto(fd, &byte, 1, 0, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 1) {
      err = errno;
    } else {
      pollfd p{fd, POLLIN, 0};
      if (::poll(&p, 1, 3000) != 1) err = ETIMEDOUT;  // bounds a wait; loopback takes < 1 ms
    }
  }
  ::close(fd);
  return {err == 0, err};
}

// A field of /proc/self/status ("NoNewPrivs", "CapEff"), as text.
std::string status_field(const std::string& name) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name + ":", 0) == 0) {
      const auto v = line.find_first_not_of(" \t", name.size() + 1);
      return v == std::string::npos ? "" : line.substr(v);
    }
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  std::string expect, world_writable, off_host;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--expect")
      expect = argv[i + 1];
    else if (a == "--world-writable")
      world_writable = argv[i + 1];
    else if (a == "--off-host")
      off_host = argv[i + 1];
  }
  if ((expect != "open" && expect != "sandboxed") || world_writable.empty() || off_host.empty()) {
    std::fprintf(stderr,
                 "usage: cahsor-sandbox-probe --expect open|sandboxed --world-writable DIR "
                 "--off-host IPV4\n");
    return 2;
  }
  g_sandboxed = expect == "sandboxed";
  std::printf("probe: as uid %d, expecting %s\n", static_cast<int>(::getuid()), expect.c_str());

  // Files: only the state directory is writable.
  if (const char* state = std::getenv("STATE_DIRECTORY")) {
    report("write $STATE_DIRECTORY", write_file(state), true);
  } else if (g_sandboxed) {
    std::printf("probe: $STATE_DIRECTORY is not set                          UNEXPECTED\n");
    ++g_unexpected;
  }
  report(("write " + world_writable).c_str(), write_file(world_writable), false);
  report("write /etc", write_file("/etc"), false);
  report("write /var/lib", write_file("/var/lib"), false);

  // Address families: CAN, UNIX, IPv4 to loopback and LCM's multicast; nothing else.
  report("socket AF_CAN raw", open_socket(AF_CAN, SOCK_RAW, CAN_RAW), true);
  report("socket AF_UNIX", open_socket(AF_UNIX, SOCK_DGRAM, 0), true);
  report("udp to 127.0.0.1", udp_send("127.0.0.1"), true);
  report("udp to 239.255.76.67 (LCM)", udp_send("239.255.76.67"), true);
  report("udp 239.255.76.67 looped back (LCM)", multicast_loop("239.255.76.67", 7699), true);
  report(("udp to " + off_host).c_str(), udp_send(off_host.c_str()), false);
  report("socket AF_INET6", open_socket(AF_INET6, SOCK_DGRAM, 0), false);
  report("socket AF_PACKET", open_socket(AF_PACKET, SOCK_DGRAM, 0), false);
  report("socket AF_NETLINK", open_socket(AF_NETLINK, SOCK_RAW, 0), false);

  // Privileges: none to gain, none held, not root.
  report("may gain privileges (NoNewPrivs 0)", {status_field("NoNewPrivs") == "0", EPERM}, false);
  report("holds capabilities (CapEff != 0)",
         {status_field("CapEff").find_first_not_of('0') != std::string::npos, EPERM}, false);
  report("runs as root", {::getuid() == 0, EPERM}, false);

  std::printf("probe: %d unexpected\n", g_unexpected);
  return g_unexpected == 0 ? 0 : 1;
}
