// cahsord's learned control in HIL, against the scripted vehicle and sensors of rig.hpp: the
// shared-control filter degrading with its inputs (camera loss -> I, IMU loss -> VS for as long as
// it lasts, both -> the envelope with the no-representation cap), terrain novel to the model -> the
// unknown-terrain cap, and autonomous mode (the MPPI planner drives; a stick takes the vehicle
// back; a planner that stops planning -> controlled stop).
//
// As in daemon_it.cpp, each step waits for the daemon's own account of it (its telemetry as
// published), never for a wall-clock gap; the limits only bound a hung daemon.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <algorithm>
#include <cahsor/filter_decision_t.hpp>
#include <cahsor/filtered_command_t.hpp>
#include <cahsor/reason_t.hpp>
#include <cahsor/representation_t.hpp>
#include <cahsor/supervisor_state_t.hpp>
#include <cstdio>
#include <fstream>
#include <string>

#include "harness.hpp"
#include "rig.hpp"

using namespace cahsor;
using namespace cahsor::itest;
using R = cahsor::reason_t;
using S = cahsor::supervisor_state_t;
using D = cahsor::filter_decision_t;
namespace hunter = cahsor::bridge::hunter;

namespace {

// The filter on the shipped weights; `filter_keys` more filter.* lines.
std::string filter_config(const std::string& filter_keys = "") {
  return "filter:\n  enabled: true\n" + filter_keys +
         "model:\n  weights: " + std::string(CAHSOR_SHIPPED_WEIGHTS_FILE) + "\n";
}

// The filter ran this tick on representation `repr` with its data (not bypassed, not faulted).
bool ran_on(const D& d, int repr) {
  return d.representation == repr &&
         (d.outcome == D::OUTCOME_PASSED || d.outcome == D::OUTCOME_ADJUSTED ||
          d.outcome == D::OUTCOME_NO_FEASIBLE);
}

// A decision from index `from` on that satisfies `pred`.
template <typename Pred>
bool decided(const TelemetryWatch& w, std::size_t from, Pred pred) {
  return seen_since<D>(w, "CAHSOR_FILTER", from, pred);
}

std::optional<S> supervisor(const TelemetryWatch& w) {
  return newest<S>(w, "CAHSOR_SUPERVISOR");
}

}  // namespace

