#pragma once
// The systemd side of sd_notify(3) for tests: a bound AF_UNIX datagram socket (file system or
// abstract "@" name) that an SdNotifier sends to; recv() takes one datagram without waiting.

#include <stddef.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <cstring>
#include <string>
#include <vector>

namespace cahsor::test {

struct FakeSystemd {
  int fd = -1;
  std::string name;
  explicit FakeSystemd(bool abstract, const std::string& tag = "") {
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd >= 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    const std::string base = "cahsor-test-notify-" + tag + std::to_string(getpid());
    name = abstract ? "@" + base : "/tmp/" + base;
    ::unlink(name.c_str());
    std::memcpy(a.sun_path, name.data(), name.size());
    socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    if (abstract)
      a.sun_path[0] = '\0';
    else
      len += 1;
    REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), len) == 0);
  }
  ~FakeSystemd() {
    ::close(fd);
    if (name[0] != '@') ::unlink(name.c_str());
  }
  FakeSystemd(const FakeSystemd&) = delete;
  FakeSystemd& operator=(const FakeSystemd&) = delete;
  std::string recv() {
    char buf[512];
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    return n < 0 ? std::string("(none)") : std::string(buf, static_cast<std::size_t>(n));
  }
  // Every datagram waiting, in order.
  std::vector<std::string> drain() {
    std::vector<std::string> out;
    for (std::string m = recv(); m != "(none)"; m = recv())
      out.push_back(m);
    return out;
  }
};

}  // namespace cahsor::test
