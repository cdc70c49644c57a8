// Sensor models: the IMU's noise and bias follow its model, the GPS fix type and latency behave
// as configured. Fixed seeds: the statistics are deterministic.
#include <catch2/catch.hpp>

#include <cmath>

#include "cahsor/bridge/gps/ubx.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "cahsor/sim/sensors.hpp"
#include "cahsor/sim/simulation.hpp"

using namespace cahsor::sim;
namespace wit = cahsor::bridge::imu::witmotion;

TEST_CASE("sim imu: white noise and turn-on bias as configured, packets decode back", "[sim]") {
  ImuNoise n;
  n.accel_bias_walk = 0;
  n.gyro_bias_walk = 0;
  ImuModel imu(n, 5);
  TruthState s;
  s.accel = {0, 0, 9.81};
  double sum = 0, sum2 = 0;
  const int count = 4000;
  for (int i = 0; i < count; ++i) {
    s.t = i * 0.005;
    const double x = imu.sample(s).accel.x;
    sum += x;
    sum2 += x * x;
  }
  const double mean = sum / count, sd = std::sqrt(sum2 / count - mean * mean);
  CHECK(sd == Approx(n.accel_noise).epsilon(0.1));
  CHECK(std::abs(mean) < 4 * n.accel_bias);  // a turn-on bias, drawn once
  // Byte-exact round trip through the sensors engineer's WitMotion decoder.
  ImuReading r;
  r.accel = {1.0, -2.0, 9.81};
  r.gyro = {0.1, -0.2, 0.3};
  const auto bytes = ImuModel::encode(r);
  REQUIRE(bytes.size() == 44);
  wit::Packet p;
  p.type = bytes[1];
  std::copy(bytes.begin() + 2, bytes.begin() + 10, p.data.begin());
  const auto a = wit::decode_accel_mps2(p);
  CHECK(a.x == Approx(1.0).margin(0.005));
  CHECK(a.z == Approx(9.81).margin(0.005));
}

TEST_CASE("sim gps: forced fix types, latency and RTK accuracy", "[sim]") {
  const SimConfig c = load_default_config(2);
  GpsNoise n = c.sensors.gps;
  n.fix_change_rate = 0;
  GpsModel gps(n, c.course, 2);
  TruthState s;
  s.pos = {10, 20, 0.13};
  int got = 0;
  double max_err = 0, first_release = -1;
  for (int i = 0; i <= 400; ++i) {  // 2 s at 200 Hz
    s.t = i * 0.005;
    for (const auto& g : gps.update(s)) {
      if (first_release < 0) first_release = s.t;
      ++got;
      max_err = std::max(max_err, std::hypot(g.enu[0] - 10, g.enu[1] - 20));
      CHECK(g.fix == FixState::kRtkFixed);
      CHECK(GpsModel::to_nav_pvt(g).carr_soln() == 2);
    }
  }
  CHECK(got == 20);  // 10 Hz, released 50 ms late
  CHECK(first_release == Approx(n.latency_s).margin(1e-9));
  CHECK(max_err < 6 * n.rtk_fixed_sigma);
  // Fix lost (fault injection): every solution computed afterwards reports no fix.
  gps.force_fix(FixState::kNone);
  const double forced_at = s.t;
  int after = 0;
  for (int i = 1; i <= 60; ++i) {
    s.t = forced_at + i * 0.005;
    for (const auto& g : gps.update(s)) {
      if (g.t <= forced_at) continue;
      ++after;
      CHECK(g.fix == FixState::kNone);
      CHECK_FALSE(GpsModel::to_nav_pvt(g).gnss_fix_ok());
    }
  }
  CHECK(after >= 2);
}
