// sd_notify against a fake notify socket, and the watchdog gate / stall detection.
#include <catch2/catch.hpp>

#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <string>

#include "cahsor/daemon/health.hpp"
#include "cahsor/daemon/sd_notify.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {
// The systemd side: a bound datagram socket (file system or abstract name).
struct FakeSystemd {
  int fd = -1;
  std::string name;
  explicit FakeSystemd(bool abstract) {
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    REQUIRE(fd >= 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    name = abstract ? "@cahsor-test-notify-" + std::to_string(getpid())
                    : "/tmp/cahsor-test-notify-" + std::to_string(getpid());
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
  std::string recv() {
    char buf[512];
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    return n < 0 ? std::string("(none)") : std::string(buf, static_cast<std::size_t>(n));
  }
};
}  // namespace

TEST_CASE("sd_notify: datagrams reach a file-system notify socket") {
  FakeSystemd sd(false);
  SdNotifier n(sd.name, 2s);
  CHECK(n.enabled());
  CHECK(n.ready());
  CHECK(sd.recv() == "READY=1");
  CHECK(n.status("active, 50 Hz"));
  CHECK(sd.recv() == "STATUS=active, 50 Hz");
  CHECK(n.watchdog());
  CHECK(sd.recv() == "WATCHDOG=1");
  CHECK(n.stopping());
  CHECK(sd.recv() == "STOPPING=1");
  CHECK(sd.recv() == "(none)");
}

TEST_CASE("sd_notify: abstract-namespace socket (@name)") {
  FakeSystemd sd(true);
  SdNotifier n(sd.name, 0s);
  CHECK(n.ready());
  CHECK(sd.recv() == "READY=1");
}

TEST_CASE("sd_notify: environment parsing") {
  FakeSystemd sd(false);
  ::setenv("NOTIFY_SOCKET", sd.name.c_str(), 1);
  ::setenv("WATCHDOG_USEC", "3000000", 1);
  ::setenv("WATCHDOG_PID", std::to_string(getpid()).c_str(), 1);
  {
    SdNotifier n = SdNotifier::from_environment();
    CHECK(n.enabled());
    CHECK(n.watchdog_interval() == 3s);
    CHECK(n.ready());
    CHECK(sd.recv() == "READY=1");
  }
  ::setenv("WATCHDOG_PID", "1", 1);  // someone else's watchdog
  CHECK(SdNotifier::from_environment().watchdog_interval() == 0s);
  ::setenv("WATCHDOG_USEC", "soon", 1);
  ::unsetenv("WATCHDOG_PID");
  {
    SdNotifier n = SdNotifier::from_environment();
    CHECK(n.watchdog_interval() == 0s);
    CHECK(n.error() == "WATCHDOG_USEC='soon' is not a positive integer");
  }
  ::unsetenv("NOTIFY_SOCKET");
  ::unsetenv("WATCHDOG_USEC");
  SdNotifier off = SdNotifier::from_environment();
  CHECK_FALSE(off.enabled());
  CHECK(off.ready());  // a no-op outside systemd
}

TEST_CASE("sd_notify: a notify socket nobody reads never blocks the sender") {
  FakeSystemd sd(false);
  SdNotifier n(sd.name, 1s);
  int failed = 0;
  for (int i = 0; i < 5000; ++i)
    failed += n.watchdog() ? 0 : 1;  // fills the receive buffer
  CHECK(failed > 0);
  CHECK(n.error().find("Resource temporarily unavailable") != std::string::npos);
  CHECK(sd.recv() == "WATCHDOG=1");
}

TEST_CASE("sd_notify: a vanished socket is reported, not fatal") {
  SdNotifier n("/tmp/cahsor-no-such-notify-socket", 1s);
  CHECK_FALSE(n.watchdog());
  CHECK(n.error().find("sendto(/tmp/cahsor-no-such-notify-socket)") == 0);
}
