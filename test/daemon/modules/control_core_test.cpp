// One control period end to end on an in-memory port (ControlCore::tick): the final transmit
// check at the send boundary, what a failed or refused send does to the supervisor, topic reads
// that give up, and the shutdown's last frame.
#include <catch2/catch.hpp>

#include <chrono>
#include <string>
#include <variant>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/daemon/control_core.hpp"
#include "fake_can_port.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace hunter = cahsor::bridge::hunter;

namespace {

SupervisorConfig config() {
  SupervisorConfig c;
  c.limits.max_speed_fwd_mps = 2.0;
  c.limits.max_accel_mps2 = 5.0;
  c.limits.max_decel_mps2 = 2.5;
  c.limits.max_jerk_mps3 = 1000.0;
  c.limits.stop_decel_mps2 = 5.0;
  c.imu.enabled = c.gps.enabled = c.camera.enabled = false;
  return c;
}

// The vehicle and the human as topics; the vehicle follows the last 0x111 exactly.
struct Bench {
  test::FakeCanPort port;
  Channels ch;
  ManualClock clock;
  ControlCore core;
  VehicleFeedback v;
  HumanCommand h;
  PlanCommand plan;
  bool plan_live = false;       // the planner writes ch.plan every tick
  bool camera_live = false;     // a camera frame every tick (ch.camera_t_ns)
  bool camera_changing = true;  // ... whose image is new (ch.camera_changed_t_ns)
  std::size_t seen = 0;         // frames of port.sent already applied to the vehicle
  bool follow = true;
  explicit Bench(const SupervisorConfig& c = config()) : core(c, port, ch) {
    v.control_mode = hunter::ControlMode::kStandby;
    h.enabled = false;
  }
  void tick() {
    clock.advance(20ms);
    v.motion_t = v.system_t = h.stamp = clock.now();
    ch.vehicle.write(v);
    ch.human.write(h);
    if (camera_live) {
      ch.camera_t_ns.store(to_ns(clock.now()));
      if (camera_changing) ch.camera_changed_t_ns.store(to_ns(clock.now()));
    }
    if (plan_live) {
      plan.stamp = clock.now();
      ++plan.seq;
      ch.plan.write(plan);
    }
    core.tick(clock.now(), clock);
    for (; seen < port.sent.size(); ++seen) {
      const auto d = hunter::HunterCodec::decode_frame(port.sent[seen]);
      if (std::holds_alternative<hunter::ControlModeCommand>(*d.message))
        v.control_mode = hunter::ControlMode::kCan, v.control_mode_raw = 1;
      if (const auto* m = std::get_if<hunter::MotionCommand>(&*d.message))
        if (follow) v.linear_velocity_mps = m->speed_mps;
    }
  }
  void ticks(int n) {
    for (int i = 0; i < n; ++i)
      tick();
  }
  State state() { return core.supervisor().state(); }
  void to_active(double speed) {
    ticks(3);
    h.enabled = true;
    tick();
    h.speed_mps = speed;
    ticks(30);
    REQUIRE(state() == State::kActive);
  }
};

}  // namespace

TEST_CASE("ControlCore: 0x421 then 0x111 on the bus, each through the final check") {
  Bench b;
  b.ticks(2);
  REQUIRE(b.port.sent.size() == 2);
  CHECK(b.port.sent[0].id() == hunter::kIdControlMode);
  CHECK(b.port.sent[1].id() == hunter::kIdMotionCommand);
  CHECK(b.core.counters().enable_frames == 1);
  CHECK(b.core.counters().motion_frames == 1);
  CHECK(b.core.counters().first_motion_tick == 2);
  CHECK(b.core.counters().tx_refused == 0);
}

TEST_CASE("ControlCore: a persistently full queue faults, and the ramp waits for the bus") {
  Bench b;
  b.to_active(1.0);
  const std::size_t sent = b.port.sent.size();
  b.port.answer = bridge::SendStatus::kWouldBlock;
  b.h.speed_mps = 2.0;
  b.ticks(4);
  CHECK(b.state() == State::kActive);
  b.tick();  // the 5th frame lost in a row
  b.tick();  // seen by the supervisor
  CHECK(b.state() == State::kFault);
  CHECK(b.core.supervisor().last_transition().code == ReasonCode::kCanTxBlocked);
  CHECK(b.port.sent.size() == sent);
  CHECK(b.core.counters().send_would_block >= 5);
  // Nothing went out: the envelope is still at the last speed the vehicle heard.
  CHECK(b.core.supervisor().envelope().last().speed_mps == Approx(1.0));
  b.port.answer = bridge::SendStatus::kOk;
  b.tick();
  const auto d = hunter::HunterCodec::decode_frame(b.port.sent.back());
  CHECK(std::get<hunter::MotionCommand>(*d.message).speed_mps == Approx(0.9));  // ramp from 1.0
}

