// The human module (HumanReader::step) on a scripted input: each command reaches the human mailbox
// (control) and the human ring (telemetry); a poll without one changes nothing.
#include <catch2/catch.hpp>

#include <fcntl.h>
#include <linux/joystick.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <deque>
#include <string>

#include "cahsor/daemon/human_reader.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {
struct ScriptedInput final : HumanInput {
  std::deque<std::optional<HumanCommand>> script;
  int last_timeout = -1;
  std::optional<HumanCommand> poll(int timeout_ms) override {
    last_timeout = timeout_ms;
    if (script.empty()) return std::nullopt;
    auto c = script.front();
    script.pop_front();
    return c;
  }
};
}  // namespace

TEST_CASE("HumanReader: commands go to the human mailbox and ring, nothing else does") {
  ScriptedInput in;
  Channels ch;
  HumanReader r(in, ch);
  HumanCommand a;
  a.stamp = MonoTime{5s};
  a.seq = 1;
  a.speed_mps = 0.5;
  a.enabled = true;
  HumanCommand b = a;
  b.seq = 2;
  b.enabled = false;
  in.script = {a, std::nullopt, b};
  CHECK(r.step(50));
  CHECK(in.last_timeout == 50);
  CHECK_FALSE(r.step(50));
  CHECK(r.step(50));
  CHECK(r.commands() == 2);
  HumanCommand h;
  REQUIRE(ch.human.read(h));
  CHECK(h.seq == 2);
  CHECK_FALSE(h.enabled);
  CHECK(ch.human.version() == 2);
  HumanCommand q;
  REQUIRE(ch.human_ring.try_pop(q));
  CHECK(q.seq == 1);
  REQUIRE(ch.human_ring.try_pop(q));
  CHECK(q.seq == 2);
  CHECK_FALSE(ch.human_ring.try_pop(q));
}

TEST_CASE("open_human_input: none for the RC source (CAN rx writes the human topic)") {
  DaemonConfig cfg;
  cfg.human.source = HumanSource::kRc;
  CHECK(open_human_input(cfg, std::nullopt, 1, SteadyClock::instance()) == nullptr);
}

TEST_CASE("open_human_input: the gamepad maps the configured autonomy button") {
  char dir[] = "/tmp/cahsor_hr_XXXXXX";
  REQUIRE(::mkdtemp(dir) != nullptr);
  const std::string path = std::string(dir) + "/js0";
  REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
  DaemonConfig cfg;
  cfg.human.source = HumanSource::kGamepad;
  cfg.human.gamepad_device = path;
  cfg.human.gamepad_autonomy_button = 7;  // autonomy.gamepad_button
  const auto in = open_human_input(cfg, std::nullopt, 1, SteadyClock::instance());
  REQUIRE(in != nullptr);
  CHECK_FALSE(in->poll(0));  // opens the FIFO
  const int w = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);
  REQUIRE(w >= 0);
  js_event e{};
  e.type = JS_EVENT_BUTTON;
  e.number = 7;
  e.value = 1;
  REQUIRE(::write(w, &e, sizeof e) == static_cast<ssize_t>(sizeof e));
  std::optional<HumanCommand> c;
  for (int i = 0; i < 200 && !c; ++i)
    c = in->poll(20);
  REQUIRE(c);
  CHECK(c->autonomy);
  CHECK_FALSE(c->enabled);
  ::close(w);
  ::unlink(path.c_str());
  ::rmdir(dir);
}
