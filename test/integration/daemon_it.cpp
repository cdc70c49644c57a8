// The real cahsord binary against a scripted Hunter SE peer (UDP CAN backend), pty sensors, a fake
// systemd notify socket and lcm-logger, inside a private network namespace (tools/netns-run).
#include <catch2/catch.hpp>

#include <signal.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cahsor/can_frame_batch_t.hpp>
#include <cahsor/fault_clear_request_t.hpp>
#include <cahsor/filter_decision_t.hpp>
#include <cahsor/filtered_command_t.hpp>
#include <cahsor/gps_fix_t.hpp>
#include <cahsor/human_command_t.hpp>
#include <cahsor/image_t.hpp>
#include <cahsor/perception_t.hpp>
#include <cahsor/pose_t.hpp>
#include <cahsor/reason_t.hpp>
#include <cahsor/representation_t.hpp>
#include <cahsor/supervisor_state_t.hpp>
#include <cahsor/thread_health_t.hpp>
#include <cahsor/vehicle_state_t.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <optional>
#include <set>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/bridge/camera/frame_source.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "harness.hpp"
#include "rig.hpp"

using namespace cahsor;
using namespace cahsor::itest;
using R = cahsor::reason_t;  // reason codes by name: their numbers are not part of a test
namespace hunter = cahsor::bridge::hunter;

TEST_CASE("cahsord is silent until healthy then sends 0x421 once and 0x111 at 50 Hz") {
  Rig r("enable", {}, /*feedback=*/false);
  // No vehicle feedback: alive (the start timeout is extended while every thread progresses) but
  // not ready, and nothing goes out, whatever the RC says.
  REQUIRE(eventually([&] { return r.got("EXTEND_TIMEOUT_USEC="); }));
  std::this_thread::sleep_for(600ms);
  CHECK(r.peer.received().empty());
  CHECK_FALSE(r.got("READY=1"));
  r.peer.feedback_on = true;
  REQUIRE(eventually([&] { return r.got("READY=1"); }));  // healthy: READY
  REQUIRE(eventually([&] { return r.peer.count(hunter::kIdMotionCommand) >= 150; }));
  const auto rx = r.peer.received();
  CHECK(r.peer.count(hunter::kIdControlMode) == 1);
  CHECK(rx.front().frame.id() == hunter::kIdControlMode);  // the enable comes first
  CHECK(r.peer.control_mode() == 1);
  std::set<std::uint32_t> ids;
  for (const auto& f : rx)
    ids.insert(f.frame.id());
  CHECK(ids ==
        std::set<std::uint32_t>{hunter::kIdControlMode, hunter::kIdMotionCommand});  // whitelist
  for (double sp : r.speeds())
    CHECK(sp == 0.0);  // not engaged: hold still
  CHECK(r.finish() == 0);
  const auto ts = r.transitions();
  CHECK(has_transition(ts, cahsor::supervisor_state_t::STATE_WAITING_FOR_SENSORS, R::BOOTED));
  CHECK(has_transition(ts, cahsor::supervisor_state_t::STATE_READY, R::SENSORS_OK));

  // The 50 Hz claim, from the daemon's own accounting (no wall-clock comparison): from the first
  // 0x111 on, every control tick wrote exactly one (motion frames = ticks since it), and the
  // vehicle received each of them: frames come only from the control thread, one per tick, never
  // skipped, doubled or sent as a backlog. Missed deadlines are counted (overruns), not caught up.
  unsigned long long n_ticks = 0, n_motion = 0, n_enable = 0, n_fail = 0, first = 0, overruns = 0;
  {
    const std::string log = r.daemon->log();
    const auto p = log.find("stopped: ");
    REQUIRE(p != std::string::npos);
    REQUIRE(std::sscanf(log.c_str() + p,
                        "stopped: %llu ticks, %llu motion frames, %llu enable frames, %llu send "
                        "failures, first motion frame at tick %llu, %llu overruns",
                        &n_ticks, &n_motion, &n_enable, &n_fail, &first, &overruns) == 6);
  }
  INFO("ticks " << n_ticks << " motion " << n_motion << " first " << first << " overruns "
                << overruns);
  REQUIRE(first > 0);
  // One per tick since the first, and the final zero after the last tick.
  CHECK(r.logged("control: final zero 0x111 sent"));
  CHECK(n_motion == n_ticks - first + 1 + 1);
  CHECK(n_enable == 1);
  CHECK(n_fail == 0);
  CHECK(eventually([&] { return r.peer.count(hunter::kIdMotionCommand) == n_motion; }));
  // The telemetry agrees, as far as lcm-logger kept it (loopback multicast may drop a datagram
  // on a loaded machine): tick numbers strictly increase, one 0x111 per tick at most, and each
  // logged 0x111 is stamped with a logged sending tick.
  std::vector<std::int64_t> ticks;
  std::set<std::int64_t> sent_t;
  std::vector<std::int64_t> tx_111_t;
  for (const auto& e : read_log(r.dir + "/telemetry.lcmlog")) {
    const int n = static_cast<int>(e.data.size());
    if (e.channel == "CAHSOR_CMD") {
      cahsor::filtered_command_t c;
      REQUIRE(c.decode(e.data.data(), 0, n) == n);
      ticks.push_back(c.tick);
      if (c.frame_sent) sent_t.insert(c.t_ns);
    } else if (e.channel == "CAHSOR_CAN_TX") {
      cahsor::can_frame_batch_t b;
      REQUIRE(b.decode(e.data.data(), 0, n) == n);
      for (const auto& f : b.frames)
        if (f.id == static_cast<std::int32_t>(hunter::kIdMotionCommand)) tx_111_t.push_back(f.t_ns);
    }
  }
  REQUIRE(ticks.size() >= 150);
  for (std::size_t i = 1; i < ticks.size(); ++i)
    CHECK(ticks[i] > ticks[i - 1]);
  CHECK(static_cast<std::uint64_t>(ticks.back()) <= n_ticks);
  CHECK(std::set<std::int64_t>(tx_111_t.begin(), tx_111_t.end()).size() == tx_111_t.size());
  std::size_t matched = 0;
  for (std::int64_t t : tx_111_t)
    matched += sent_t.count(t);
  CHECK(matched + 2 >= std::min(tx_111_t.size(), sent_t.size()));
}

