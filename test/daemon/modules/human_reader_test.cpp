// The human module (HumanReader::step) on a scripted input: each command reaches the human mailbox
// (control) and the human ring (telemetry); a poll without one changes nothing.
#include <catch2/catch.hpp>

#include <chrono>
#include <deque>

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
