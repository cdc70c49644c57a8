// The planner thread's body and the LCM course receiver: a plan per period at absolute deadlines
// (ManualPacer), overruns counted; an authentic, usable course_request_t becomes one
// CourseRequest, anything else is refused and counted.
#include <catch2/catch.hpp>

#include <cahsor/course_request_t.hpp>

#include <cmath>
#include <vector>

#include "cahsor/bridge/auth/message_auth.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/course_receiver.hpp"
#include "cahsor/daemon/planner_loop.hpp"
#include "manual_pacer.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {

DaemonConfig planner_config() {
  DaemonConfig c;
  c.supervisor.limits.max_steer_rad = 0.38;
  c.supervisor.limits.max_steer_rate_radps = 1.2;
  c.planner.enabled = true;
  c.planner.mode = PlannerMode::kVanilla;
  c.planner.rate_hz = 10.0;
  c.planner.cpus = {0, 0};  // pinning this test thread to CPU 0 is harmless
  Waypoint w;
  w.x_m = 20.0;
  c.waypoints = {w};
  return c;
}

bridge::auth::Key test_key() {
  bridge::auth::Key k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i)
    k.bytes[i] = static_cast<std::uint8_t>(0x30 + i);
  return k;
}

std::vector<std::uint8_t> signed_course(const course_request_t& in, std::int64_t epoch,
                                        bridge::auth::Signer& signer) {
  course_request_t m = in;
  m.epoch = epoch;
  m.session = signer.session();
  m.counter = signer.next_counter();
  std::fill(std::begin(m.mac), std::end(m.mac), 0);
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
  REQUIRE(m.encode(buf.data(), 0, static_cast<int>(buf.size())) >= 0);
  signer.sign(buf);
  return buf;
}

}  // namespace

TEST_CASE("PlannerLoop: one plan per period at absolute deadlines, overruns counted", "[planner]") {
  ManualClock clock;
  test::ManualPacer pacer(clock);
  Channels ch;
  const DaemonConfig c = planner_config();
  planner::PlannerModule m(c, nullptr, {}, {&ch.pose, nullptr, &ch.plan}, clock);
  PlannerLoop loop(m, c.planner.rate_hz, clock, pacer);
  const MonoTime t0 = clock.now();
  for (int i = 1; i <= 5; ++i) {
    PoseEstimate p;
    p.stamp = clock.now();
    p.valid = true;
    ch.pose.write(p);
    const LoopStep s = loop.step();
    CHECK(s.progressed);
    CHECK(s.overruns == 0);
    CHECK(clock.now() == t0 + 100ms * i);
  }
  CHECK(ch.plan.version() == 5);
  PlanCommand cmd;
  ch.plan.read(cmd);
  CHECK(cmd.stamp == t0 + 500ms);
  // Woken 150 ms after its deadline (t0 + 600 ms): the 700 ms boundary is missed, counted once,
  // and the next deadline is back on the grid.
  clock.advance(250ms);
  const LoopStep late = loop.step();
  CHECK(late.late_ns == 150'000'000);
  CHECK(late.overruns == 1);
  loop.step();
  CHECK(clock.now() == t0 + 800ms);
  CHECK_FALSE(loop.failed());
}

TEST_CASE(
    "CourseReceiver: an authentic course becomes a CourseRequest; forged or unusable ones "
    "are refused",
    "[planner]") {
  ManualClock clock;
  test::ManualPacer pacer(clock);
  Channels ch;
  DaemonConfig c = planner_config();
  c.planner.course_channel = "CAHSOR_COURSE";
  c.telemetry.lcm_url = "memq://";  // no network: on_message is driven directly
  AuthContext auth;
  auth.epoch = 4242;
  auth.key = test_key();
  CourseReceiver rx(c, auth, ch, clock, pacer);
  bridge::auth::Signer signer(*auth.key, "CAHSOR_COURSE");

  course_request_t m{};
  m.requester = "test";
  m.loop = true;
  course_waypoint_t a{}, b{};
  a.x_m = 5.0;
  b.x_m = 5.0;
  b.y_m = 5.0;
  m.waypoints = {a, b};
  m.num_waypoints = 2;
  auto bytes = signed_course(m, auth.epoch, signer);
  REQUIRE(rx.on_message(bytes.data(), static_cast<unsigned>(bytes.size())));
  planner::CourseRequest got;
  REQUIRE(ch.course_request.read(got) == 1);
  CHECK(got.count == 2);
  CHECK(got.loop);
  CHECK(got.waypoints[1].y_m == 5.0);
  CHECK(got.t == clock.now());
  // The same bytes again: a replay.
  CHECK_FALSE(rx.on_message(bytes.data(), static_cast<unsigned>(bytes.size())));
  // Altered after signing: bad MAC.
  auto forged = signed_course(m, auth.epoch, signer);
  forged[20] ^= 1;
  CHECK_FALSE(rx.on_message(forged.data(), static_cast<unsigned>(forged.size())));
  // Authentic but unusable: a NaN waypoint.
  m.waypoints[0].x_m = std::nan("");
  auto nan = signed_course(m, auth.epoch, signer);
  CHECK_FALSE(rx.on_message(nan.data(), static_cast<unsigned>(nan.size())));
  CHECK(ch.course_request.version() == 1);
  CHECK(rx.accepted() == 1);
  CHECK(rx.refused() == 3);
}
