// The supervisor's limits at exactly their boundary and one step beyond (freshness, grace and
// hold times, the blocked-queue streak, standstill), the reason every flag carries, which reason
// wins among flags of equal severity, and what the CommandFilter stage is told. Found by the
// mutation gate (tools/mutate-safety): each case fails for a mutant that the scenario tests let
// through.
#include <catch2/catch.hpp>

#include <cstdio>
#include <string>

#include "rig.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace cahsor::daemon::test;
using namespace std::chrono_literals;
using Catch::Matchers::StartsWith;
namespace hunter = cahsor::bridge::hunter;

TEST_CASE("Boundaries: a sample exactly its timeout old is fresh, one nanosecond more is not") {
  Rig r;
  r.to_ready();  // every input fresh at r.in.now
  SupervisorInputs in = r.in;
  in.sensors.imu = in.now - 50ms;  // the IMU timeout
  CHECK_FALSE(r.sup.detect(in).has(Flag::kImuStale));
  in.sensors.imu = in.now - 50ms - 1ns;
  CHECK(r.sup.detect(in).has(Flag::kImuStale));
  in = r.in;
  in.vehicle.foreign_command_t = in.now - 1s;  // foreign_command_hold
  CHECK(r.sup.detect(in).has(Flag::kForeignCommander));
  in.vehicle.foreign_command_t = in.now - 1s - 1ns;
  CHECK_FALSE(r.sup.detect(in).has(Flag::kForeignCommander));
}

TEST_CASE("Boundaries: a stale RC human names the rolling count only while its fault is fresh") {
  Rig r;
  r.to_ready();  // every input fresh at r.in.now
  SupervisorInputs in = r.in;
  in.human.stamp = in.now - 200ms;
  const auto why = [&] { return std::string(r.sup.detect(in).reasons[0].view()); };
  CHECK_THAT(why(), StartsWith("human input stale: 200.0 ms > 100.0 ms"));
  in.vehicle.rc_count.last_fault = CountFault::kJumped;
  in.vehicle.rc_count.last_count = 9;
  in.vehicle.rc_count.last_bad_t = in.now - 100ms;  // human_timeout: still fresh
  CHECK_THAT(why(), StartsWith("RC 0x241 rolling count jumped at 9: human input stale"));
  in.vehicle.rc_count.last_bad_t = in.now - 100ms - 1ns;
  CHECK_THAT(why(), StartsWith("human input stale"));
  // Another human source never blames the RC count, fresh or not.
  SupervisorConfig c = config();
  c.human_source = HumanSource::kGamepad;
  Rig g(c);
  g.to_ready();
  SupervisorInputs gin = g.in;
  gin.human.stamp = gin.now - 200ms;
  gin.vehicle.rc_count = in.vehicle.rc_count;
  gin.vehicle.rc_count.last_bad_t = gin.now;
  CHECK_THAT(std::string(g.sup.detect(gin).reasons[0].view()), StartsWith("human input stale"));
}

TEST_CASE("Boundaries: the RC link-lost bit counts only while 0x211 is fresh") {
  Rig r;
  r.to_ready();  // every input fresh at r.in.now
  SupervisorInputs in = r.in;
  in.vehicle.error_code = hunter::kSeErrRcCommLost;
  CHECK(r.sup.detect(in).has(Flag::kHumanStale));
  in.vehicle.system_t = in.now - 600ms;  // an old 0x211 says nothing about the link now
  const Detection d = r.sup.detect(in);
  CHECK_FALSE(d.has(Flag::kHumanStale));
  CHECK(d.has(Flag::kFeedbackLost));
}

TEST_CASE("Boundaries: the transmit queue escalates at exactly tx_block_limit frames") {
  Rig r;
  r.to_ready();  // every input fresh at r.in.now
  SupervisorInputs in = r.in;
  in.tx.blocked_streak = 4;
  CHECK_FALSE(r.sup.detect(in).has(Flag::kCanTxBlocked));
  in.tx.blocked_streak = 5;
  CHECK(r.sup.detect(in).has(Flag::kCanTxBlocked));
}

TEST_CASE("Boundaries: a refusal reported with another code is still TX_REFUSED's reason") {
  Rig r;
  r.to_ready();  // every input fresh at r.in.now
  SupervisorInputs in = r.in;
  in.tx.refused = Reason::make(ReasonCode::kClampSpeed, "refused by a check with its own code");
  const Detection d = r.sup.detect(in);
  CHECK(d.has(Flag::kTxRefused));
  REQUIRE(d.reasons.size() == 1);
  CHECK(d.reasons[0].code == ReasonCode::kTxRefused);
  CHECK(d.reasons[0].view() == "refused by a check with its own code");
  r.in.tx.refused = in.tx.refused;
  const TickResult t = r.step();
  CHECK(t.state == State::kFault);
  CHECK(t.transition.code == ReasonCode::kTxRefused);
}