TEST_CASE("cahsord stops under control when RC input goes stale") {
  Rig r("human-stale");
  r.engage_and_drive(60);
  const MonoTime cut = SteadyClock::instance().now();
  r.peer.rc_on = false;
  REQUIRE(eventually([&] { return r.last_speed() == 0.0 && r.peer.speed() < 0.01; }));
  check_ramp_to_zero(r.speeds(cut));
  // Back on, engage still held: no rising edge, no motion.
  r.peer.rc_on = true;
  std::this_thread::sleep_for(500ms);
  CHECK(r.last_speed() == 0.0);
  CHECK(r.finish() == 0);
  const auto ts = r.transitions();
  CHECK(has_transition(ts, cahsor::supervisor_state_t::STATE_ACTIVE, R::ENGAGE_EDGE));
  CHECK(has_transition(ts, cahsor::supervisor_state_t::STATE_CONTROLLED_STOP, 20));
  CHECK(has_transition(ts, cahsor::supervisor_state_t::STATE_READY, R::STOP_COMPLETE));
}

TEST_CASE("cahsord stops and reports on vehicle fault bits and re-engages only on a new edge") {
  Rig r("fault");
  r.engage_and_drive(60);
  const MonoTime cut = SteadyClock::instance().now();
  r.peer.error_code = hunter::kSeErrSteerDriverComm;
  REQUIRE(eventually([&] { return r.last_speed() == 0.0; }));
  check_ramp_to_zero(r.speeds(cut));
  r.peer.error_code = 0;
  std::this_thread::sleep_for(1500ms);  // fault_clear_hold 500 ms, then READY
  CHECK(r.last_speed() == 0.0);         // still engaged on the RC: no edge, no motion
  r.peer.rc_engage = false;
  std::this_thread::sleep_for(100ms);
  r.peer.rc_engage = true;
  REQUIRE(eventually([&] { return r.last_speed() > 0.2; }));
  CHECK(r.finish() == 0);
  const auto ts = r.transitions();
  bool reported = false;
  for (const auto& t : ts) {
    if (t.state == cahsor::supervisor_state_t::STATE_FAULT && t.reason.code == 25) {
      reported = t.reason.text.find("error code 0x0008") != std::string::npos;
    }
  }
  CHECK(reported);
  CHECK(has_transition(ts, cahsor::supervisor_state_t::STATE_WAITING_FOR_SENSORS, R::RECOVERED));
}

// ---- the safety review's black-box behaviours (issue: safety core) ----

TEST_CASE("cahsord: a press during a fault never engages later") {
  Rig r("press-in-fault");
  r.engage_and_drive(60);
  r.peer.error_code = hunter::kSeErrSteerDriverComm;
  REQUIRE(eventually([&] { return r.last_speed() == 0.0 && r.peer.speed() < 0.01; }));
  // During FAULT the operator releases and presses the deadman and holds the throttle.
  r.peer.rc_engage = false;
  std::this_thread::sleep_for(150ms);
  r.peer.rc_engage = true;
  r.peer.rc_speed_stick = 100;
  r.peer.error_code = 0;  // the fault clears by itself
  // READY once at start; the second time after the fault.
  REQUIRE(eventually([&] { return r.times_logged("waiting_for_sensors -> ready") == 2; }));
  const MonoTime ready = SteadyClock::instance().now();
  std::this_thread::sleep_for(1500ms);
  for (double v : r.speeds(ready))
    CHECK(v == 0.0);
  CHECK(r.peer.speed() < 0.01);
  // A release -> press now, in READY, drives.
  r.peer.rc_engage = false;
  std::this_thread::sleep_for(150ms);
  r.peer.rc_engage = true;
  REQUIRE(eventually([&] { return r.last_speed() > 0.2; }));
  CHECK(r.finish() == 0);
}

TEST_CASE("cahsord: no motion while the vehicle stays in standby") {
  Rig r("standby");
  r.peer.accepts_enable = false;
  REQUIRE(eventually([&] { return r.peer.count(hunter::kIdMotionCommand) > 10; }));
  r.peer.rc_speed_stick = 80;
  r.peer.rc_engage = true;  // release -> press in READY, with the vehicle in standby
  REQUIRE(eventually([&] { return r.logged("engage refused: vehicle in standby mode"); }));
  std::this_thread::sleep_for(2500ms);  // two 0x421 retries
  CHECK(r.peer.count(hunter::kIdControlMode) >= 2);
  for (double v : r.speeds())
    CHECK(v == 0.0);
  // The vehicle finally enters CAN mode: the held press does not engage it.
  r.peer.accepts_enable = true;
  REQUIRE(eventually([&] { return r.peer.control_mode() == 1; }, 5s));
  std::this_thread::sleep_for(800ms);
  for (double v : r.speeds())
    CHECK(v == 0.0);
  CHECK(r.finish() == 0);
}

TEST_CASE("cahsord: after an RC takeover no motion without a new edge") {
  Rig r("rc-takeover");
  r.engage_and_drive(60);
  r.peer.rc_mode = true;  // SWB: the operator drives with the RC
  REQUIRE(eventually([&] { return r.logged("vehicle left CAN mode (rc, 0x03) while engaged"); }));
  const std::size_t enables = r.peer.count(hunter::kIdControlMode);
  std::this_thread::sleep_for(500ms);
  CHECK(r.peer.count(hunter::kIdControlMode) == enables);  // none while stopping
  r.peer.rc_speed_stick = 0;                               // the operator stops the vehicle
  REQUIRE(eventually([&] { return r.times_logged("controlled_stop -> ready") == 1; }));
  r.peer.rc_mode = false;      // back to command mode: standby, the daemon re-enables
  r.peer.rc_speed_stick = 80;  // deadman still held, throttle forward
  const MonoTime back = SteadyClock::instance().now();
  REQUIRE(eventually([&] { return r.peer.control_mode() == 1; }, 5s));
  std::this_thread::sleep_for(1000ms);
  for (double v : r.speeds(back))
    CHECK(v == 0.0);
  CHECK(r.peer.speed() < 0.01);
  CHECK(r.finish() == 0);
}

TEST_CASE("cahsord: a frozen RC rolling count stops the vehicle") {
  Rig r("frozen-rc");
  r.engage_and_drive(60);
  const MonoTime cut = SteadyClock::instance().now();
  r.peer.freeze_rc_count = true;  // the receiver keeps repeating its last frame
  REQUIRE(eventually([&] { return r.last_speed() == 0.0 && r.peer.speed() < 0.01; }));
  check_ramp_to_zero(r.speeds(cut));
  CHECK(r.logged("RC 0x241 rolling count repeated"));
  CHECK(r.finish() == 0);
}

