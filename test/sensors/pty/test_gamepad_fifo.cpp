// Gamepad sources fed through FIFOs (the same read() path as /dev/input/js0 or eventN):
// events map to commands, partial events wait for the rest, and a vanished device releases the
// deadman and is reopened.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>

#include "cahsor/bridge/human/gamepad.hpp"
#include "pty_util.hpp"

using namespace cahsor;
using namespace cahsor::bridge::human;
using namespace std::chrono_literals;

namespace {

std::optional<HumanCommand> poll_for(GamepadSource& src, int tries = 200) {
  for (int i = 0; i < tries; ++i) {
    if (auto c = src.poll(20)) return c;
  }
  return std::nullopt;
}

template <typename E>
void put(int fd, const E& e, std::size_t from = 0, std::size_t n = sizeof(E)) {
  const auto* p = reinterpret_cast<const std::uint8_t*>(&e);
  REQUIRE(::write(fd, p + from, n) == static_cast<ssize_t>(n));
}

}  // namespace

TEST_CASE("gamepad fifo: joystick events become commands and unplug releases the deadman") {
  const std::string path = sensors_test::temp_dir("cahsor_js") + "/js0";
  ::unlink(path.c_str());
  REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
  GamepadConfig cfg;
  cfg.path = path;
  cfg.reopen_min = 10ms;
  cfg.republish_period = 1h;  // events only (the republish has its own case)
  GamepadSource src(cfg);
  CHECK_FALSE(src.poll(0));  // opens the FIFO (no writer yet)
  REQUIRE(src.state() == GamepadState::kOpen);
  int w = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(w >= 0);
  js_event e{};
  e.type = JS_EVENT_BUTTON;
  e.number = 4;
  e.value = 1;
  put(w, e);
  auto c = poll_for(src);
  REQUIRE(c);
  CHECK(c->enabled);
  CHECK(c->speed_mps == 0.0);
  // Half an event, then the rest: no command until it is whole.
  e.type = JS_EVENT_AXIS;
  e.number = 1;
  e.value = -32767;
  put(w, e, 0, 3);
  CHECK_FALSE(poll_for(src, 3));
  put(w, e, 3, sizeof e - 3);
  c = poll_for(src);
  REQUIRE(c);
  CHECK(c->speed_mps == Approx(1.5));
  CHECK(c->enabled);
  CHECK(src.counters().short_reads >= 1);
  CHECK(c->seq == 2);
  // The device goes away: one command with the deadman released, state lost.
  ::close(w);
  c = poll_for(src);
  REQUIRE(c);
  CHECK_FALSE(c->enabled);
  CHECK(c->speed_mps == 0.0);
  CHECK(src.state() == GamepadState::kLost);
  CHECK(src.counters().losses == 1);
  // Back again: reopened, events flow.
  for (int i = 0; i < 50 && src.state() != GamepadState::kOpen; ++i)
    src.poll(10);
  REQUIRE(src.state() == GamepadState::kOpen);
  w = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(w >= 0);
  e.type = JS_EVENT_BUTTON;
  e.number = 4;
  e.value = 1;
  put(w, e);
  c = poll_for(src);
  REQUIRE(c);
  CHECK(c->enabled);
  ::close(w);
  ::unlink(path.c_str());
}

TEST_CASE("gamepad fifo: evdev events with the configured ranges") {
  const std::string path = sensors_test::temp_dir("cahsor_ev") + "/event0";
  ::unlink(path.c_str());
  REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
  GamepadConfig cfg;
  cfg.path = path;
  cfg.api = GamepadApi::kEvdev;
  cfg.speed_axis = {ABS_Y, -1.0, 0, 255};
  cfg.steer_axis = {ABS_X, -1.0, 0, 255};
  cfg.deadman_button = BTN_SOUTH;
  cfg.deadband = 0.0;
  cfg.republish_period = 1h;  // events only
  GamepadSource src(cfg);
  src.poll(0);
  int w = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(w >= 0);
  input_event e{};
  e.type = EV_ABS;
  e.code = ABS_X;
  e.value = 0;  // full left
  put(w, e);
  e.type = EV_KEY;
  e.code = BTN_SOUTH;
  e.value = 1;
  put(w, e);
  e.type = EV_SYN;
  e.code = SYN_REPORT;
  e.value = 0;
  put(w, e);
  std::optional<HumanCommand> last;
  for (int i = 0; i < 20; ++i) {
    if (auto c = src.poll(20)) last = c;
    if (last && last->enabled) break;
  }
  REQUIRE(last);
  CHECK(last->enabled);
  CHECK(last->steer_rad == Approx(0.4));
  CHECK(src.counters().events == 3);
  ::close(w);
  ::unlink(path.c_str());
}

TEST_CASE("gamepad fifo: a missing device is lost with a reason, then found") {
  const std::string path = sensors_test::temp_dir("cahsor_js_missing") + "/js9";
  ::unlink(path.c_str());
  GamepadConfig cfg;
  cfg.path = path;
  cfg.reopen_min = 5ms;
  GamepadSource src(cfg);
  CHECK_FALSE(src.poll(0));
  CHECK(src.state() == GamepadState::kLost);
  CHECK(src.last_error().find(path) != std::string::npos);
  REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
  for (int i = 0; i < 100 && src.state() != GamepadState::kOpen; ++i)
    src.poll(5);
  CHECK(src.state() == GamepadState::kOpen);
  ::unlink(path.c_str());
}

TEST_CASE("Defect 5: a held deadman with a still stick is republished at the fixed rate") {
  const std::string path = sensors_test::temp_dir("cahsor_js") + "/js_hold";
  ::unlink(path.c_str());
  REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
  GamepadConfig cfg;
  cfg.path = path;
  cfg.republish_period = 20ms;
  ManualClock clock;
  GamepadSource src(cfg, clock);
  src.poll(0);
  REQUIRE(src.state() == GamepadState::kOpen);
  const int w = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(w >= 0);
  js_event e{};
  e.type = JS_EVENT_BUTTON;
  e.number = 4;
  e.value = 1;
  put(w, e);
  e.type = JS_EVENT_AXIS;
  e.number = 1;
  e.value = -16000;
  put(w, e);
  std::optional<HumanCommand> first;
  for (int i = 0; i < 50 && !(first && first->speed_mps != 0.0); ++i)
    if (auto c = src.poll(20)) first = c;
  REQUIRE(first);
  REQUIRE(first->enabled);
  // No event any more. Within a period: nothing; after it: the same state, stamped now.
  CHECK_FALSE(src.poll(0));
  for (int n = 1; n <= 5; ++n) {
    clock.advance(20ms);
    const auto c = src.poll(0);
    REQUIRE(c);
    CHECK(c->enabled);
    CHECK(c->speed_mps == first->speed_mps);
    CHECK(c->stamp == clock.now());
    CHECK(c->seq == first->seq + static_cast<std::uint64_t>(n));
  }
  CHECK(src.counters().republished == 5);
  // Unplugged: one release, then nothing more to republish.
  ::close(w);
  std::optional<HumanCommand> lost;
  for (int i = 0; i < 50 && !lost; ++i)
    lost = src.poll(20);
  REQUIRE(lost);
  CHECK_FALSE(lost->enabled);
  clock.advance(100ms);
  ::unlink(path.c_str());
  CHECK_FALSE(src.poll(0));
  CHECK(src.counters().republished == 5);
}