TEST_CASE("ControlCore: an interface that is down faults") {
  Bench b;
  b.to_active(0.5);
  b.port.answer = bridge::SendStatus::kInterfaceDown;
  b.ticks(2);
  CHECK(b.state() == State::kFault);
  CHECK(b.core.counters().send_failed >= 1);
}

TEST_CASE("ControlCore: a frame the final check refuses stays off the bus and faults") {
  Bench b;
  b.to_active(1.0);
  const std::size_t sent = b.port.sent.size();
  // A zero while engaged at 1 m/s would be a step no limit allows.
  CHECK_FALSE(b.core.send_final_zero(b.clock.now()));
  CHECK(b.port.sent.size() == sent);
  CHECK(b.core.counters().tx_refused == 1);
  b.tick();
  CHECK(b.state() == State::kFault);
  CHECK_THAT(std::string(b.core.supervisor().last_transition().view()),
             Catch::Matchers::StartsWith("0x111 speed 0.000 m/s falls over the limit"));
}

TEST_CASE("ControlCore: shutdown ends with a zero at standstill, then the final zero") {
  Bench b;
  b.to_active(1.5);
  b.ch.shutdown.store(true);
  int ticks = 0;
  while (!b.ch.safe_to_exit.load()) {
    b.tick();
    REQUIRE(++ticks < 200);
  }
  const auto last = hunter::HunterCodec::decode_frame(b.port.sent.back());
  CHECK(std::get<hunter::MotionCommand>(*last.message).speed_mps == 0.0);
  CHECK(b.core.send_final_zero(b.clock.now()));
  const auto fin = hunter::HunterCodec::decode_frame(b.port.sent.back());
  CHECK(std::get<hunter::MotionCommand>(*fin.message).speed_mps == 0.0);
}

TEST_CASE("ControlCore: silent daemons send no final zero") {
  Bench b;
  CHECK_FALSE(b.core.send_final_zero(b.clock.now()));
  CHECK(b.port.sent.empty());
}

#ifdef CAHSOR_TEST_HOOKS
TEST_CASE("Defect 9: a topic read that meets a write in flight keeps the last good value") {
  Bench b;
  b.to_active(1.0);
  b.ch.vehicle.test_begin_write();  // a writer preempted in the middle of a write
  b.ch.human.test_begin_write();
  for (int i = 0; i < 3; ++i) {
    b.clock.advance(20ms);
    b.core.tick(b.clock.now(), b.clock);
  }
  // Bounded: the control thread went on with the values it had (60 ms old: still fresh).
  CHECK(b.core.counters().mailbox_contended == 6);
  CHECK(b.ch.vehicle.contended() == 3);
  CHECK(b.state() == State::kActive);
  b.ch.vehicle.test_end_write();
  b.ch.human.test_end_write();
  b.ticks(2);
  CHECK(b.core.counters().mailbox_contended == 6);
}
#endif

TEST_CASE(
    "ControlCore: the filters see the representation read this tick; its decision is recorded") {
  struct Probe final : CommandFilter, FilterReport {
    const RepresentationTopic* data = nullptr;
    std::uint64_t seq = 0;
    Command last_sent{};
    FilterDecision d{};
    Reason none{};
    const char* name() const noexcept override { return "probe"; }
    Command filter(const Command& u, const FilterContext& c, ClampReasons&) noexcept override {
      data = c.representation_data;
      seq = data != nullptr ? data->seq : 0;
      d = FilterDecision{};
      d.t = c.now;
      d.outcome = FilterOutcome::kPassed;
      d.human = d.chosen = u;
      return u;
    }
    void reset(const Command&) noexcept override {}
    void sent(const Command& c) noexcept override { last_sent = c; }
    const FilterDecision& decision() const noexcept override { return d; }
    const Reason& fault() const noexcept override { return none; }
    bool novelty_high() const noexcept override { return false; }
  } probe;
  Bench b;
  CommandFilter* const chain[] = {&probe};
  b.core.supervisor().set_filters(chain);
  b.core.set_filter_report(&probe);
  b.to_active(1.0);
  CHECK(probe.data == nullptr);  // perception never wrote
  RepresentationTopic rep;
  rep.seq = 41;
  b.ch.representation.write(rep);
  b.tick();
  REQUIRE(probe.data != nullptr);
  CHECK(probe.seq == 41);
  CHECK(probe.last_sent.speed_mps > 0.0);  // what went out, after the envelope
  TickRecord rec, last;
  while (b.ch.ticks_ring.try_pop(rec))
    last = rec;
  CHECK(last.filter.outcome == FilterOutcome::kPassed);
  CHECK(last.filter.t == last.t);
  // A tick the filter did not run in (not engaged) records no decision.
  b.h.enabled = false;
  b.ticks(3);
  while (b.ch.ticks_ring.try_pop(rec))
    last = rec;
  CHECK(last.filter.outcome == FilterOutcome::kNotRun);
}

namespace {
// The newest tick record the control core handed to telemetry.
TickRecord newest(Channels& ch) {
  TickRecord r, last;
  while (ch.ticks_ring.try_pop(r))
    last = r;
  return last;
}
double last_speed(const test::FakeCanPort& port) {
  const auto d = hunter::HunterCodec::decode_frame(port.sent.back());
  return std::get<hunter::MotionCommand>(*d.message).speed_mps;
}
}  // namespace