namespace {
// SIGTERM, then: exit 0, the last 0x111 zero, the vehicle at standstill, in the log.
void check_stops_on_sigterm(Rig& r) {
  const int rc = r.daemon->stop(SIGTERM);
  r.logger->stop(SIGINT);
  INFO(r.daemon->log());
  CHECK(rc == 0);
  CHECK(r.last_speed() == 0.0);
  CHECK(r.peer.speed() < 0.05);
  CHECK(r.logged("shutdown: controlled stop complete"));
  CHECK(r.logged("control: final zero 0x111 sent"));
}
}  // namespace

TEST_CASE("cahsord: SIGTERM while driving ends with a zero command at standstill") {
  Rig r("sigterm-active");
  r.engage_and_drive(80);
  check_stops_on_sigterm(r);
}

TEST_CASE("cahsord: SIGTERM during a fault ramp ends with a zero command at standstill") {
  Rig r("sigterm-fault");
  r.engage_and_drive(80);
  r.peer.error_code = hunter::kSeErrSteerDriverComm;
  REQUIRE(eventually([&] { return r.logged("-> fault"); }));
  check_stops_on_sigterm(r);
}

TEST_CASE("cahsord: SIGTERM during a controlled stop ends with a zero command at standstill") {
  Rig r("sigterm-stop");
  r.engage_and_drive(80);
  r.peer.rc_engage = false;
  REQUIRE(eventually([&] { return r.logged("-> controlled_stop"); }));
  check_stops_on_sigterm(r);
}

TEST_CASE("cahsord faults on CAN bus-off and sends only zero commands") {
  Rig r("busoff");
  r.engage_and_drive(60);
  r.peer.inject_bus_off();
  REQUIRE(eventually([&] { return r.last_speed() == 0.0; }));
  CHECK(r.finish() == 0);
  CHECK(has_transition(r.transitions(), cahsor::supervisor_state_t::STATE_FAULT, 27));
}

TEST_CASE("cahsord telemetry recorded by lcm-logger decodes and hot threads never allocate") {
  Rig r("telemetry");
  r.engage_and_drive(40);
  std::this_thread::sleep_for(2500ms);
  CHECK(r.finish() == 0);
  std::map<std::string, int> count;
  cahsor::thread_health_t last_health;
  bool clamp_seen = false;
  cahsor::vehicle_state_t vs;
  std::int64_t rx_before = 0, tx_before = 0;
  bool can_counters_monotonic = true;
  cahsor::pose_t pose;
  bool moving_pose = false, enu_fix = false;
  for (const auto& e : read_log(r.dir + "/telemetry.lcmlog")) {
    ++count[e.channel];
    const int n = static_cast<int>(e.data.size());
    if (e.channel == "CAHSOR_POSE") {
      REQUIRE(pose.decode(e.data.data(), 0, n) == n);
      moving_pose = moving_pose || (pose.valid && pose.vx_mps > 0.3);
    }
    if (e.channel == "CAHSOR_GPS") {
      cahsor::gps_fix_t g;
      REQUIRE(g.decode(e.data.data(), 0, n) == n);
      enu_fix = enu_fix || g.enu_valid;
    }
    if (e.channel == "CAHSOR_HEALTH") REQUIRE(last_health.decode(e.data.data(), 0, n) == n);
    if (e.channel == "CAHSOR_VEHICLE_STATE") {
      REQUIRE(vs.decode(e.data.data(), 0, n) == n);
      can_counters_monotonic =
          can_counters_monotonic && vs.rx_frames >= rx_before && vs.tx_frames >= tx_before;
      rx_before = vs.rx_frames;
      tx_before = vs.tx_frames;
    }
    if (e.channel == "CAHSOR_CMD") {
      cahsor::filtered_command_t c;
      REQUIRE(c.decode(e.data.data(), 0, n) == n);
      for (const auto& reason : c.reasons)
        clamp_seen = clamp_seen || reason.code == 3;  // accel
    }
  }
  for (const char* ch : {"CAHSOR_CMD", "CAHSOR_VEHICLE_STATE", "CAHSOR_SUPERVISOR", "CAHSOR_HEALTH",
                         "CAHSOR_IMU", "CAHSOR_GPS", "CAHSOR_HUMAN_CMD", "CAHSOR_CAN_RX",
                         "CAHSOR_CAN_TX", "CAHSOR_IMU_RAW", "CAHSOR_GPS_RAW", "CAHSOR_POSE"}) {
    INFO(ch);
    CHECK(count[ch] > 0);
  }
  // The pose estimator: wheel odometry while driving, anchored to the rig's GNSS fixes, whose
  // ENU coordinates use its origin.
  CHECK(moving_pose);
  CHECK(pose.gnss);
  CHECK(pose.origin_set);
  CHECK(enu_fix);
  CHECK(count["CAHSOR_CMD"] >= 100);
  // The port's counters ride on every vehicle state: frames went both ways, none were lost.
  CHECK(can_counters_monotonic);
  CHECK(vs.rx_frames > 0);
  CHECK(vs.tx_frames > 0);
  CHECK(vs.tx_failed == 0);
  CHECK(vs.transport_lost == 0);
  CHECK(vs.rx_malformed == 0);
  CHECK(count["CAHSOR_IMU"] >= 200);
  CHECK(clamp_seen);  // the step to 40 % stick is acceleration-limited, with its reason
  std::set<std::string> hot;
  for (const auto& t : last_health.threads) {
    INFO(t.name << " allocations " << t.allocations);
    if (t.name == "control" || t.name == "can_rx" || t.name == "imu" || t.name == "gps") {
      hot.insert(t.name);
      CHECK(t.allocations == 0);
      CHECK(t.critical);
    }
    if (t.name == "pose") CHECK(t.allocations == 0);
  }
  CHECK(hot.size() == 4);
  // No camera configured: the perception slot is reported, not started.
  const auto* per = thread(last_health, "perception");
  REQUIRE(per != nullptr);
  CHECK_FALSE(per->started);
  CHECK(per->loops == 0);
  CHECK_FALSE(per->critical);
  for (const auto& q : last_health.queues) {
    INFO(q.name);
    CHECK(q.dropped == 0);
  }
  // The decoder tool reads the same log.
  const std::string cmd = std::string(CAHSOR_BINARY_DIR) + "/daemon/cahsor-lcm-decode --summary " +
                          r.dir + "/telemetry.lcmlog";
  FILE* p = popen(cmd.c_str(), "r");
  REQUIRE(p != nullptr);
  std::string out;
  char buf[256];
  while (fgets(buf, sizeof buf, p))
    out += buf;
  CHECK(pclose(p) == 0);
  CHECK(out.find("CAHSOR_SUPERVISOR      supervisor_state_t") != std::string::npos);
  CHECK(out.find(" 0 undecodable") != std::string::npos);
}

