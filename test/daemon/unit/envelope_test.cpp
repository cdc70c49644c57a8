// The classic envelope: every limit at its boundary, with simulated ticks (no time source).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "cahsor/daemon/envelope.hpp"

using namespace cahsor::daemon;

namespace {
EnvelopeLimits limits() {
  EnvelopeLimits l;
  l.max_speed_fwd_mps = 2.0;
  l.max_speed_rev_mps = 0.5;
  l.max_steer_rad = 0.4;
  l.max_accel_mps2 = 1.0;
  l.max_decel_mps2 = 2.0;
  l.max_jerk_mps3 = 1000.0;  // effectively off unless a test sets it
  l.max_steer_rate_radps = 1.0;
  l.stop_decel_mps2 = 3.0;
  return l;
}
FilterContext ctx(double cap = 10.0) {
  FilterContext c;
  c.dt_s = 0.02;
  c.speed_cap_mps = cap;
  return c;
}
}  // namespace

TEST_CASE("Envelope: a command inside every limit passes unchanged with no reason") {
  Envelope e(limits());
  e.reset({1.0, 0.1});
  ClampReasons r;
  const Command out = e.filter({1.01, 0.11}, ctx(), r);
  CHECK(out.speed_mps == Approx(1.01));
  CHECK(out.steering_rad == Approx(0.11));
  CHECK(r.size() == 0);
}

TEST_CASE("Envelope: speed limits forward and reverse, and the cap, each with its reason") {
  Envelope e(limits());
  e.reset({2.0, 0.0});
  ClampReasons r;
  CHECK(e.filter({2.5, 0.0}, ctx(), r).speed_mps == Approx(2.0));
  CHECK(r.contains(ReasonCode::kClampSpeed));
  CHECK_FALSE(r.contains(ReasonCode::kClampAccel));

  Envelope rev(limits());
  rev.reset({-0.5, 0.0});
  r.clear();
  CHECK(rev.filter({-1.0, 0.0}, ctx(), r).speed_mps == Approx(-0.5));
  CHECK(r.contains(ReasonCode::kClampSpeed));

  Envelope capped(limits());
  capped.reset({1.0, 0.0});
  r.clear();
  CHECK(capped.filter({1.5, 0.0}, ctx(1.0), r).speed_mps == Approx(1.0));
  CHECK(r.contains(ReasonCode::kClampSpeedCap));
  CHECK_FALSE(r.contains(ReasonCode::kClampSpeed));
}

TEST_CASE("Envelope: acceleration and deceleration per frame") {
  Envelope e(limits());
  ClampReasons r;
  // From 0, max accel 1 m/s2 at 20 ms: +0.02 m/s per frame.
  Command out = e.filter({2.0, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(0.02));
  CHECK(r.contains(ReasonCode::kClampAccel));
  // Exactly at the limit: no reason.
  r.clear();
  out = e.filter({0.04, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(0.04));
  CHECK(r.size() == 0);
  // Deceleration: 2 m/s2 -> -0.04 per frame.
  e.reset({1.0, 0.0});
  r.clear();
  out = e.filter({0.0, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(0.96));
  CHECK(r.contains(ReasonCode::kClampAccel));
  // Reverse: |v| increasing uses accel.
  e.reset({0.0, 0.0});
  out = e.filter({-0.5, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(-0.02));
}

TEST_CASE("Envelope: jerk limits the onset of acceleration, never its release") {
  EnvelopeLimits l = limits();
  l.max_jerk_mps3 = 10.0;  // 0.2 m/s2 per 20 ms frame
  Envelope e(l);
  ClampReasons r;
  Command out = e.filter({2.0, 0.0}, ctx(), r);
  CHECK(e.last_accel() == Approx(0.2));
  CHECK(out.speed_mps == Approx(0.004));
  CHECK(r.contains(ReasonCode::kClampJerk));
  for (int i = 0; i < 10; ++i)
    e.filter({2.0, 0.0}, ctx(), r);
  CHECK(e.last_accel() == Approx(1.0));  // reached max accel
  // Release: target = current speed -> acceleration drops to 0 at once, no jerk clamp.
  r.clear();
  const double v = e.last().speed_mps;
  out = e.filter({v, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(v));
  CHECK(e.last_accel() == Approx(0.0).margin(1e-9));
  CHECK_FALSE(r.contains(ReasonCode::kClampJerk));
}

TEST_CASE("Envelope: steering limit and steering rate") {
  Envelope e(limits());
  ClampReasons r;
  // Rate 1 rad/s at 20 ms: 0.02 rad per frame.
  Command out = e.filter({0.0, 0.3}, ctx(), r);
  CHECK(out.steering_rad == Approx(0.02));
  CHECK(r.contains(ReasonCode::kClampSteerRate));
  e.reset({0.0, 0.39});
  r.clear();
  out = e.filter({0.0, 0.9}, ctx(), r);
  CHECK(out.steering_rad == Approx(0.4));
  CHECK(r.contains(ReasonCode::kClampSteer));
  CHECK_FALSE(r.contains(ReasonCode::kClampSteerRate));
  e.reset({0.0, -0.39});
  out = e.filter({0.0, -0.9}, ctx(), r);
  CHECK(out.steering_rad == Approx(-0.4));
}

TEST_CASE("Envelope: non-finite input becomes a stop target and holds the wheel") {
  Envelope e(limits());
  e.reset({1.0, 0.2});
  ClampReasons r;
  const Command out =
      e.filter({std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()},
               ctx(), r);
  CHECK(r.contains(ReasonCode::kClampNotFinite));
  CHECK(out.speed_mps == Approx(0.96));  // decelerating toward 0
  CHECK(out.steering_rad == Approx(0.2));
  CHECK(std::isfinite(out.speed_mps));
}

TEST_CASE("Envelope: a controlled stop uses the stop deceleration and holds the wheel") {
  Envelope e(limits());
  e.reset({1.0, 0.3});
  FilterContext c = ctx();
  c.stopping = true;
  ClampReasons r;
  Command out = e.filter({2.0, -0.3}, c, r);  // the desired command is ignored
  CHECK(out.speed_mps == Approx(1.0 - 3.0 * 0.02));
  CHECK(out.steering_rad == Approx(0.3));
  int frames = 1;
  while (out.speed_mps > 0.0 && frames < 1000) {
    out = e.filter({}, c, r);
    ++frames;
  }
  CHECK(out.speed_mps == 0.0);
  CHECK(frames == 17);  // ceil(1.0 / 0.06)
}
