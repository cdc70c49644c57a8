// Issue 14: one command gate for every source (the human and the planner), autonomous mode
// (engagement, takeover, a stale planner) and the learned filter's flags (filter fault, unknown
// terrain), on the simulated Hunter of rig.hpp.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "rig.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace cahsor::daemon::test;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

SupervisorConfig autonomy_config() {
  SupervisorConfig c = config();
  c.autonomy_enabled = true;
  c.planner_timeout = 250ms;
  c.no_representation_cap_mps = 0.5;
  c.unknown_terrain_cap_mps = 0.7;
  return c;
}

// A planner that has a course and asks for 1.2 m/s, slightly left.
struct AutoRig : Rig {
  explicit AutoRig(const SupervisorConfig& c = autonomy_config()) : Rig(c) {
    in.planner.engage = true;
    in.planner.command = Command{1.2, 0.1};
  }
  // The autonomy switch released, then pressed (one tick each).
  void flip() {
    in.autonomy_switch = false;
    step();
    in.autonomy_switch = true;
    step();
  }
  void to_autonomous() {
    to_active();
    flip();
    REQUIRE(sup.autonomous());
  }
  std::string autonomy_text() const { return std::string(last.autonomy.view()); }
};

}  // namespace

TEST_CASE("Issue 14: human and planner requests carry their source, stamp, command and engage") {
  HumanCommand h;
  h.stamp = MonoTime{3s};
  h.speed_mps = 0.4;
  h.steer_rad = -0.2;
  h.enabled = true;
  const CommandRequest q = human_request(h);
  CHECK(q.source == CommandSource::kHuman);
  CHECK(q.stamp == MonoTime{3s});
  CHECK(q.command.speed_mps == 0.4);
  CHECK(q.command.steer_rad == -0.2);
  CHECK(q.engage);
  h.enabled = false;
  CHECK_FALSE(human_request(h).engage);
  CHECK(std::string(to_string(CommandSource::kNone)) == "none");
  CHECK(std::string(to_string(CommandSource::kHuman)) == "human");
  CHECK(std::string(to_string(CommandSource::kPlanner)) == "planner");
}

TEST_CASE("Issue 14: the new flags' reason codes follow the flag bits contiguously") {
  for (std::size_t f = 0; f != kFlagCount; ++f)
    CHECK(static_cast<int>(flag_reason(static_cast<Flag>(f))) == 20 + static_cast<int>(f));
  CHECK(flag_reason(Flag::kFilterFault) == ReasonCode::kFilterFault);
  CHECK(flag_reason(Flag::kUnknownTerrain) == ReasonCode::kUnknownTerrain);
  CHECK(flag_reason(Flag::kPlannerStale) == ReasonCode::kPlannerStale);
  // The flag range ends before the state changes begin (supervisor_state_t.flags: code - 20).
  CHECK(static_cast<int>(ReasonCode::kPlannerStale) < static_cast<int>(ReasonCode::kBooted));
  CHECK(std::string(to_string(ReasonCode::kFilterFault)) == "filter_fault");
  CHECK(std::string(to_string(ReasonCode::kUnknownTerrain)) == "unknown_terrain");
  CHECK(std::string(to_string(ReasonCode::kPlannerStale)) == "planner_stale");
  CHECK(std::string(to_string(ReasonCode::kAutonomyEngaged)) == "autonomy_engaged");
  CHECK(std::string(to_string(ReasonCode::kAutonomyRefused)) == "autonomy_refused");
  CHECK(std::string(to_string(ReasonCode::kHumanTakeover)) == "human_takeover");
  const SupervisorConfig c = config();
  CHECK(Supervisor::action_for(Flag::kFilterFault, c) == Action::kSpeedLimit);
  CHECK(Supervisor::action_for(Flag::kUnknownTerrain, c) == Action::kSpeedLimit);
  CHECK(Supervisor::action_for(Flag::kPlannerStale, c) == Action::kControlledStop);
}

TEST_CASE("Issue 14: engaged, the human drives; the planner is ignored without autonomy") {
  AutoRig r;
  r.to_active();
  r.drive(0.6);
  CHECK(r.last.source == CommandSource::kHuman);
  CHECK_FALSE(r.last.autonomous);
  CHECK(r.last.filtered.speed_mps == 0.6);
  CHECK(r.car.v == Approx(0.6).margin(0.05));
  // Not engaged, nobody's command goes out.
  r.in.human.engage = false;
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  CHECK(r.last.source == CommandSource::kNone);
}