TEST_CASE("cahsord stops under control and withholds WATCHDOG when the IMU thread stalls") {
  Rig r("stall-imu", {"CAHSOR_TEST_STALL=imu:2500"});
  r.engage_and_drive(60);
  REQUIRE(eventually([&] { return r.got("WATCHDOG=1"); }));
  const MonoTime stall = stall_time(r);
  REQUIRE(stall != MonoTime{});
  REQUIRE(eventually([&] { return r.last_speed() == 0.0; }));
  check_ramp_to_zero(r.speeds(stall));
  REQUIRE(eventually([&] { return r.logged("thread 'imu' stalled"); }));
  // The pings stop: a few more progress-gate periods (WATCHDOG_USEC/4) pass without one, while
  // the control thread keeps sending zero commands: systemd would restart us.
  std::this_thread::sleep_for(600ms);
  const std::size_t p1 = watchdog_pings(r);
  const std::size_t n = r.peer.count(hunter::kIdMotionCommand);
  std::this_thread::sleep_for(1000ms);
  CHECK(p1 > 0);
  CHECK(watchdog_pings(r) == p1);
  CHECK(r.peer.count(hunter::kIdMotionCommand) > n);
  CHECK(r.last_speed() == 0.0);
  r.finish();
  // Causality: no WATCHDOG=1 arrived after the supervisor stopped for the stalled thread (the
  // gate's checks after the stall see no progress; the stall detection comes later).
  const auto ts = r.transitions();
  std::int64_t stop_t = 0;
  for (const auto& t : ts)
    if (t.state == cahsor::supervisor_state_t::STATE_CONTROLLED_STOP && t.reason.code == 30)
      stop_t = t.t_ns;
  REQUIRE(stop_t != 0);
  for (const auto& m : r.notify.messages())
    if (m.text == "WATCHDOG=1") CHECK(to_ns(m.t) < stop_t);
  // And health says so: the reports after the stop are not watchdog_ok.
  bool reported = false;
  for (const auto& h : r.health()) {
    if (h.t_ns <= stop_t) continue;
    reported = true;
    CHECK_FALSE(h.watchdog_ok);
  }
  CHECK(reported);
}

TEST_CASE("cahsord with a hung control thread stops 0x111 and WATCHDOG") {
  Rig r("stall-control", {"CAHSOR_TEST_STALL=control:2500"});
  r.engage_and_drive(60);
  REQUIRE(eventually([&] { return r.got("WATCHDOG=1"); }));
  const MonoTime stall = stall_time(r);
  REQUIRE(stall != MonoTime{});
  REQUIRE(eventually([&] { return r.logged("thread 'control' stalled"); }));
  // Nothing is sent once control hangs: the vehicle's own 500 ms command timeout stops it, and
  // systemd (no WATCHDOG=1) restarts the daemon. Frames and pings stop for good.
  std::this_thread::sleep_for(600ms);
  const std::size_t frames = r.peer.received().size(), p1 = watchdog_pings(r);
  std::this_thread::sleep_for(1000ms);
  CHECK(r.peer.received().size() == frames);
  CHECK(watchdog_pings(r) == p1);
  CHECK(r.daemon->alive());
  r.finish();
  // Every frame the vehicle got was written by a tick before the hang (the hook fires after the
  // tick's frame went out): the CAN_TX log holds exactly those, all stamped before the stall.
  std::size_t tx = 0;
  for (const auto& e : read_log(r.dir + "/telemetry.lcmlog")) {
    if (e.channel != "CAHSOR_CAN_TX") continue;
    cahsor::can_frame_batch_t b;
    const int n = static_cast<int>(e.data.size());
    REQUIRE(b.decode(e.data.data(), 0, n) == n);
    for (const auto& f : b.frames) {
      CHECK(f.t_ns <= to_ns(stall));
      ++tx;
    }
  }
  CHECK(tx == frames);
}

TEST_CASE("cahsord refuses a bad configuration naming file line and key") {
  const std::string dir = make_workdir("badconfig");
  const std::string cfg = write_config(dir, "/tmp/none-imu", "/tmp/none-gps", kDaemonPort,
                                       kPeerPort, "telemetry:\n  health_period: 1000\n");
  Process p({cahsord_path(), "--config", cfg}, {}, dir + "/cahsord.log");
  CHECK(p.wait() == 2);
  INFO(p.log());
  CHECK(p.log().find(cfg + ":33:3: telemetry.health_period: unknown key") != std::string::npos);
}