TEST_CASE("ControlCore: the planner's plan drives once autonomy is engaged; a stick takes over") {
  SupervisorConfig c = config();
  c.autonomy_enabled = true;
  Bench b(c);
  b.plan.speed_mps = 1.0;
  b.plan.waypoint = 0;
  b.plan_live = true;
  b.to_active(0.0);
  CHECK(newest(b.ch).result.source == CommandSource::kHuman);
  CHECK(last_speed(b.port) == 0.0);  // the planner's 1 m/s is not used
  // The autonomy switch, released then pressed, in the human topic.
  b.h.autonomy = false;
  b.tick();
  b.h.autonomy = true;
  b.tick();
  REQUIRE(b.core.supervisor().autonomous());
  b.ticks(30);
  TickRecord r = newest(b.ch);
  CHECK(r.result.source == CommandSource::kPlanner);
  CHECK(r.result.autonomous);
  CHECK(r.human.autonomy);
  CHECK(last_speed(b.port) == Approx(1.0).margin(0.001));
  CHECK(b.core.counters().tx_refused == 0);  // the planner's frames pass the final check
  // A stick beyond the deadband: the human's command from this tick.
  b.h.speed_mps = 0.4;
  b.tick();
  r = newest(b.ch);
  CHECK_FALSE(r.result.autonomous);
  CHECK(r.result.source == CommandSource::kHuman);
  CHECK(r.result.autonomy.code == ReasonCode::kHumanTakeover);
  b.ticks(30);
  CHECK(last_speed(b.port) == Approx(0.4).margin(0.001));
}

TEST_CASE("ControlCore: a planner that stops writing ch.plan stops the vehicle (PLANNER_STALE)") {
  SupervisorConfig c = config();
  c.autonomy_enabled = true;
  c.planner_timeout = 100ms;
  Bench b(c);
  b.plan.speed_mps = 1.0;
  b.plan.waypoint = 2;
  b.plan_live = true;
  b.to_active(0.0);
  b.h.autonomy = false;
  b.tick();
  b.h.autonomy = true;
  b.ticks(31);
  REQUIRE(b.core.supervisor().autonomous());
  b.plan_live = false;
  b.ticks(6);  // 120 ms > 100 ms
  CHECK(b.state() == State::kControlledStop);
  CHECK(b.core.supervisor().last_transition().code == ReasonCode::kPlannerStale);
  b.ticks(30);
  CHECK(last_speed(b.port) == 0.0);
  CHECK(b.core.counters().tx_refused == 0);
}

TEST_CASE("ControlCore: a plan at the end of its course never engages autonomy") {
  SupervisorConfig c = config();
  c.autonomy_enabled = true;
  Bench b(c);
  b.plan.speed_mps = 1.0;
  b.plan.waypoint = 3;
  b.plan.course_done = true;
  b.plan_live = true;
  b.to_active(0.0);
  b.h.autonomy = false;
  b.tick();
  b.h.autonomy = true;
  b.tick();
  CHECK_FALSE(b.core.supervisor().autonomous());
  CHECK_THAT(std::string(newest(b.ch).result.autonomy.view()),
             Catch::Matchers::Contains("no course"));
  // No waypoint at all, likewise.
  b.plan.course_done = false;
  b.plan.waypoint = -1;
  b.h.autonomy = false;
  b.tick();
  b.h.autonomy = true;
  b.tick();
  CHECK_FALSE(b.core.supervisor().autonomous());
}

TEST_CASE(
    "ControlCore: a frozen camera image is stale once the measured speed drove 0.25 m on it") {
  SupervisorConfig c = config();
  c.camera.enabled = true;
  Bench b(c);
  b.camera_live = true;
  b.tick();  // the first image
  b.camera_changing = false;
  b.to_active(0.0);
  b.ticks(100);  // 2 s at standstill with one image: nothing to detect
  CHECK(b.state() == State::kActive);
  // 1 m/s as measured (0x221) from here: 0.02 m per tick; degraded on the tick that has 0.25 m.
  b.h.speed_mps = 1.0;
  b.follow = false;
  b.v.linear_velocity_mps = 1.0;
  b.ticks(12);  // 0.24 m
  CHECK(b.state() == State::kActive);
  b.ticks(2);
  CHECK(b.state() == State::kDegraded);
  CHECK(b.core.supervisor().last_transition().code == ReasonCode::kCameraStale);
  // A new image resets the distance: the camera is healthy again.
  b.camera_changing = true;
  b.ticks(60);
  CHECK(b.state() == State::kActive);
  // Parked, the image unchanged again: the distance before the new image does not count.
  b.v.linear_velocity_mps = 0.0;
  b.h.speed_mps = 0.0;
  b.tick();
  b.camera_changing = false;
  b.ticks(100);
  CHECK(b.state() == State::kActive);
}