TEST_CASE(
    "cahsord filter degrades with its inputs: camera loss to I then IMU loss to VS then both to "
    "the cap") {
  CameraPeer camera;
  TelemetryWatch watch(
      {"CAHSOR_FILTER", "CAHSOR_SUPERVISOR", "CAHSOR_CMD", "CAHSOR_REPRESENTATION"});
  Rig r("degrade", {}, true, kCameraConfig + filter_config());
  // Moving is above 0.3 m/s, not 0.5: the camera peer's solid colours are terrain novel to the
  // model for most frames (novelty 25-77 against the weight file's threshold 49), so the
  // unknown-terrain cap of 0.5 m/s can hold from the first representation on.
  r.engage_and_drive(60, 0.3);
  // Camera and IMU fresh: VSI, once the vehicle has driven far enough for a ψVS.
  REQUIRE(eventually(
      [&] { return decided(watch, 0, [](const D& d) { return ran_on(d, S::REPR_VSI); }); }, 30s));

  // The supervisor said so (in some message since the change: on a loaded machine another
  // sensor can be late for a moment too), and the filter ran on that representation. Where the
  // terrain is novel to the representation in force, the unknown-terrain cap (0.5) is the
  // tighter one, and it is held a second after each novel tick (degradation.
  // unknown_terrain_hold_ms).
  auto cap_of = [](const S& st, double cap) {
    return (st.flags & flag(R::UNKNOWN_TERRAIN)) != 0 ? std::min(cap, 0.5) : cap;
  };
  auto degraded_to = [&](int repr, std::int64_t flags, double cap) {
    const std::size_t from = watch.count("CAHSOR_FILTER");
    const std::size_t sup_from = watch.count("CAHSOR_SUPERVISOR");
    INFO("representation " << repr);
    REQUIRE(eventually(
        [&] { return decided(watch, from, [&](const D& d) { return ran_on(d, repr); }); }, 30s));
    REQUIRE(eventually([&] {
      return seen_since<S>(watch, "CAHSOR_SUPERVISOR", sup_from, [&](const S& st) {
        return st.representation == repr && (st.flags & flags) == flags &&
               st.speed_cap_mps == Approx(cap_of(st, cap));
      });
    }));
  };
  // The camera stops: ψI alone (the IMU window still renews it), the camera-stale cap.
  camera.stream(false);
  degraded_to(S::REPR_I, flag(R::CAMERA_STALE), 1.0);
  camera.stream(true);
  degraded_to(S::REPR_VSI, 0, 1.2);  // back: the configured limit
  // The IMU stops: ψVS alone, the IMU-stale cap.
  const std::size_t reps_from = watch.count("CAHSOR_REPRESENTATION");
  r.imu.streaming = false;
  const MonoTime imu_stopped = SteadyClock::instance().now();
  degraded_to(S::REPR_VS, flag(R::IMU_STALE), 1.0);
  // ... and it stays on ψVS while the IMU is gone: from frames captured seconds after the IMU's
  // last sample, cut at the body level (not from the last frames that had an IMU attitude).
  const std::int64_t later_ns = to_ns(imu_stopped + 3s);
  REQUIRE(eventually(
      [&] {
        return seen_since<cahsor::representation_t>(
            watch, "CAHSOR_REPRESENTATION", reps_from, [&](const cahsor::representation_t& m) {
              return m.vs_renewed && m.vs_attitude_level && m.vs_frame_t_ns > later_ns;
            });
      },
      30s));
  const std::size_t vs_later_from = watch.count("CAHSOR_FILTER");
  REQUIRE(eventually(
      [&] {
        return decided(watch, vs_later_from, [&](const D& d) {
          return ran_on(d, S::REPR_VS) && d.representation_t_ns > later_ns;
        });
      },
      30s));
  // Both: no representation; the filter passes the human's command through and says so, and the
  // envelope holds the no-representation cap. The vehicle keeps moving under it.
  const std::size_t before_both = watch.count("CAHSOR_FILTER");
  const std::size_t sup_before_both = watch.count("CAHSOR_SUPERVISOR");
  camera.stream(false);
  REQUIRE(eventually(
      [&] {
        return decided(watch, before_both, [](const D& d) {
          return d.representation == S::REPR_NONE && d.outcome == D::OUTCOME_BYPASS;
        });
      },
      30s));
  REQUIRE(eventually([&] {
    return seen_since<S>(watch, "CAHSOR_SUPERVISOR", sup_before_both, [](const S& st) {
      return st.representation == S::REPR_NONE && st.speed_cap_mps == Approx(0.5);
    });
  }));
  const std::size_t capped_from = watch.count("CAHSOR_CMD");
  REQUIRE(eventually([&] {
    const auto c = newest<cahsor::filtered_command_t>(watch, "CAHSOR_CMD");
    return c && c->frame_sent && c->out_speed_mps > 0.0 && c->out_speed_mps <= 0.5 + 1e-9;
  }));
  CHECK(r.finish() == 0);

  for (const auto& c : watch.decoded<cahsor::filtered_command_t>("CAHSOR_CMD", capped_from)) {
    if (c.state != S::STATE_DEGRADED) continue;  // the stop at the end has its own
    CHECK(c.speed_cap_mps == Approx(0.5));
    CHECK(c.out_speed_mps <= c.human_speed_mps + 1e-9);  // a cap slows, never speeds up
  }
  const auto hs = r.health();
  REQUIRE(!hs.empty());
  const auto* control = thread(hs.back(), "control");
  REQUIRE(control != nullptr);
  CHECK(control->allocations == 0);
}

TEST_CASE("cahsord caps the speed on terrain novel to the model (unknown-terrain cap)") {
  CameraPeer camera;
  TelemetryWatch watch({"CAHSOR_FILTER", "CAHSOR_SUPERVISOR", "CAHSOR_CMD"});
  // Thresholds far below any novelty the model gives: every representation is unknown terrain.
  Rig r("unknown-terrain", {}, true,
        kCameraConfig + filter_config("  novelty_thresholds:\n    vs: 1.0e-6\n    i: 1.0e-6\n"
                                      "    vsi: 1.0e-6\n"));
  r.engage_and_drive(30, 0.2);
  REQUIRE(eventually(
      [&] {
        return decided(watch, 0, [](const D& d) {
          return d.novelty_high && d.novelty > d.novelty_threshold &&
                 d.novelty_threshold == Approx(1.0e-6);
        });
      },
      30s));
  REQUIRE(eventually([&] {
    return seen_since<S>(watch, "CAHSOR_SUPERVISOR", 0, [](const S& st) {
      return (st.flags & flag(R::UNKNOWN_TERRAIN)) != 0 && st.speed_cap_mps == Approx(0.5);
    });
  }));
  // The human asks for the full 1.2 m/s: 0.5 goes out.
  r.peer.rc_speed_stick = 100;
  const std::size_t from = watch.count("CAHSOR_CMD");
  REQUIRE(eventually([&] {
    return seen_since<cahsor::filtered_command_t>(watch, "CAHSOR_CMD", from, [](const auto& c) {
      return c.human_speed_mps > 1.1 && c.frame_sent && c.out_speed_mps == Approx(0.5);
    });
  }));
  CHECK(r.finish() == 0);
  bool flagged = false;
  for (const auto& c : watch.decoded<cahsor::filtered_command_t>("CAHSOR_CMD", from)) {
    flagged = flagged || c.speed_cap_mps == Approx(0.5);
    if (flagged) CHECK(c.out_speed_mps <= 0.5 + 1e-9);
  }
}