TEST_CASE("cahsord runs the shared-control filter and publishes every decision on CAHSOR_FILTER") {
  TelemetryWatch watch({"CAHSOR_FILTER"});
  Rig r("filter", {}, true,
        std::string("filter:\n  enabled: true\nmodel:\n  weights: ") + CAHSOR_SHIPPED_WEIGHTS_FILE +
            "\n");
  REQUIRE(eventually([&] { return r.peer.count(hunter::kIdMotionCommand) > 10; }, 30s));
  r.peer.rc_speed_stick = 15;  // slow: whatever cap the filter's state brings
  for (int press = 0; press < 3 && r.peer.speed() < 0.05; ++press) {
    r.peer.rc_engage = false;
    std::this_thread::sleep_for(200ms);
    r.peer.rc_engage = true;
    eventually([&] { return r.peer.speed() > 0.05; }, 10s);
  }
  REQUIRE(r.peer.speed() > 0.05);
  // No camera: the filter runs on I, once the IMU window has filled for the first ψI.
  REQUIRE(eventually(
      [&] {
        for (const auto& d : watch.decoded<cahsor::filter_decision_t>("CAHSOR_FILTER"))
          if (d.outcome == cahsor::filter_decision_t::OUTCOME_PASSED ||
              d.outcome == cahsor::filter_decision_t::OUTCOME_ADJUSTED)
            return true;
        return false;
      },
      30s));
  std::this_thread::sleep_for(1500ms);
  CHECK(r.finish() == 0);
  CHECK(r.logged("filter: CAHSOR shared control"));
  CHECK(r.logged("perception: the inertial representation only"));
  int decisions = 0, cmds_named = 0, ran = 0;
  std::set<int> outcomes;
  cahsor::thread_health_t last_health;
  for (const auto& e : read_log(r.dir + "/telemetry.lcmlog")) {
    const int n = static_cast<int>(e.data.size());
    if (e.channel == "CAHSOR_FILTER") {
      cahsor::filter_decision_t d;
      REQUIRE(d.decode(e.data.data(), 0, n) == n);
      ++decisions;
      outcomes.insert(d.outcome);
      CHECK(d.model_id.rfind("tron@", 0) == 0);
      // No camera here: the I representation, from the inertial perception thread. Without a
      // fresh ψI (before the first, or one late on a loaded machine) the filter passes the
      // command through and says so; with one it decides.
      CHECK(d.representation == cahsor::supervisor_state_t::REPR_I);
      if (d.outcome == cahsor::filter_decision_t::OUTCOME_BYPASS) {
        CHECK(d.reason.code == 11);  // FILTER_BYPASS
        CHECK(d.chosen_speed_mps == d.human_speed_mps);
      } else {
        ++ran;
        CHECK(d.outcome != cahsor::filter_decision_t::OUTCOME_FAULT);
        CHECK(d.representation_t_ns > 0);
        // The human's command is evaluated first; the grid only when it is not feasible.
        CHECK(d.num_candidates >= 1);
      }
    }
    if (e.channel == "CAHSOR_CMD") {
      cahsor::filtered_command_t c;
      REQUIRE(c.decode(e.data.data(), 0, n) == n);
      cmds_named += c.filter_name == "cahsor+envelope";
    }
    if (e.channel == "CAHSOR_HEALTH") REQUIRE(last_health.decode(e.data.data(), 0, n) == n);
  }
  CHECK(decisions >= 50);  // every engaged tick
  CHECK(cmds_named >= 100);
  CHECK(ran >= 1);
  const auto* control = thread(last_health, "control");
  REQUIRE(control != nullptr);
  CHECK(control->allocations == 0);
  const auto* perception = thread(last_health, "perception");
  REQUIRE(perception != nullptr);
  CHECK(perception->started);
  CHECK(perception->allocations == 0);
}

TEST_CASE("cahsord refuses a bad weight file naming the file and the key") {
  const std::string dir = make_workdir("badweights");
  const std::string weights = dir + "/damaged.cahw";
  std::ofstream(weights, std::ios::binary) << "CAHSORWT not a weight file";
  const std::string cfg =
      write_config(dir, "/tmp/none-imu", "/tmp/none-gps", kDaemonPort, kPeerPort,
                   "filter:\n  enabled: true\nmodel:\n  weights: damaged.cahw\n");
  Process p({cahsord_path(), "--config", cfg}, {}, dir + "/cahsord.log");
  CHECK(p.wait() != 0);
  INFO(p.log());
  // Relative to the profile; the loader's reason after the key.
  CHECK(p.log().find(cfg + ": model.weights: " + weights) != std::string::npos);
  CHECK(p.log().find("filter: CAHSOR shared control") == std::string::npos);
}

TEST_CASE("cahsord waits for absent serial devices without busy looping or allocating") {
  Rig r("late-sensors", {}, true, "", /*late_sensors=*/true);
  REQUIRE(eventually([&] { return r.logged("imu: " + r.dir + "/imu lost"); }));
  REQUIRE(eventually([&] { return r.logged("gps: " + r.dir + "/gps lost"); }));
  // Two health reports (1 Hz) while the devices are absent.
  std::this_thread::sleep_for(2500ms);
  CHECK(r.peer.count(hunter::kIdControlMode) == 0);  // the IMU is required: not ready without it
  const MonoTime plugged = SteadyClock::instance().now();
  r.plug_sensors();
  REQUIRE(eventually([&] { return r.logged("imu: " + r.dir + "/imu open"); }));
  REQUIRE(eventually([&] { return r.logged("gps: " + r.dir + "/gps open"); }));
  REQUIRE(eventually([&] { return r.peer.count(hunter::kIdControlMode) == 1; }));
  std::this_thread::sleep_for(2500ms);  // two more health reports with the devices present
  CHECK(r.finish() == 0);
  const std::string log = r.daemon->log();
  INFO(log);
  // Each loss is logged once, not once per reopen attempt.
  for (const std::string dev : {"imu", "gps"}) {
    std::size_t n = 0;
    for (std::size_t p = log.find(dev + ": " + r.dir + "/" + dev + " lost"); p != std::string::npos;
         p = log.find(dev + ": " + r.dir + "/" + dev + " lost", p + 1))
      ++n;
    CHECK(n == 1);
  }
  const auto hs = r.health();
  int absent_reports = 0, present_reports = 0;
  for (const auto& h : hs) {
    const auto* control = thread(h, "control");
    const auto* imu = thread(h, "imu");
    const auto* gps = thread(h, "gps");
    REQUIRE(control != nullptr);
    REQUIRE(imu != nullptr);
    REQUIRE(gps != nullptr);
    if (control->loops == 0) continue;  // the first report, before the threads looped
    INFO("control " << control->loops << " imu " << imu->loops << " gps " << gps->loops);
    if (from_ns(h.t_ns) < plugged) {
      ++absent_reports;
      // Absent device: one iteration per 50 ms wait slice, i.e. fewer than the 50 Hz control
      // thread's (the busy loop ran ~100x more).
      CHECK(imu->loops <= control->loops);
      CHECK(gps->loops <= control->loops);
    } else {
      ++present_reports;
    }
    // Neither the reopen attempts nor the first open nor the data path allocate.
    CHECK(imu->allocations == 0);
    CHECK(gps->allocations == 0);
  }
  CHECK(absent_reports >= 1);
  CHECK(present_reports >= 1);
}