TEST_CASE("Boundaries: not in CAN mode is flagged only after exactly mode_grace") {
  Rig r;
  r.car.accepts_enable = false;
  r.step();
  r.step();  // READY: the first 0x421 decided now
  REQUIRE(r.sup.state() == State::kReady);
  r.steps(50);  // exactly 1 s later
  CHECK_FALSE(r.last.active.contains(ReasonCode::kVehicleNotCanMode));
  r.step();
  CHECK(r.last.active.contains(ReasonCode::kVehicleNotCanMode));
}

TEST_CASE("Boundaries: reasons follow flag order; among equal actions the first flag's wins") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.driver_state[0] = hunter::kDriverOverCurrent;  // detected before the thread stall
  r.in.stalled_threads = 1;                                   // both stop under control
  const TickResult t = r.step();
  CHECK(t.state == State::kControlledStop);
  CHECK(t.transition.code == ReasonCode::kThreadStall);
  REQUIRE(t.active.size() == 2);
  CHECK(t.active[0].code == ReasonCode::kThreadStall);
  CHECK(t.active[1].code == ReasonCode::kDriverFault);
  // In READY the same rule picks the reason of the fall back to WAITING.
  Rig w;
  w.to_ready();
  w.in.bus_state = bridge::BusState::kErrorPassive;
  w.in.stalled_threads = 1;
  CHECK(w.step().transition.code == ReasonCode::kBusErrorPassive);
}

TEST_CASE("Boundaries: missing feedback is the reason to wait even when a sensor is missing too") {
  Rig r;
  r.vehicle_live = false;
  r.imu_live = false;
  r.steps(3);
  CHECK(r.sup.state() == State::kWaitingForSensors);
  CHECK(r.sup.detect(r.in).not_ready.view() == "no vehicle feedback yet");
}

TEST_CASE("Boundaries: configured speed limits apply only while their flag is set") {
  SupervisorConfig c = config();
  c.gps_stale_cap_mps = 0.7;
  c.driver_fault_action = Action::kSpeedLimit;
  c.bms_alarm_action = Action::kSpeedLimit;
  Rig r(c);
  r.to_active();
  r.drive(1.5);
  CHECK(r.last.speed_cap_mps == Approx(2.0));
  CHECK(r.last.motion.speed_mps == Approx(1.5));
  // GPS loss that only warns never caps.
  Rig w;
  w.to_active();
  w.gps_live = false;
  w.steps(30);
  REQUIRE(w.last.active.contains(ReasonCode::kGpsStale));
  CHECK(w.last.speed_cap_mps == Approx(2.0));
}

TEST_CASE("Boundaries: no IMU configured and the camera stale is no representation, capped") {
  SupervisorConfig c = config();
  c.imu.enabled = false;
  Rig r(c);
  r.to_active();
  r.camera_live = false;
  r.steps(16);
  CHECK(r.last.representation == Representation::kNone);
  CHECK(r.last.speed_cap_mps == Approx(0.5));  // no_representation_cap, under the camera's 0.8
  // Neither configured at all: no learned representation, but no sensor lost either.
  c.camera.enabled = false;
  Rig n(c);
  n.to_active();
  CHECK(n.last.representation == Representation::kNone);
  CHECK(n.last.speed_cap_mps == Approx(2.0));
}

TEST_CASE("Boundaries: a measured speed of exactly standstill_mps is not standstill") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.car.follow = false;
  r.in.human.engage = false;
  r.steps(40);
  REQUIRE(r.sup.state() == State::kControlledStop);
  r.car.v = 0.05;
  r.steps(3);
  CHECK(r.sup.state() == State::kControlledStop);
  r.car.v = 0.0499;
  r.step();
  CHECK(r.sup.state() == State::kReady);
}

TEST_CASE("Boundaries: state_since is the time of the last transition") {
  Rig r;
  r.to_active();
  const MonoTime engaged_at = r.clock.now();
  CHECK(r.sup.state_since() == engaged_at);
  r.steps(10);
  CHECK(r.sup.state_since() == engaged_at);
  r.in.human.engage = false;
  r.step();
  CHECK(r.sup.state_since() == r.clock.now());
}

TEST_CASE("Boundaries: every FAULT holds for fault_clear_hold, the second one too") {
  Rig r;
  r.to_ready();  // every input fresh at r.in.now
  for (int episode = 0; episode < 2; ++episode) {
    r.steps(5);
    REQUIRE(r.sup.state() == State::kReady);
    r.in.bus_state = bridge::BusState::kBusOff;  // one tick
    r.step();
    REQUIRE(r.sup.state() == State::kFault);
    r.in.bus_state = bridge::BusState::kErrorActive;
    r.steps(50);  // the hold starts on the first clear tick
    CHECK(r.sup.state() == State::kFault);
    r.step();
    CHECK(r.sup.state() == State::kWaitingForSensors);
    r.step();
  }
}