namespace {

// Autonomy on SWD (down), the vanilla MPPI planner (the learned gate of cahsor mode is the
// planner module's tests' and the experiments'; under ASan its 4,400 queries a cycle would make
// the planner, not its staleness, the subject), a waypoint 40 m ahead so the course is never done.
const std::string kAutonomyConfig =
    "autonomy:\n  enabled: true\n  planner_timeout_ms: 500\n  rc_switch: swd\n"
    "  rc_position: down\n"
    "planner:\n  enabled: true\n  mode: vanilla\n  rate_hz: 10\n  threads: 1\n"
    "  max_speed_mps: 1.0\n"
    "waypoints:\n  - {x_m: 40.0, y_m: 0.0}\n";

// Deadman pressed with the sticks centred, until the supervisor says it is engaged.
void engage_centred(Rig& r, const TelemetryWatch& w) {
  r.peer.rc_speed_stick = 0;
  r.press_until([&] {
    const auto s = supervisor(w);
    return s && s->engaged;
  });
}

bool autonomous(const TelemetryWatch& w) {
  const auto s = supervisor(w);
  return s && s->autonomous && s->command_source == S::SOURCE_PLANNER;
}

}  // namespace

TEST_CASE(
    "cahsord autonomy: the planner drives then a stick takes over then a stalled planner stops") {
  const std::string stall_file = "/tmp/cahsor-itest-planner-stall-" + std::to_string(::getpid());
  std::remove(stall_file.c_str());
  TelemetryWatch watch({"CAHSOR_SUPERVISOR", "CAHSOR_CMD", "CAHSOR_CAN_RX"});
  Rig r("autonomy", {"CAHSOR_TEST_STALL=planner:@" + stall_file}, true, kAutonomyConfig);
  engage_centred(r, watch);
  // SWD up while engaged, then down: the planner drives.
  r.peer.rc_swd_down = true;
  REQUIRE(eventually([&] { return autonomous(watch); }, 30s));
  REQUIRE(eventually([&] { return r.peer.speed() > 0.3; }, 30s));

  // A stick beyond the deadband: the human has the vehicle at once, and the switch still down
  // does not give it back.
  r.peer.rc_speed_stick = 40;
  REQUIRE(eventually([&] {
    const auto s = supervisor(watch);
    return s && !s->autonomous && s->command_source == S::SOURCE_HUMAN;
  }));
  const std::size_t human_from = watch.count("CAHSOR_CMD");
  REQUIRE(eventually([&] { return watch.count("CAHSOR_CMD") > human_from + 10; }));
  for (const auto& c : watch.decoded<cahsor::filtered_command_t>("CAHSOR_CMD", human_from))
    CHECK(c.command_source == S::SOURCE_HUMAN);

  // Sticks centred, switch released (the daemon sees it) and pressed again: autonomous again.
  r.peer.rc_speed_stick = 0;
  r.peer.rc_swd_down = false;
  const std::size_t batches = watch.count("CAHSOR_CAN_RX");
  const MonoTime released = SteadyClock::instance().now();
  REQUIRE(eventually([&] { return rc_swd_seen(watch, batches, released, hunter::SwitchPos::kUp); },
                     30s));
  r.peer.rc_swd_down = true;
  REQUIRE(eventually([&] { return autonomous(watch); }, 30s));
  REQUIRE(eventually([&] { return r.peer.speed() > 0.3; }, 30s));

  // The planner thread stops planning: its command goes stale and the supervisor stops the
  // vehicle under control.
  std::ofstream(stall_file) << "stall";
  const MonoTime stalled = stall_time(r);
  REQUIRE(stalled != MonoTime{});
  REQUIRE(eventually([&] {
    const auto s = supervisor(watch);
    return s && s->state == S::STATE_CONTROLLED_STOP && (s->flags & flag(R::PLANNER_STALE)) != 0;
  }));
  REQUIRE(eventually([&] { return r.peer.speed() < 0.05 && r.last_speed() == 0.0; }, 30s));
  CHECK(r.finish() == 0);
  std::remove(stall_file.c_str());

  check_ramp_to_zero(r.speeds(stalled));
  const auto ts = r.transitions();
  CHECK(std::count_if(ts.begin(), ts.end(),
                      [](const S& t) { return t.reason.code == R::AUTONOMY_ENGAGED; }) == 2);
  CHECK(std::count_if(ts.begin(), ts.end(), [](const S& t) {
          return t.reason.code == R::HUMAN_TAKEOVER &&
                 t.reason.text.find("stick") != std::string::npos;
        }) == 1);
  CHECK(has_transition(ts, S::STATE_CONTROLLED_STOP, R::PLANNER_STALE));
}