// Each step waits for the daemon's own account of it (its telemetry as published), never for a
// wall-clock gap: a loaded machine makes the test slower, not flaky. The limits only bound a hung
// daemon.
TEST_CASE("cahsord camera and perception follow LCM JPEG frames and degrade on camera loss") {
  CameraPeer camera;
  TelemetryWatch watch(
      {"CAHSOR_PERCEPTION", "CAHSOR_HEALTH", "CAHSOR_SUPERVISOR", "CAHSOR_REPRESENTATION"});
  // With the shipped model: perception computes the representation on the same frames.
  Rig r("camera", {}, true,
        kCameraConfig + "model:\n  weights: " + std::string(CAHSOR_SHIPPED_WEIGHTS_FILE) + "\n");
  r.engage_and_drive(60);
  auto supervisor = [&] { return newest<cahsor::supervisor_state_t>(watch, "CAHSOR_SUPERVISOR"); };
  auto active_fresh = [&] {
    const auto s = supervisor();
    return s && s->state == cahsor::supervisor_state_t::STATE_ACTIVE &&
           (s->flags & kCameraStaleFlag) == 0;
  };
  // Frames fresh: ACTIVE (not degraded), patch sets coming. Then the camera stops: the daemon
  // flags the camera stale (after camera.timeout_ms) and degrades; it comes back, and so does
  // ACTIVE.
  REQUIRE(eventually([&] { return active_fresh() && watch.count("CAHSOR_PERCEPTION") >= 3; }, 30s));
  // Driving about 0.9 m/s, the footprint at t + 0.4 s is in the frames of about a second before:
  // a ψVS once the vehicle has driven that far.
  // `part`: a flag of representation_t; true once a published record has it set.
  auto renewed = [&](auto part) {
    return eventually(
        [&] {
          for (const auto& p : watch.decoded<cahsor::representation_t>("CAHSOR_REPRESENTATION"))
            if (p.*part) return true;
          return false;
        },
        30s);
  };
  REQUIRE(renewed(&cahsor::representation_t::vs_renewed));
  // ... and a ψI once the IMU window has filled (2 s at 200 Hz; later on a loaded machine).
  REQUIRE(renewed(&cahsor::representation_t::i_renewed));
  const std::size_t sent_before_gap = camera.sent().size();
  camera.stream(false);
  REQUIRE(eventually(
      [&] {
        const auto s = supervisor();
        return s && s->state == cahsor::supervisor_state_t::STATE_DEGRADED &&
               (s->flags & kCameraStaleFlag) != 0;
      },
      30s));
  camera.stream(true);
  REQUIRE(eventually(active_fresh, 30s));
  // The camera stops for good: perception takes the last frame published, and a health report
  // comes after that patch set.
  camera.stream(false);
  const auto sent = camera.sent();
  REQUIRE(sent.size() > sent_before_gap);
  REQUIRE(eventually(
      [&] {
        const auto p = newest<cahsor::perception_t>(watch, "CAHSOR_PERCEPTION");
        const auto h = newest<cahsor::thread_health_t>(watch, "CAHSOR_HEALTH");
        return p && h && p->sender_t_ns == sent.back().t_ns && h->t_ns > p->t_ns;
      },
      30s));
  CHECK(r.finish() == 0);

  // Perception: one record per patch set, each cut from a published frame, in order; the
  // shared-control patch has that frame's colour; the last frame published is the last cut.
  const auto recs = watch.decoded<cahsor::perception_t>("CAHSOR_PERCEPTION");
  REQUIRE(recs.size() >= 3);
  std::map<std::int64_t, cv::Vec3d> colour;
  for (const auto& s : sent)
    colour[s.t_ns] = s.rgb;
  std::int64_t prev_sender = 0, prev_seq = 0;
  for (const auto& p : recs) {
    INFO("perception seq " << p.seq << " sender_t_ns " << p.sender_t_ns);
    REQUIRE(colour.count(p.sender_t_ns) == 1);
    CHECK(p.sender_t_ns > prev_sender);
    CHECK(p.seq == prev_seq + 1);
    CHECK(p.frame_t_ns >= p.sender_t_ns);  // received after it was captured (same clock)
    CHECK(p.rows == 0);                    // no planner: no grid is cut (its one reader)
    CHECK(p.cols == 0);
    CHECK(p.vehicle_visible == 1.0f);
    const cv::Vec3d& c = colour[p.sender_t_ns];
    for (int i = 0; i < 3; ++i)
      CHECK(p.vehicle_mean_rgb[i] == Approx(c[i]).margin(0.03));
    prev_sender = p.sender_t_ns;
    prev_seq = p.seq;
  }
  CHECK(recs.back().sender_t_ns == sent.back().t_ns);

  // The representation: ψVS from published frames (the capture stamp is the sender's), at
  // least 90 % of the footprint in view, with its novelty; ψI once the IMU window filled (2 s
  // at 200 Hz); every step timed.
  const auto reps = watch.decoded<cahsor::representation_t>("CAHSOR_REPRESENTATION");
  REQUIRE(!reps.empty());
  int vs = 0, in = 0;
  for (const auto& p : reps) {
    INFO("representation seq " << p.seq << " vs_status " << int{p.vs_status});
    CHECK(p.predict_ahead_s == Approx(0.4f));
    CHECK(p.compute_us >= 0);
    if (p.vs_renewed) {
      ++vs;
      CHECK(p.vs_status == 0);
      CHECK(colour.count(p.vs_frame_t_ns) == 1);
      CHECK(p.vs_t_ns >= p.vs_frame_t_ns);
      CHECK(p.patch_visible >= 0.9f);
      CHECK(p.novelty_vs > 0.0f);
      CHECK(p.speed_vx >= 0.0f);  // forward only here (slowing down at the end included)
    }
    if (p.i_renewed) {
      ++in;
      CHECK(p.i_t_ns > 0);
      CHECK(p.novelty_i > 0.0f);
    }
  }
  CHECK(vs > 0);
  CHECK(in > 0);
  CHECK(reps.back().novelty_vsi > 0.0f);

  // Health: camera and perception ran; perception allocates nothing after start.
  const auto hs = watch.decoded<cahsor::thread_health_t>("CAHSOR_HEALTH");
  REQUIRE(!hs.empty());
  const auto* cam = thread(hs.back(), "camera");
  const auto* per = thread(hs.back(), "perception");
  REQUIRE(cam != nullptr);
  REQUIRE(per != nullptr);
  CHECK(cam->started);
  CHECK(per->started);
  CHECK(cam->loops > 0);
  // One loop per patch set: the report counts the patch sets published before it (the one being
  // published while it was taken may or may not be in).
  std::int64_t before_report = 0;
  for (const auto& p : recs)
    before_report += p.t_ns <= hs.back().t_ns ? 1 : 0;
  CHECK(per->loops >= before_report - 1);
  CHECK(per->loops <= before_report);
  CHECK(per->overruns >= 0);  // frames replaced before perception took them, counted
  CHECK(per->overruns <= recs.back().frames_skipped);
  CHECK(per->allocations == 0);

  // Camera loss while driving: ACTIVE -> DEGRADED (camera frame stale, representation VSI -> I,
  // speed capped), and back to ACTIVE when frames return, each with its reason.
  std::vector<cahsor::supervisor_state_t> ts;
  for (const auto& m : watch.decoded<cahsor::supervisor_state_t>("CAHSOR_SUPERVISOR"))
    if (m.reason.code != 0) ts.push_back(m);
  CHECK(has_transition(ts, cahsor::supervisor_state_t::STATE_ACTIVE, R::ENGAGE_EDGE));
  bool degraded = false, recovered = false;
  for (const auto& t : ts) {
    if (t.state == cahsor::supervisor_state_t::STATE_DEGRADED && t.reason.code == 23) {
      degraded = true;
      CHECK(t.representation == cahsor::supervisor_state_t::REPR_I);
      CHECK(t.reason.text.find("camera frame stale") != std::string::npos);
    }
    if (degraded && t.state == cahsor::supervisor_state_t::STATE_ACTIVE &&
        t.reason.code == R::RECOVERED)
      recovered = true;
  }
  CHECK(degraded);
  CHECK(recovered);
}