TEST_CASE("Issue 14, autonomy: needs the deadman held and a release -> press of the switch") {
  AutoRig r;
  r.to_ready();
  // The switch flipped in READY (deadman released) engages nothing.
  r.flip();
  CHECK(r.sup.state() == State::kReady);
  CHECK_FALSE(r.sup.autonomous());
  // Engaging with the switch already on: the human drives, the held switch is no edge.
  r.engage();
  REQUIRE(r.sup.state() == State::kActive);
  r.steps(20);
  CHECK_FALSE(r.sup.autonomous());
  CHECK(r.last.source == CommandSource::kHuman);
  CHECK(r.last.motion.speed_mps == 0.0);
  // Release -> press while engaged: the planner drives, through the same envelope.
  r.in.autonomy_switch = false;
  r.steps(3);
  r.in.autonomy_switch = true;
  r.step();
  CHECK(r.sup.autonomous());
  CHECK(r.last.autonomous);
  CHECK(r.last.autonomy.code == ReasonCode::kAutonomyEngaged);
  CHECK_THAT(r.autonomy_text(), StartsWith("autonomy engaged: switch released then pressed (60"));
  CHECK(r.last.source == CommandSource::kPlanner);
  CHECK(r.last.state == State::kActive);
  const double first = r.last.motion.speed_mps;
  CHECK(first > 0.0);
  CHECK(first <= 5.0 * 0.02 + 1e-9);  // max_accel per frame: the envelope ramps it
  r.steps(60);
  CHECK(r.last.autonomy.code == ReasonCode::kNone);  // one event, on the edge
  CHECK(r.last.filtered.speed_mps == 1.2);
  CHECK(r.last.motion.steer_rad == Approx(0.1));
  CHECK(r.car.v == Approx(1.2).margin(0.05));
}

TEST_CASE("Issue 14, autonomy: a switch edge made in FAULT, WAITING or a stop is forgotten") {
  AutoRig r;
  r.to_active();
  r.drive(0.5);
  r.in.stalled_threads = 1;  // controlled stop
  r.in.human.command.speed_mps = 0.0;
  r.step();
  REQUIRE(r.sup.state() == State::kControlledStop);
  r.flip();  // release -> press during the stop, then held
  r.in.stalled_threads = 0;
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  r.engage();
  REQUIRE(r.sup.state() == State::kActive);
  r.steps(50);
  CHECK_FALSE(r.sup.autonomous());
  // In FAULT likewise.
  r.in.vehicle.error_code = 0x0008;
  r.step();
  REQUIRE(r.sup.state() == State::kFault);
  r.flip();
  r.in.vehicle.error_code = 0;
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  r.engage();
  REQUIRE(r.sup.state() == State::kActive);
  r.steps(50);
  CHECK_FALSE(r.sup.autonomous());
  CHECK(r.last.source == CommandSource::kHuman);
}

TEST_CASE("Issue 14, autonomy: a stick beyond the deadband takes over at once") {
  AutoRig r;
  r.to_autonomous();
  r.steps(30);
  REQUIRE(r.last.source == CommandSource::kPlanner);
  // The human pulls back: that very tick the human's command is used.
  r.in.human.command.speed_mps = 0.3;
  r.step();
  CHECK_FALSE(r.sup.autonomous());
  CHECK_FALSE(r.last.autonomous);
  CHECK(r.last.autonomy.code == ReasonCode::kHumanTakeover);
  CHECK_THAT(r.autonomy_text(), StartsWith("human takeover: stick at 0.30 m/s"));
  CHECK(r.last.source == CommandSource::kHuman);
  CHECK(r.last.filtered.speed_mps == 0.3);
  CHECK(r.last.state == State::kActive);  // still engaged: the human drives on
  // Stick centred again, switch still on: the human keeps it until a new edge.
  r.in.human.command.speed_mps = 0.0;
  r.steps(30);
  CHECK_FALSE(r.sup.autonomous());
  CHECK(r.last.filtered.speed_mps == 0.0);
  r.flip();
  CHECK(r.sup.autonomous());
  // Steering alone is a takeover too.
  r.in.human.command.steer_rad = -0.05;
  r.step();
  CHECK_FALSE(r.sup.autonomous());
  CHECK(r.last.autonomy.code == ReasonCode::kHumanTakeover);
  CHECK(r.last.filtered.steer_rad == -0.05);
}

TEST_CASE("Issue 14, autonomy: releasing the switch hands back; releasing the deadman stops") {
  AutoRig r;
  r.to_autonomous();
  r.steps(30);
  r.in.autonomy_switch = false;
  r.step();
  CHECK_FALSE(r.sup.autonomous());
  CHECK_THAT(r.autonomy_text(), Contains("autonomy switch released"));
  CHECK(r.last.source == CommandSource::kHuman);
  CHECK(r.last.filtered.speed_mps == 0.0);  // the human's centred stick
  r.in.autonomy_switch = true;              // pressed again: an edge
  r.step();
  REQUIRE(r.sup.autonomous());
  r.steps(30);
  r.in.human.engage = false;  // deadman released while autonomous
  r.step();
  CHECK(r.sup.state() == State::kControlledStop);
  CHECK(r.last.transition.code == ReasonCode::kDisengage);
  CHECK_FALSE(r.sup.autonomous());
  CHECK(r.last.source == CommandSource::kNone);
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  CHECK(std::abs(r.car.v) < 0.05);
}

