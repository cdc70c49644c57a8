// The pose estimator (PoseEstimator::step) on hand-written topics: Ackermann dead reckoning, the
// IMU's yaw rate and attitude, GNSS into the local ENU frame with its origin, and the vehicle
// heading kept apart from the heading of motion.
#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>

#include "cahsor/daemon/pose_estimator.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace gps = cahsor::bridge::gps;

namespace {

struct Bench {
  Channels ch;
  PoseEstimatorConfig cfg;  // Hunter SE geometry, 100 ms wheel / IMU, 500 ms GNSS timeouts
  std::unique_ptr<PoseEstimator> pe;
  MonoTime now{100s};
  const gps::LocalEnuFrame world{gps::Geodetic{48.1, 11.5, 500.0}};
  Bench() { pe = std::make_unique<PoseEstimator>(cfg, ch); }
  void vehicle(double v, double steer) {
    VehicleFeedback fb;
    fb.motion_t = now;
    fb.linear_velocity_mps = v;
    fb.steering_angle_rad = steer;
    ch.vehicle.write(fb);
  }
  void imu(double yaw_rate, double roll, double pitch) {
    auto w = std::make_unique<ImuWindow>();
    w->stamp = now;
    w->count = 3;
    w->gyro_rads[2][2] = static_cast<float>(yaw_rate);  // the newest of 3
    w->gyro_rads[1][2] = 99.0f;                         // older: not used
    w->roll_rad = static_cast<float>(roll);
    w->pitch_rad = static_cast<float>(pitch);
    ch.imu_window.write(*w);
  }
  // A fix at ENU (e, n) of `world`, moving at (ve, vn).
  void fix(double e, double n, double ve = 0.0, double vn = 0.0) {
    const gps::Geodetic g = world.to_geodetic({e, n, 0.0});
    gps::GnssFix f;
    f.rx_time = now;
    f.position_valid = true;
    f.lat_deg = g.lat_deg;
    f.lon_deg = g.lon_deg;
    f.height_valid = true;
    f.height_ellipsoid_m = g.height_m;
    f.velocity_valid = true;
    f.vel_ned_mps = {vn, ve, 0.0};
    ch.gps_fix.write(f);
  }
  const PoseEstimate& step() {
    now += 20ms;
    pe->step(now);
    return pe->pose();
  }
  PoseEstimate topic() const {
    PoseEstimate p;
    ch.pose.read(p);
    return p;
  }
};

}  // namespace

TEST_CASE("ackermann_yaw_rate: the rear axle's centre on L / tan(inner) + W / 2") {
  CHECK(ackermann_yaw_rate(1.0, 0.0, 0.55, 0.48) == 0.0);
  const double d = 0.3;
  const double r = 0.55 / std::tan(d) + 0.24;
  CHECK(ackermann_yaw_rate(2.0, d, 0.55, 0.48) == Approx(2.0 / r));
  CHECK(ackermann_yaw_rate(2.0, -d, 0.55, 0.48) == Approx(-2.0 / r));  // right turn
  CHECK(ackermann_yaw_rate(-2.0, d, 0.55, 0.48) == Approx(-2.0 / r));  // reversing
}

TEST_CASE("PoseEstimator: wheel odometry alone dead-reckons from the start pose") {
  Bench b;
  b.step();  // the first step only sets the time
  for (int i = 0; i < 50; ++i) {
    b.vehicle(1.0, 0.0);
    b.step();
  }
  const PoseEstimate p = b.topic();
  CHECK(p.valid);
  CHECK_FALSE(p.gnss);
  CHECK_FALSE(p.origin_set);
  CHECK(p.x_m == Approx(1.0).margin(1e-9));
  CHECK(p.y_m == Approx(0.0).margin(1e-9));
  CHECK(p.vx_mps == 1.0);
  CHECK(p.seq == 51);
  CHECK(p.stamp == b.now);

  // Steering left: the heading turns at the Ackermann rate, and the track curves left.
  for (int i = 0; i < 50; ++i) {
    b.vehicle(1.0, 0.3);
    b.step();
  }
  const double rate = ackermann_yaw_rate(1.0, 0.3, 0.55, 0.48);
  CHECK(b.pe->pose().yaw_rate_rads == Approx(rate));
  CHECK(b.pe->pose().yaw_rad == Approx(rate * 1.0));
  CHECK(b.pe->pose().y_m > 0.1);
}

