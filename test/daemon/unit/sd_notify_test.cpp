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
#include "fake_systemd.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
using cahsor::test::FakeSystemd;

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
