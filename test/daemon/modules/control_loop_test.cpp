// The control thread's module (ControlLoop::step) on a ManualClock and an in-memory port: one
// ControlCore tick per absolute deadline of control.rate_hz, lateness and overruns reported to the
// runner, and the last frame on the way out.
#include <catch2/catch.hpp>

#include <chrono>

#include "cahsor/daemon/control_loop.hpp"
#include "fake_can_port.hpp"
#include "manual_pacer.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {

SupervisorConfig config() {
  SupervisorConfig c;
  c.imu.enabled = c.gps.enabled = c.camera.enabled = false;
  return c;
}

struct Bench {
  ManualClock clock;
  test::ManualPacer pacer{clock};
  test::FakeCanPort port;
  Channels ch;
  ControlCore core{config(), port, ch};
  MonoTime t0 = clock.now();
};

}  // namespace

TEST_CASE("ControlLoop: one tick per absolute deadline, on time") {
  Bench b;
  ControlLoop loop(b.core, 50.0, b.clock, b.pacer);
  for (int i = 1; i <= 5; ++i) {
    const LoopStep s = loop.step();
    CHECK(b.clock.now() == b.t0 + i * 20ms);
    CHECK(s.late_ns == 0);
    CHECK(s.overruns == 0);
    CHECK(s.progressed);
  }
  CHECK(b.core.counters().ticks == 5);
  CHECK(b.ch.ticks.load() == 5);
}

TEST_CASE("ControlLoop: a late wake-up is reported and an overrun skips to the next boundary") {
  Bench b;
  ControlLoop loop(b.core, 50.0, b.clock, b.pacer);
  loop.step();                     // at 20 ms
  b.clock.advance(47ms);           // the thread was away: 67 ms, deadline 40 ms missed
  const LoopStep s = loop.step();  // wakes at once, 27 ms late
  CHECK(s.late_ns == std::chrono::nanoseconds(27ms).count());
  CHECK(s.overruns == 1);  // the 60 ms deadline is behind too: skipped, next is 80 ms
  loop.step();
  CHECK(b.clock.now() == b.t0 + 80ms);
  CHECK(b.core.counters().ticks == 3);
}

TEST_CASE("ControlLoop: a hung thread sends no final frame; a silent daemon sends none either") {
  Bench b;
  ControlLoop loop(b.core, 50.0, b.clock, b.pacer);
  for (int i = 0; i < 3; ++i)
    loop.step();
  const std::size_t sent = b.port.sent.size();
  loop.finish(true);
  CHECK(b.port.sent.size() == sent);
  loop.finish(false);  // never enabled CAN control: nothing to end
  CHECK(b.port.sent.size() == sent);
}