TEST_CASE("Issue 14, autonomy: a planner that goes stale stops the vehicle under control") {
  AutoRig r;
  r.to_autonomous();
  r.steps(60);
  REQUIRE(r.car.v > 1.0);
  r.planner_live = false;
  r.steps(12);  // 240 ms: still within planner_timeout
  CHECK(r.sup.autonomous());
  CHECK_FALSE(r.sup.detect(r.in).has(Flag::kPlannerStale));
  r.step();
  CHECK(r.last.flags & flag_bit(Flag::kPlannerStale));
  CHECK(r.sup.state() == State::kControlledStop);
  CHECK(r.last.transition.code == ReasonCode::kPlannerStale);
  CHECK_THAT(std::string(r.last.transition.view()), StartsWith("planner command stale: 2"));
  CHECK_FALSE(r.sup.autonomous());
  // The stop ramps down at stop_decel and reaches standstill; the flag goes with autonomy.
  REQUIRE(r.until([&] { return r.sup.state() == State::kReady; }));
  CHECK(std::abs(r.car.v) < 0.05);
  CHECK_FALSE(r.last.flags & flag_bit(Flag::kPlannerStale));
  // A stale planner means nothing while the human drives.
  r.engage();
  REQUIRE(r.sup.state() == State::kActive);
  r.drive(0.5);
  CHECK(r.sup.state() == State::kActive);
  CHECK_FALSE(r.last.flags & flag_bit(Flag::kPlannerStale));
}

TEST_CASE("Issue 14, autonomy: a stale planner never engages; each refusal needs a new edge") {
  AutoRig r;
  r.planner_live = false;  // never received
  r.to_active();
  r.flip();
  CHECK_FALSE(r.sup.autonomous());
  CHECK(r.last.autonomy.code == ReasonCode::kAutonomyRefused);
  CHECK_THAT(r.autonomy_text(), StartsWith("autonomy refused: no planner command received yet"));
  // The planner comes back with the switch still held: no engagement without a new edge.
  r.planner_live = true;
  r.steps(20);
  CHECK_FALSE(r.sup.autonomous());
  // A planner that stopped 300 ms ago is refused, with its age.
  r.planner_live = false;
  r.steps(15);
  r.flip();
  CHECK_FALSE(r.sup.autonomous());
  CHECK_THAT(r.autonomy_text(), StartsWith("autonomy refused: planner command stale: 3"));
  r.steps(100);
  CHECK_FALSE(r.sup.autonomous());
  CHECK(r.last.source == CommandSource::kHuman);
  // Fresh, but without a course.
  r.planner_live = true;
  r.in.planner.engage = false;
  r.flip();
  CHECK_FALSE(r.sup.autonomous());
  CHECK_THAT(r.autonomy_text(), Contains("the planner has no course"));
  // Fresh with a course, but the human holds a stick.
  r.in.planner.engage = true;
  r.in.human.command.steer_rad = 0.1;
  r.flip();
  CHECK_FALSE(r.sup.autonomous());
  CHECK_THAT(r.autonomy_text(), Contains("sticks not centred"));
  r.in.human.command.steer_rad = 0.0;
  r.in.human.command.speed_mps = 0.2;
  r.flip();
  CHECK_FALSE(r.sup.autonomous());
  CHECK_THAT(r.autonomy_text(), Contains("sticks not centred (0.20 m/s"));
  r.in.human.command.speed_mps = 0.0;
  r.flip();
  CHECK(r.sup.autonomous());
}

TEST_CASE("Issue 14, autonomy: off by configuration, no switch engages it") {
  SupervisorConfig c = autonomy_config();
  c.autonomy_enabled = false;
  AutoRig r(c);
  r.to_active();
  r.flip();
  CHECK_FALSE(r.sup.autonomous());
  CHECK_THAT(r.autonomy_text(), Contains("autonomy.enabled is off"));
  CHECK(r.last.source == CommandSource::kHuman);
}

TEST_CASE("Issue 14, autonomy: a degradation caps the planner and keeps autonomy") {
  AutoRig r;
  r.to_autonomous();
  r.steps(60);
  r.novelty_high = true;
  r.step();
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.sup.autonomous());
  r.steps(100);
  CHECK(r.last.source == CommandSource::kPlanner);
  CHECK(r.last.speed_cap_mps == 0.7);
  CHECK(r.car.v == Approx(0.7).margin(0.05));
  r.novelty_high = false;
  CHECK(r.until([&] { return r.sup.state() == State::kActive; }, 60));  // after the hold
  CHECK(r.sup.autonomous());
}

