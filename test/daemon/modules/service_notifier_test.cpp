// The supervisor thread's module (ServiceNotifier::step) against a fake notify socket on a
// ManualClock: WATCHDOG=1 only while every critical thread progresses, READY=1 only once the
// supervisor left BOOT / WAITING_FOR_SENSORS (EXTEND_TIMEOUT_USEC= before), STATUS= per state
// change, and the stalled mask for the control thread.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>

#include "cahsor/daemon/service_notifier.hpp"
#include "fake_systemd.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {

struct Bench {
  test::FakeSystemd systemd{true, "notifier-"};
  SdNotifier sd{systemd.name, 2s};  // check period 500 ms
  Channels ch;
  ThreadSlot* control = ch.health.add("control", true);
  ThreadSlot* telemetry = ch.health.add("telemetry", false);
  MonoTime start{100s};
  MonoTime now = start;
  std::unique_ptr<ServiceNotifier> n;
  Bench() {
    n = std::make_unique<ServiceNotifier>(ServiceNotifierConfig{300ms, 50.0, "udp:1:127.0.0.1:2"},
                                          sd, ch, start);
  }
  // Steps every 20 ms for `d`, the control thread progressing when `alive`.
  void run(Duration d, bool alive = true) {
    for (const MonoTime end = now + d; now < end;) {
      now += 20ms;
      if (alive) control->progress(now);
      n->step(now);
    }
  }
  void state(State s) { ch.state.store(static_cast<std::int8_t>(s)); }
  static bool has(const std::vector<std::string>& m, const std::string& s) {
    return std::find(m.begin(), m.end(), s) != m.end();
  }
};

}  // namespace

TEST_CASE("ServiceNotifier: READY=1 waits for the supervisor; WATCHDOG=1 while threads progress") {
  Bench b;
  CHECK(b.n->check_period() == 500ms);
  b.state(State::kWaitingForSensors);
  b.run(2s);
  auto m = b.systemd.drain();
  CHECK(Bench::has(m, "STATUS=waiting_for_sensors, control 50 Hz, CAN udp:1:127.0.0.1:2"));
  CHECK(Bench::has(m, "EXTEND_TIMEOUT_USEC=2000000"));
  CHECK_FALSE(Bench::has(m, "READY=1"));
  CHECK(Bench::has(m, "WATCHDOG=1"));
  CHECK(b.n->watchdog_ok());
  CHECK_FALSE(b.n->ready_sent());

  b.state(State::kReady);
  b.run(1s);
  m = b.systemd.drain();
  CHECK(Bench::has(m, "READY=1"));
  CHECK(b.n->ready_sent());
  CHECK(std::count(m.begin(), m.end(), "READY=1") == 1);
  const std::uint64_t pings = b.n->pings();
  CHECK(pings >= 4);
  b.run(1s);
  CHECK_FALSE(Bench::has(b.systemd.drain(), "READY=1"));  // once
  CHECK(b.n->pings() > pings);
}

TEST_CASE("ServiceNotifier: a stalled critical thread withholds WATCHDOG=1 and sets the mask") {
  Bench b;
  b.state(State::kActive);
  b.run(1s);
  CHECK(b.ch.stalled.load() == 0);
  b.systemd.drain();
  const std::uint64_t pings = b.n->pings();
  b.run(2s, false);                  // the control thread stops making progress
  CHECK(b.ch.stalled.load() == 1U);  // bit 0: control
  CHECK_FALSE(b.n->watchdog_ok());
  CHECK(b.n->pings() == pings);
  CHECK_FALSE(Bench::has(b.systemd.drain(), "WATCHDOG=1"));
  b.run(2s);  // progressing again
  CHECK(b.ch.stalled.load() == 0);
  CHECK(b.n->watchdog_ok());
  CHECK(Bench::has(b.systemd.drain(), "WATCHDOG=1"));
}

TEST_CASE("ServiceNotifier: a thread that never started its loop stalls from the start") {
  Bench b;
  b.state(State::kBoot);
  b.now += 200ms;
  b.n->step(b.now);
  CHECK(b.ch.stalled.load() == 0);
  b.now += 200ms;  // 400 ms > 300 ms since start
  b.n->step(b.now);
  CHECK(b.ch.stalled.load() == 1U);
}

TEST_CASE("ServiceNotifier: STATUS= once per state change") {
  Bench b;
  b.state(State::kBoot);
  b.run(100ms);
  b.state(State::kReady);
  b.run(100ms);
  b.state(State::kActive);
  b.run(100ms);
  const auto m = b.systemd.drain();
  const auto statuses = std::count_if(
      m.begin(), m.end(), [](const std::string& s) { return s.starts_with("STATUS="); });
  CHECK(statuses == 3);
  CHECK(Bench::has(m, "STATUS=active, control 50 Hz, CAN udp:1:127.0.0.1:2"));
}
