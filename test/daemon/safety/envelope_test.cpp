// The classic envelope: every limit at its boundary, with simulated ticks (no time source).
// go() is one frame that went out (filter, then commit).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>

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
Command go(Envelope& e, const Command& desired, const FilterContext& c, ClampReasons& r) {
  const Command out = e.filter(desired, c, r);
  e.commit();
  return out;
}
}  // namespace

TEST_CASE("Envelope: a command inside every limit passes unchanged with no reason") {
  Envelope e(limits());
  e.reset({1.0, 0.1});
  ClampReasons r;
  const Command out = go(e, {1.01, 0.11}, ctx(), r);
  CHECK(out.speed_mps == Approx(1.01));
  CHECK(out.steer_rad == Approx(0.11));
  CHECK(r.size() == 0);
}

TEST_CASE("Envelope: speed limits forward and reverse, and the cap, each with its reason") {
  Envelope e(limits());
  e.reset({2.0, 0.0});
  ClampReasons r;
  CHECK(go(e, {2.5, 0.0}, ctx(), r).speed_mps == Approx(2.0));
  CHECK(r.contains(ReasonCode::kClampSpeed));
  CHECK_FALSE(r.contains(ReasonCode::kClampAccel));

  Envelope rev(limits());
  rev.reset({-0.5, 0.0});
  r.clear();
  CHECK(go(rev, {-1.0, 0.0}, ctx(), r).speed_mps == Approx(-0.5));
  CHECK(r.contains(ReasonCode::kClampSpeed));

  Envelope capped(limits());
  capped.reset({1.0, 0.0});
  r.clear();
  CHECK(go(capped, {1.5, 0.0}, ctx(1.0), r).speed_mps == Approx(1.0));
  CHECK(r.contains(ReasonCode::kClampSpeedCap));
  CHECK_FALSE(r.contains(ReasonCode::kClampSpeed));
}

