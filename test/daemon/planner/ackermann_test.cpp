// The planner's kinematic model against closed forms: a straight line, a circle of the
// Ackermann radius, the first-order speed lag, the steering slew and limit.
#include <catch2/catch.hpp>

#include <cmath>

#include "cahsor/daemon/planner/ackermann.hpp"

using namespace cahsor::daemon::planner;

namespace {
AckermannParams hunter() {
  AckermannParams p;
  p.wheelbase_m = 0.55;
  p.track_m = 0.48;
  p.max_steer_rad = 0.4;
  p.max_steer_rate_radps = 1.2;
  p.speed_tau_s = 0.35;
  return p;
}
}  // namespace

TEST_CASE("Ackermann curvature: rear-axle radius L/tan(inner) + T/2, signed", "[planner]") {
  const AckermannParams p = hunter();
  const double r = 0.55 / std::tan(0.3) + 0.24;
  CHECK(ackermann_curvature(p, 0.3) == Approx(1.0 / r));
  CHECK(ackermann_curvature(p, -0.3) == Approx(-1.0 / r));
  CHECK(ackermann_curvature(p, 0.0) == 0.0);
}

TEST_CASE("Ackermann rollout: straight at constant speed", "[planner]") {
  AckermannParams p = hunter();
  const AckermannModel m(p, 0.15);
  VehicleState s;
  s.yaw = 0.7;
  s.v = 2.0;
  for (int i = 0; i < 8; ++i)
    s = m.step(s, 2.0, 0.0);
  CHECK(s.x == Approx(2.0 * 1.2 * std::cos(0.7)));
  CHECK(s.y == Approx(2.0 * 1.2 * std::sin(0.7)));
  CHECK(s.yaw == Approx(0.7));
  CHECK(s.v == Approx(2.0));
}

TEST_CASE("Ackermann rollout: held steering traces the circle of its radius", "[planner]") {
  const AckermannParams p = hunter();
  const AckermannModel m(p, 0.05);
  VehicleState s;
  s.v = 1.5;
  s.steer = 0.25;
  const double r = p.wheelbase_m / std::tan(0.25) + p.track_m / 2;
  double t = 0;
  for (int i = 0; i < 200; ++i) {
    s = m.step(s, 1.5, 0.25);
    t += 0.05;
    // Centre of the circle at (0, r): every point on it.
    REQUIRE(std::hypot(s.x, s.y - r) == Approx(r).margin(1e-9));
  }
  CHECK(s.yaw == Approx(1.5 * t / r));
}

TEST_CASE("Ackermann rollout: first-order speed lag and steering slew", "[planner]") {
  const AckermannParams p = hunter();
  const AckermannModel m(p, 0.1);
  VehicleState s;
  for (int i = 1; i <= 10; ++i) {
    s = m.step(s, 3.0, 1.0);  // beyond the steering limit
    CHECK(s.v == Approx(3.0 * (1.0 - std::exp(-0.1 * i / 0.35))));
    CHECK(s.steer == Approx(std::min(0.4, 1.2 * 0.1 * i)));
  }
  AckermannParams instant = p;
  instant.speed_tau_s = 0.0;
  const AckermannModel m0(instant, 0.1);
  CHECK(m0.step(VehicleState{}, 2.5, 0.0).v == 2.5);
}