// A V4L2 or file camera is seen by nobody but the daemon: with camera.record_hz its frames go
// out on CAHSOR_CAMERA (JPEG, the calibration's size, the capture time), so that a drive's
// recording carries the views the dataset builder cuts.
TEST_CASE("cahsord republishes a video camera's frames for the recording (camera.record_hz)") {
  const std::string video = make_workdir("camera-video") + "/front.avi";
  {
    cv::VideoWriter w(video, cv::CAP_FFMPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 10.0,
                      cv::Size(320, 240));
    REQUIRE(w.isOpened());
    for (int k = 0; k < 300; ++k)  // read unpaced: typically several 200 ms periods' worth
      w.write(cv::Mat(240, 320, CV_8UC3, cv::Scalar(40 + k % 200, 90, 160)));
  }
  std::string config = kCameraConfig;
  config.replace(config.find("source: lcm"), 11, "source: video\n  device: " + video);
  config.replace(config.find("timeout_ms: 300"), 15, "timeout_ms: 300\n  record_hz: 5");
  TelemetryWatch watch({"CAHSOR_CAMERA"});
  const MonoTime t0 = SteadyClock::instance().now();
  Rig r("camera-record", {}, true, config);
  REQUIRE(eventually([&] { return watch.count("CAHSOR_CAMERA") >= 1; }, 30s));
  CHECK(r.finish() == 0);
  const auto images = watch.decoded<cahsor::image_t>("CAHSOR_CAMERA");
  REQUIRE(!images.empty());
  for (const auto& m : images) {
    CHECK(m.width == 160);
    CHECK(m.height == 120);
    CHECK(m.t_ns > to_ns(t0));
    REQUIRE(m.encoding == cahsor::image_t::ENCODING_JPEG);
    const std::vector<std::uint8_t> jpeg(m.data.begin(), m.data.end());
    const cv::Mat img = cv::imdecode(jpeg, cv::IMREAD_COLOR);
    REQUIRE(!img.empty());
    CHECK(img.size() == cv::Size(160, 120));
  }
  // The file is read faster than real time: at most one frame per 200 ms of capture time.
  for (std::size_t i = 1; i < images.size(); ++i)
    CHECK(images[i].t_ns - images[i - 1].t_ns >= 200'000'000 - 1'000'000);
}

namespace {
// An authenticated request under `key` (the daemon's epoch learnt from CAHSOR_AUTH).
void request_fault_clear(const bridge::auth::Key& key) {
  bridge::auth::AuthLcmPublisher pub("udpm://239.255.76.67:7667?ttl=0", key, "CAHSOR_FAULT_CLEAR");
  REQUIRE(pub.good());
  REQUIRE(pub.wait_for_epoch(5000));
  cahsor::fault_clear_request_t m;
  m.t_ns = to_ns(SteadyClock::instance().now());
  m.requester = "daemon_it";
  REQUIRE(pub.publish(m));
}
std::size_t reason_index(const std::vector<cahsor::supervisor_state_t>& ts, int code,
                         std::size_t from = 0) {
  for (std::size_t i = from; i < ts.size(); ++i)
    if (ts[i].reason.code == code) return i;
  return ts.size();
}

}  // namespace