TEST_CASE("Boundaries: the CommandFilter stage is told the time, period, cap, representation") {
  struct Recorder final : CommandFilter {
    FilterContext seen;
    const char* name() const noexcept override { return "recorder"; }
    Command filter(const Command& d, const FilterContext& c, ClampReasons&) noexcept override {
      seen = c;
      return d;
    }
    void reset(const Command&) noexcept override {}
  } rec;
  CommandFilter* const chain[] = {&rec};
  SupervisorConfig c = config();
  c.control_period_s = 0.01;  // not the FilterContext default
  Rig r(c);
  r.sup.set_filters(chain);
  r.to_active();
  r.camera_live = false;
  r.steps(16);
  REQUIRE(r.sup.state() == State::kDegraded);
  CHECK(rec.seen.now == r.in.now);
  CHECK(rec.seen.dt_s == 0.01);
  CHECK(rec.seen.speed_cap_mps == Approx(0.8));
  CHECK(rec.seen.representation == Representation::kI);
  CHECK(rec.seen.vehicle == &r.in.vehicle);
  CHECK(rec.seen.representation_data == nullptr);
  CHECK_FALSE(rec.seen.stopping);
}

TEST_CASE("Boundaries: filters get the representation data and every command that went out") {
  struct Recorder final : CommandFilter {
    const RepresentationTopic* data = nullptr;
    Command last_sent{-9.0, -9.0};
    int sent_count = 0;
    const char* name() const noexcept override { return "recorder"; }
    Command filter(const Command& d, const FilterContext& c, ClampReasons&) noexcept override {
      data = c.representation_data;
      return d;
    }
    void reset(const Command&) noexcept override {}
    void sent(const Command& c) noexcept override { last_sent = c, ++sent_count; }
  } rec;
  CommandFilter* const chain[] = {&rec};
  Rig r;
  r.sup.set_filters(chain);
  // Any non-null address: the supervisor passes it through without reading it.
  const auto* fake = reinterpret_cast<const RepresentationTopic*>(&r);
  r.in.representation_data = fake;
  r.to_active();
  r.drive(1.0);
  CHECK(rec.data == fake);
  const int before = rec.sent_count;
  r.step();  // Rig::step reports every frame as sent
  CHECK(rec.sent_count == before + 1);
  CHECK(rec.last_sent == r.sup.envelope().last());
  CHECK(rec.last_sent.speed_mps > 0.0);
  r.sup.on_transmit(r.in.now, TxReport{});  // a tick whose 0x111 did not go out
  CHECK(rec.sent_count == before + 1);
}

namespace {
// FAULT at standstill with the vehicle's fault latched (a 0x441 would be allowed).
void fault_at_rest(Rig& r) {
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;
  r.steps(60);
  REQUIRE(r.sup.state() == State::kFault);
  REQUIRE(std::abs(r.car.v) < 0.05);
}
TickResult clear_request(Rig& r) {
  r.in.fault_clear_request = FaultClearSource::kLcm;
  const TickResult t = r.step();
  r.in.fault_clear_request = FaultClearSource::kNone;
  return t;
}
}  // namespace

TEST_CASE("Boundaries: a fault clear needs both 0x221 and 0x211 fresh") {
  Rig r;
  fault_at_rest(r);
  r.system_live = false;  // 0x211 stops, 0x221 goes on
  r.steps(26);
  CHECK(clear_request(r).fault_clear.view() ==
        "fault clear (LCM) refused: vehicle feedback is not fresh");
  Rig m;
  fault_at_rest(m);
  m.vehicle_live = false;  // 0x221 stops, 0x211 goes on
  for (int i = 0; i < 6; ++i) {
    m.in.vehicle.system_t = m.clock.now() + 20ms;
    m.step();
  }
  m.in.vehicle.system_t = m.clock.now() + 20ms;
  CHECK(clear_request(m).fault_clear.view() ==
        "fault clear (LCM) refused: vehicle feedback is not fresh");
}

TEST_CASE("Boundaries: a fault clear refused for motion names the measured and commanded speed") {
  Rig r;
  r.to_active();
  r.drive(1.0);
  r.in.vehicle.error_code = 0x0008;
  r.step();
  REQUIRE(r.sup.state() == State::kFault);
  r.car.follow = false;
  r.car.v = 0.5;
  const double command = r.sup.envelope().last().speed_mps;
  char want[128];
  std::snprintf(want, sizeof want,
                "fault clear (LCM) refused: vehicle moving (0.500 m/s, command %.3f m/s)", command);
  CHECK(clear_request(r).fault_clear.view() == want);
}