TEST_CASE("Issue 14: a filter fault limits speed at the no-representation cap, envelope only") {
  struct Halve final : CommandFilter {
    const char* name() const noexcept override { return "halve"; }
    Command filter(const Command& d, const FilterContext&, ClampReasons&) noexcept override {
      ++calls;
      return {d.speed_mps / 2, d.steer_rad};
    }
    void reset(const Command&) noexcept override {}
    int calls = 0;
  } halve;
  CommandFilter* const chain[] = {&halve};
  AutoRig r;
  r.sup.set_filters(chain);
  r.to_active();
  r.drive(1.6, 60);
  REQUIRE(r.last.filtered.speed_mps == Approx(0.8));
  r.in.filter_fault = Reason::make(ReasonCode::kNone, "heads returned NaN");
  r.in.filter_fault.code = ReasonCode::kFilterFault;
  r.step();
  CHECK(r.last.flags & flag_bit(Flag::kFilterFault));
  CHECK(r.last.active.contains(ReasonCode::kFilterFault));
  CHECK(r.last.action == Action::kSpeedLimit);
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.last.speed_cap_mps == 0.5);
  // The filter still runs (it reports its own recovery), but its output is not used.
  const int calls = halve.calls;
  r.steps(60);
  CHECK(halve.calls == calls + 60);
  CHECK(r.last.filtered.speed_mps == 1.6);
  CHECK(r.last.motion.speed_mps == Approx(0.5));
  CHECK(r.car.v == Approx(0.5).margin(0.05));
  // Healthy again: the filter's command, uncapped.
  r.in.filter_fault = Reason{};
  r.steps(60);
  CHECK(r.sup.state() == State::kActive);
  CHECK(r.last.filtered.speed_mps == Approx(0.8));
  CHECK(r.car.v == Approx(0.8).margin(0.05));
}

TEST_CASE("Issue 14: unknown terrain limits speed at the unknown-terrain cap") {
  AutoRig r;
  r.to_active();
  r.drive(1.6, 60);
  r.novelty_high = true;
  r.step();
  CHECK(r.last.flags & flag_bit(Flag::kUnknownTerrain));
  CHECK_THAT(std::string(r.last.active[0].view()), StartsWith("terrain novelty high: cap 0.70"));
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.last.speed_cap_mps == 0.7);
  r.steps(60);
  CHECK(r.car.v == Approx(0.7).margin(0.05));
  CHECK(r.last.clamps.contains(ReasonCode::kClampSpeedCap));
  // The tighter of two caps wins.
  r.in.filter_fault = Reason::make(ReasonCode::kFilterFault, "model not loaded");
  r.step();
  CHECK(r.last.speed_cap_mps == 0.5);
  r.in.filter_fault = Reason{};
  r.novelty_high = false;
  CHECK(r.until([&] { return r.sup.state() == State::kActive; }, 60));  // after the hold
  CHECK(r.last.speed_cap_mps == 2.0);
}

TEST_CASE(
    "Issue 14: the unknown-terrain cap is held for unknown_terrain_hold after the novelty was "
    "last high (a novelty flickering at its threshold does not toggle it)") {
  auto flicker = [](AutoRig& r) {
    r.to_active();
    r.drive(1.6, 60);
    const std::uint64_t before = r.sup.transitions();
    for (int i = 0; i < 100; ++i) {  // 2 s: above the threshold every other tick
      r.novelty_high = i % 2 == 0;
      r.step();
    }
    return r.sup.transitions() - before;
  };
  SupervisorConfig c = autonomy_config();
  REQUIRE(c.unknown_terrain_hold == 1s);  // the default
  AutoRig r(c);
  const std::uint64_t held = flicker(r);
  CHECK(held == 1);  // once into DEGRADED, and it stays there
  CHECK(r.sup.state() == State::kDegraded);
  CHECK(r.car.v == Approx(0.7).margin(0.05));
  // Low since the last tick: still held until 1 s after the last high tick, then released.
  const MonoTime last_high = r.in.novelty_high_t;
  r.novelty_high = false;
  REQUIRE(r.until([&] { return r.sup.state() == State::kActive; }, 100));
  CHECK(r.in.now - last_high > 1s);
  CHECK(r.in.now - last_high <= 1s + 20ms);
  // Without the hold every flip is a state change.
  c.unknown_terrain_hold = 0s;
  AutoRig r0(c);
  CHECK(flicker(r0) >= 90);
}