// Every pause waits for the daemon's own account (its telemetry as published) of what the next
// step needs it to have seen, never for a wall-clock gap.
TEST_CASE("cahsord clears a latched vehicle fault with 0x441 on a safe operator request") {
  TelemetryWatch watch({"CAHSOR_VEHICLE_STATE", "CAHSOR_HUMAN_CMD", "CAHSOR_CAN_RX"});
  Rig r("fault-clear", {}, true,
        "auth:\n  key_file: @KEY@\n"
        "fault_clear:\n  lcm_channel: CAHSOR_FAULT_CLEAR\n  rc_switch: swd\n"
        "  rc_position: down\n");
  const bridge::auth::Key key = bridge::auth::load_key(r.key_path());
  r.peer.latch_faults = true;
  r.engage_and_drive(60);
  // Driving: refused, and nothing is sent.
  request_fault_clear(key);
  REQUIRE(eventually([&] { return r.logged("fault clear (LCM) refused: state active"); }));
  // A fault while driving: stop. Its cause goes away, but the vehicle keeps it latched: FAULT.
  r.peer.error_code = hunter::kSeErrSteerDriverComm;
  REQUIRE(eventually([&] { return r.last_speed() == 0.0 && r.peer.speed() < 0.01; }));
  r.peer.error_code = 0;
  // The daemon runs on, with fresh feedback still reporting the latched bit, for longer than
  // fault_clear_hold (500 ms) by its own clock: a latch does not clear alone.
  const MonoTime cause_gone = SteadyClock::instance().now();
  REQUIRE(eventually(
      [&] {
        const auto v = newest<cahsor::vehicle_state_t>(watch, "CAHSOR_VEHICLE_STATE");
        return v && v->system_t_ns > to_ns(cause_gone + 1500ms);
      },
      30s));
  CHECK(r.last_speed() == 0.0);
  CHECK(r.peer.count(hunter::kIdFaultClear) == 0);
  // Somebody without the key asks: refused before the supervisor ever sees it.
  bridge::auth::Key wrong;
  wrong.bytes.fill(0x5A);
  request_fault_clear(wrong);
  REQUIRE(eventually([&] { return r.logged("fault clear request refused: bad MAC"); }));
  CHECK(r.peer.count(hunter::kIdFaultClear) == 0);
  // The operator asks, at standstill, with the operator tool: one 0x441 (SE code 0x00, DLC 8),
  // the latch clears, READY.
  {
    const std::string cmd = std::string(CAHSOR_BINARY_DIR) +
                            "/tools/cahsor-auth/cahsor-auth fault-clear --key " + r.key_path() +
                            " --requester daemon_it --wait-ms 5000";
    CHECK(std::system(cmd.c_str()) == 0);
  }
  REQUIRE(eventually([&] { return r.peer.count(hunter::kIdFaultClear) == 1; }));
  REQUIRE(eventually([&] { return r.logged("after the fault clear"); }));
  // READY again (the first READY was at start); only then does a new engage edge count.
  REQUIRE(eventually([&] { return r.times_logged("waiting_for_sensors -> ready") == 2; }));
  r.peer.rc_engage = false;  // a new engage edge drives again, once the daemon saw the release
  const MonoTime released = SteadyClock::instance().now();
  REQUIRE(eventually(
      [&] {
        const auto h = newest<cahsor::human_command_t>(watch, "CAHSOR_HUMAN_CMD");
        return h && h->t_ns > to_ns(released) && !h->engage;
      },
      30s));
  r.peer.rc_engage = true;
  REQUIRE(eventually([&] { return r.last_speed() > 0.2; }));

  // Again with the RC gesture (SWD down), with the cause still present at the first try.
  r.peer.error_code = hunter::kSeErrSteerDriverComm;
  REQUIRE(eventually([&] { return r.last_speed() == 0.0 && r.peer.speed() < 0.01; }));
  r.peer.rc_swd_down = true;  // cause present: the vehicle keeps the bit, the daemon says so
  REQUIRE(eventually([&] { return r.peer.count(hunter::kIdFaultClear) == 2; }));
  REQUIRE(eventually([&] {
    return r.logged("vehicle reports state 0, error code 0x0008 after the fault clear");
  }));
  r.peer.rc_swd_down = false;
  r.peer.error_code = 0;
  const std::size_t batches = watch.count("CAHSOR_CAN_RX");
  const MonoTime swd_up = SteadyClock::instance().now();
  REQUIRE(
      eventually([&] { return rc_swd_seen(watch, batches, swd_up, hunter::SwitchPos::kUp); }, 30s));
  // An operator's second gesture: at least kFaultClearMinInterval after the last 0x441 (a sooner
  // one is refused with its reason, FaultClearProtocol).
  std::this_thread::sleep_for(150ms);
  r.peer.rc_swd_down = true;  // second gesture, cause gone
  REQUIRE(eventually([&] { return r.peer.count(hunter::kIdFaultClear) == 3; }));
  REQUIRE(eventually([&] {  // the vehicle's answer (its next 0x211) to the third one
    const std::string log = r.daemon->log();
    const std::string done = "vehicle reports state 0, error code 0x0000 after the fault clear";
    const auto first = log.find(done);
    return first != std::string::npos && log.find(done, first + 1) != std::string::npos;
  }));
  CHECK(r.finish() == 0);

  // Every 0x441 went out at standstill, after zero commands (never while a motion command was
  // non-zero), with the codec's layout.
  const auto rx = r.peer.received();
  double last_cmd = -1.0;
  int clears = 0;
  for (const auto& f : rx) {
    if (f.frame.id() == hunter::kIdMotionCommand) {
      last_cmd =
          std::get<hunter::MotionCommand>(*hunter::HunterCodec::decode_frame(f.frame).message)
              .speed_mps;
    } else if (f.frame.id() == hunter::kIdFaultClear) {
      ++clears;
      CHECK(last_cmd == 0.0);
      CHECK(f.frame == hunter::HunterCodec::encode(hunter::FaultClearCommand{0x00}).frame);
    }
  }
  CHECK(clears == 3);
  // The published story, in order: refused (driving) -> FAULT -> sent -> done -> WAITING
  // (recovered) -> READY; then sent (RC) -> failed -> sent -> done.
  const auto ts = r.transitions();
  const std::size_t refused = reason_index(ts, R::FAULT_CLEAR_REFUSED);
  const std::size_t fault = reason_index(ts, 25, refused);
  const std::size_t sent = reason_index(ts, R::FAULT_CLEAR_SENT, fault);
  const std::size_t done = reason_index(ts, R::FAULT_CLEAR_DONE, sent);
  const std::size_t waiting = reason_index(ts, R::RECOVERED, done);
  const std::size_t ready = reason_index(ts, R::SENSORS_OK, waiting);
  CHECK(ready < ts.size());
  CHECK(ts[sent].reason.text.find("fault clear (LCM)") != std::string::npos);
  CHECK(ts[sent].state == cahsor::supervisor_state_t::STATE_FAULT);
  CHECK(ts[waiting].state == cahsor::supervisor_state_t::STATE_WAITING_FOR_SENSORS);
  const std::size_t sent_rc = reason_index(ts, R::FAULT_CLEAR_SENT, ready);
  const std::size_t failed = reason_index(ts, R::FAULT_CLEAR_FAILED, sent_rc);
  const std::size_t sent_rc2 = reason_index(ts, R::FAULT_CLEAR_SENT, failed);
  const std::size_t done2 = reason_index(ts, R::FAULT_CLEAR_DONE, sent_rc2);
  CHECK(done2 < ts.size());
  if (sent_rc < ts.size())
    CHECK(ts[sent_rc].reason.text.find("fault clear (RC)") != std::string::npos);
}