TEST_CASE("PoseEstimator: the IMU's yaw rate replaces the geometry's; its attitude is reported") {
  Bench b;
  b.step();
  for (int i = 0; i < 10; ++i) {
    b.vehicle(1.0, 0.0);  // wheels straight, but the vehicle spins (sliding)
    b.imu(0.5, 0.05, -0.1);
    b.step();
  }
  const PoseEstimate& p = b.pe->pose();
  CHECK(p.yaw_rate_rads == Approx(0.5));
  CHECK(p.yaw_rad == Approx(0.5 * 0.2));
  CHECK(p.roll_rad == Approx(0.05));
  CHECK(p.pitch_rad == Approx(-0.1));

  b.now += 1s;  // the IMU goes stale: the geometry again
  b.vehicle(1.0, 0.0);
  b.step();
  CHECK(b.pe->pose().yaw_rate_rads == 0.0);
}

TEST_CASE("PoseEstimator: the first valid fix is the ENU origin; fixes set the position") {
  Bench b;
  b.fix(30.0, 40.0);
  b.step();
  PoseEstimate p = b.topic();
  CHECK(p.gnss);
  CHECK(p.valid);
  CHECK(p.origin_set);
  CHECK(p.x_m == Approx(0.0).margin(1e-6));
  CHECK(p.y_m == Approx(0.0).margin(1e-6));
  REQUIRE(b.pe->frame().has_value());
  const gps::Geodetic o = b.world.to_geodetic({30.0, 40.0, 0.0});
  CHECK(p.origin_lat_deg == Approx(o.lat_deg).epsilon(1e-12));
  CHECK(p.origin_lon_deg == Approx(o.lon_deg).epsilon(1e-12));
  CHECK(p.origin_height_m == Approx(o.height_m).margin(1e-6));
  b.fix(30.0, 50.0);  // 10 m north of the origin
  b.step();
  p = b.topic();
  CHECK(p.x_m == Approx(0.0).margin(1e-3));
  CHECK(p.y_m == Approx(10.0).margin(1e-3));

  b.now += 2s;  // the fix goes stale: dead reckoning only
  b.step();
  CHECK_FALSE(b.topic().gnss);
}

TEST_CASE(
    "PoseEstimator: driving straight aligns the heading to the course; sliding keeps them apart") {
  Bench b;
  b.step();
  // Driving north at 2 m/s, straight: the first course sets the vehicle heading.
  for (int i = 0; i < 5; ++i) {
    b.vehicle(2.0, 0.0);
    b.fix(0.0, 0.04 * i, 0.0, 2.0);
    b.step();
  }
  PoseEstimate p = b.topic();
  CHECK(p.yaw_rad == Approx(M_PI / 2));
  CHECK(p.course_rad == Approx(M_PI / 2));
  CHECK(p.vx_mps == Approx(2.0));
  CHECK(p.vy_mps == Approx(0.0).margin(1e-9));

  // Sliding: the gyro says the vehicle rotates (left) while it moves north-west over ground.
  b.vehicle(2.0, 0.0);
  b.imu(0.5, 0.0, 0.0);
  b.fix(-0.5, 0.3, -1.0, 1.7);
  b.step();
  p = b.topic();
  CHECK(p.course_rad == Approx(std::atan2(1.7, -1.0)));
  CHECK(p.yaw_rad == Approx(M_PI / 2 + 0.5 * 0.02));  // not pulled to the course: turning
  CHECK(p.vy_mps > 0.9);                              // moving left of where it points
  CHECK(p.course_rad != Approx(p.yaw_rad));
}
