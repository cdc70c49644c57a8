// The gamepad source with its device absent: it retries on the back-off schedule and, like the
// serial sensors, builds its error text without allocating (the input thread is a hot thread).
#include <catch2/catch.hpp>

#include <string>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/human/gamepad.hpp"
#include "cahsor/daemon/alloc_counter.hpp"

using namespace cahsor;
using namespace std::chrono_literals;
namespace human = cahsor::bridge::human;

TEST_CASE("gamepad: an absent device is retried with back-off and never allocates") {
  ManualClock clock;
  human::GamepadConfig cfg;
  cfg.path = "/nonexistent/cahsor-test-js0";
  cfg.reopen_min = 100ms;
  cfg.reopen_max = 1s;
  human::GamepadSource pad(cfg, clock);
  // Every 10 ms of simulated time for 10 s: attempts at 0, 0.1, 0.3, 0.7, 1.5, then every 1 s.
  const std::uint64_t before = daemon::thread_allocations();
  for (int i = 0; i < 1000; ++i) {
    CHECK_FALSE(pad.poll(0).has_value());
    clock.advance(10ms);
  }
  const std::uint64_t allocations = daemon::thread_allocations() - before;
  CHECK(allocations == 0);
  CHECK(pad.state() == human::GamepadState::kLost);
  CHECK(pad.counters().open_failures == 13);
  CHECK(pad.counters().opens == 0);
  CHECK(pad.last_error() == "cannot open /nonexistent/cahsor-test-js0: No such file or directory");
}