TEST_CASE("Envelope: acceleration and deceleration per frame") {
  Envelope e(limits());
  ClampReasons r;
  // From 0, max accel 1 m/s2 at 20 ms: +0.02 m/s per frame.
  Command out = go(e, {2.0, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(0.02));
  CHECK(r.contains(ReasonCode::kClampAccel));
  // Exactly at the limit: no reason.
  r.clear();
  out = go(e, {0.04, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(0.04));
  CHECK(r.size() == 0);
  // Deceleration: 2 m/s2 -> -0.04 per frame.
  e.reset({1.0, 0.0});
  r.clear();
  out = go(e, {0.0, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(0.96));
  CHECK(r.contains(ReasonCode::kClampAccel));
  // Reverse: |v| increasing uses accel.
  e.reset({0.0, 0.0});
  out = go(e, {-0.5, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(-0.02));
}

TEST_CASE("Envelope: jerk limits the onset of acceleration, never its release") {
  EnvelopeLimits l = limits();
  l.max_jerk_mps3 = 10.0;  // 0.2 m/s2 per 20 ms frame
  Envelope e(l);
  ClampReasons r;
  Command out = go(e, {2.0, 0.0}, ctx(), r);
  CHECK(e.last_accel() == Approx(0.2));
  CHECK(out.speed_mps == Approx(0.004));
  CHECK(r.contains(ReasonCode::kClampJerk));
  for (int i = 0; i < 10; ++i)
    go(e, {2.0, 0.0}, ctx(), r);
  CHECK(e.last_accel() == Approx(1.0));  // reached max accel
  // Release: target = current speed -> acceleration drops to 0 at once, no jerk clamp.
  r.clear();
  const double v = e.last().speed_mps;
  out = go(e, {v, 0.0}, ctx(), r);
  CHECK(out.speed_mps == Approx(v));
  CHECK(e.last_accel() == Approx(0.0).margin(1e-9));
  CHECK_FALSE(r.contains(ReasonCode::kClampJerk));
}

TEST_CASE("Envelope: steering limit and steering rate") {
  Envelope e(limits());
  ClampReasons r;
  // Rate 1 rad/s at 20 ms: 0.02 rad per frame.
  Command out = go(e, {0.0, 0.3}, ctx(), r);
  CHECK(out.steer_rad == Approx(0.02));
  CHECK(r.contains(ReasonCode::kClampSteerRate));
  e.reset({0.0, 0.39});
  r.clear();
  out = go(e, {0.0, 0.9}, ctx(), r);
  CHECK(out.steer_rad == Approx(0.4));
  CHECK(r.contains(ReasonCode::kClampSteer));
  CHECK_FALSE(r.contains(ReasonCode::kClampSteerRate));
  e.reset({0.0, -0.39});
  out = go(e, {0.0, -0.9}, ctx(), r);
  CHECK(out.steer_rad == Approx(-0.4));
}

TEST_CASE("Envelope: non-finite input becomes a stop target and holds the wheel") {
  Envelope e(limits());
  e.reset({1.0, 0.2});
  ClampReasons r;
  const Command out =
      go(e, {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()},
         ctx(), r);
  CHECK(r.contains(ReasonCode::kClampNotFinite));
  CHECK(out.speed_mps == Approx(0.96));  // decelerating toward 0
  CHECK(out.steer_rad == Approx(0.2));
  CHECK(std::isfinite(out.speed_mps));
}

TEST_CASE("Envelope: a controlled stop uses the stop deceleration and holds the wheel") {
  for (const double stop : {3.0, 1.0}) {  // above and below max_decel (2.0): stop_decel exactly
    EnvelopeLimits l = limits();
    l.stop_decel_mps2 = stop;
    Envelope e(l);
    e.reset({1.0, 0.3});
    FilterContext c = ctx();
    c.stopping = true;
    ClampReasons r;
    Command out = go(e, {2.0, -0.3}, c, r);  // the desired command is ignored
    CHECK(out.speed_mps == Approx(1.0 - stop * 0.02));
    CHECK(out.steer_rad == Approx(0.3));
    int frames = 1;
    while (out.speed_mps > 0.0 && frames < 1000) {
      out = go(e, {}, c, r);
      ++frames;
    }
    CHECK(out.speed_mps == 0.0);
    CHECK(frames == static_cast<int>(std::ceil(1.0 / (stop * 0.02) - 1e-9)));
  }
}

TEST_CASE("Defect 10: a period that is not positive holds the last command") {
  for (const double dt : {0.0, -0.02, std::numeric_limits<double>::quiet_NaN(),
                          std::numeric_limits<double>::infinity()}) {
    Envelope e(limits());
    e.reset({1.0, 0.1});
    FilterContext c = ctx();
    c.dt_s = dt;
    ClampReasons r;
    const Command out = go(e, {2.0, 0.3}, c, r);
    CHECK(out == Command{1.0, 0.1});
    CHECK(std::isfinite(e.last_accel()));
    CHECK(r.contains(ReasonCode::kClampBadPeriod));
    // The next good period continues normally.
    r.clear();
    CHECK(go(e, {2.0, 0.1}, ctx(), r).speed_mps == Approx(1.02));
  }
}

TEST_CASE("Defect 10: a bad period holds the command that went out, not a later proposal") {
  Envelope e(limits());
  e.reset({1.0, 0.1});
  ClampReasons r;
  REQUIRE(e.filter({2.0, 0.3}, ctx(), r).speed_mps == Approx(1.02));  // proposed, never sent
  FilterContext bad = ctx();
  bad.dt_s = 0.0;
  CHECK(go(e, {2.0, 0.3}, bad, r) == Command{1.0, 0.1});
  CHECK(e.last_accel() == 0.0);  // nor the proposal's acceleration
}

TEST_CASE("Envelope: a reset forgets the acceleration and any proposal made before it") {
  Envelope e(limits());
  ClampReasons r;
  go(e, {2.0, 0.3}, ctx(), r);
  REQUIRE(e.last_accel() == Approx(1.0));
  REQUIRE(e.filter({2.0, 0.3}, ctx(), r).speed_mps == Approx(0.04));  // proposed, never sent
  e.reset({0.5, -0.1});
  CHECK(e.last() == Command{0.5, -0.1});
  CHECK(e.last_accel() == 0.0);
  e.commit();  // nothing proposed since the reset: the base stays
  CHECK(e.last() == Command{0.5, -0.1});
  CHECK(e.last_accel() == 0.0);
  // The same after a stop resync.
  REQUIRE(e.filter({1.0, -0.1}, ctx(), r).speed_mps == Approx(0.52));
  REQUIRE(e.resync_stop(0.1));
  e.commit();
  CHECK(e.last() == Command{0.1, -0.1});
}

TEST_CASE("Envelope: a proposal that is not committed does not move the base") {
  Envelope e(limits());
  ClampReasons r;
  for (int i = 0; i < 5; ++i)
    CHECK(e.filter({2.0, 0.3}, ctx(), r).speed_mps == Approx(0.02));  // never sent
  CHECK(e.last() == Command{});
  e.commit();
  CHECK(e.last().speed_mps == Approx(0.02));
  CHECK(e.last().steer_rad == Approx(0.02));
  CHECK(e.last_accel() == Approx(1.0));
}

TEST_CASE("Envelope: a stop ramp resyncs down to the measured speed, never up") {
  Envelope e(limits());
  e.reset({1.5, 0.0});
  CHECK(e.resync_stop(0.2));  // vehicle much slower: continue from 0.2
  CHECK(e.last().speed_mps == 0.2);
  CHECK_FALSE(e.resync_stop(1.0));  // faster than the command: never raised
  CHECK(e.last().speed_mps == 0.2);
  CHECK_FALSE(e.resync_stop(0.05));  // within ramp_resync_mps (0.2): keep the ramp
  e.reset({1.0, 0.0});
  CHECK(e.resync_stop(-0.3));  // the other side of zero: nothing to ramp down from
  CHECK(e.last().speed_mps == 0.0);
  e.reset({-0.5, 0.0});
  CHECK(e.resync_stop(-0.1));  // reverse works the same way
  CHECK(e.last().speed_mps == -0.1);
  e.reset({-0.5, 0.0});
  CHECK(e.resync_stop(0.1));  // rolling forward under a reverse command: from zero
  CHECK(e.last().speed_mps == 0.0);
  CHECK_FALSE(e.resync_stop(std::numeric_limits<double>::quiet_NaN()));
  e.reset({});
  CHECK_FALSE(e.resync_stop(0.0));
}

TEST_CASE("Envelope: the stop resync at exactly ramp_resync_mps keeps the ramp") {
  EnvelopeLimits l = limits();
  l.ramp_resync_mps = 0.25;  // binary-exact, so the difference below is exactly the threshold
  Envelope e(l);
  e.reset({1.5, 0.0});
  CHECK_FALSE(e.resync_stop(1.25));
  CHECK(e.last().speed_mps == 1.5);
  CHECK(e.resync_stop(1.0));
  CHECK(e.last().speed_mps == 1.0);
  e.reset({-1.5, 0.0});
  CHECK_FALSE(e.resync_stop(-1.25));
  CHECK(e.resync_stop(-1.0));
  CHECK(e.last().speed_mps == -1.0);
}

TEST_CASE("Envelope: representation names") {
  CHECK(std::string(to_string(Representation::kVsi)) == "VSI");
  CHECK(std::string(to_string(Representation::kVs)) == "VS");
  CHECK(std::string(to_string(Representation::kI)) == "I");
  CHECK(std::string(to_string(Representation::kNone)) == "none");
}
