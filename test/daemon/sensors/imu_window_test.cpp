// The IMU window topic's writer (imu_window.hpp) on a ManualClock: contents and order as the
// dataset builder writes its windows, restarts, the attitude lookup, no allocation.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/imu_window.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace field = cahsor::bridge::imu::field;

namespace {

constexpr int kN = models::kImuWindow;

// Sample k: every value a function of k, so position and order are checked exactly.
bridge::imu::ImuSample sample(std::uint64_t k, MonoTime t, bool attitude = true) {
  bridge::imu::ImuSample s;
  s.rx_time = t;
  s.seq = k;
  s.present = field::kAccel | field::kGyro | (attitude ? field::kAttitude : 0u);
  const double x = static_cast<double>(k);
  s.accel_mps2 = {x, x + 0.25, 9.81 + x};
  s.gyro_rads = {-x, 0.5 * x, 0.125};
  s.roll_rad = 0.001 * x;
  s.pitch_rad = -0.002 * x;
  return s;
}

struct Rig {
  ManualClock clock;
  std::unique_ptr<Mailbox<ImuWindow>> box = std::make_unique<Mailbox<ImuWindow>>();
  std::unique_ptr<ImuWindowWriter> writer = std::make_unique<ImuWindowWriter>(*box);
  std::unique_ptr<ImuWindow> read = std::make_unique<ImuWindow>();
  std::uint64_t k = 0;
  void push(int n, Duration period = 5ms, bool attitude = true) {
    for (int i = 0; i < n; ++i) {
      writer->push(sample(k++, clock.now(), attitude));
      clock.advance(period);
    }
  }
  const ImuWindow& latest() {
    REQUIRE(box->read(*read) != 0);
    return *read;
  }
};

}  // namespace

TEST_CASE("IMU window: the last 400 samples, oldest first, published on every sample") {
  Rig r;
  r.push(3);
  CHECK(r.box->version() == 3);
  const ImuWindow& w3 = r.latest();
  CHECK(w3.count == 3);
  CHECK(w3.seq == 2);
  CHECK(w3.accel_mps2[0][0] == 0.0f);
  CHECK(w3.accel_mps2[2][0] == 2.0f);

  r.push(kN + 97);  // 500 samples in all: samples 100..499 remain
  const ImuWindow& w = r.latest();
  REQUIRE(w.count == kN);
  CHECK(w.seq == 499);
  CHECK(w.stamp == w.t[kN - 1]);
  for (int i = 0; i < kN; ++i) {
    const auto k = static_cast<float>(100 + i);
    REQUIRE(w.accel_mps2[i][0] == k);
    REQUIRE(w.accel_mps2[i][1] == k + 0.25f);
    REQUIRE(w.accel_mps2[i][2] == static_cast<float>(9.81 + (100.0 + i)));
    REQUIRE(w.gyro_rads[i][0] == -k);
    REQUIRE(w.gyro_rads[i][1] == 0.5f * k);
    REQUIRE(w.attitude_rad[i][0] == 0.001 * (100 + i));
    REQUIRE(w.attitude_rad[i][1] == -0.002 * (100 + i));
    if (i > 0) REQUIRE(w.t[i] - w.t[i - 1] == 5ms);
  }
  CHECK(w.roll_rad == static_cast<float>(0.001 * 499));
  CHECK(w.pitch_rad == static_cast<float>(-0.002 * 499));
  CHECK(w.resets == 0);
}

TEST_CASE("IMU window: a period without accelerometer and gyroscope is not a sample") {
  Rig r;
  r.push(2);
  bridge::imu::ImuSample s = sample(7, r.clock.now());
  s.present = field::kAccel | field::kAttitude;  // no gyroscope
  r.writer->push(s);
  s.present = field::kMag;
  r.writer->push(s);
  CHECK(r.box->version() == 2);
  CHECK(r.writer->window().count == 2);
}

TEST_CASE("IMU window: a reception gap or a reopened device restarts it") {
  Rig r;
  r.push(kN);
  REQUIRE(r.writer->window().count == kN);
  r.clock.advance(kImuWindowMaxGap);  // 5 ms + 100 ms after the last sample: a gap
  r.push(1);
  CHECK(r.latest().count == 1);
  CHECK(r.latest().resets == 1);
  CHECK(r.latest().accel_mps2[0][0] == static_cast<float>(kN));
  // Just inside the limit: not a gap.
  r.clock.advance(kImuWindowMaxGap - 5ms);
  r.push(1);
  CHECK(r.latest().count == 2);
  r.writer->restart();
  r.push(1);
  CHECK(r.latest().count == 1);
  CHECK(r.latest().resets == 2);
}

TEST_CASE("IMU window: the attitude at a time, between samples and at the ends") {
  Rig r;
  const MonoTime t0 = r.clock.now();
  r.push(10);  // samples 0..9 at t0 + 5k ms
  const ImuWindow& w = r.latest();
  features::Attitude a;
  REQUIRE(attitude_at(w, t0 + 12ms, a));  // 2.4 periods: between samples 2 and 3
  CHECK(a.roll_rad == Approx(0.001 * 2.4).epsilon(1e-12));
  CHECK(a.pitch_rad == Approx(-0.002 * 2.4).epsilon(1e-12));
  REQUIRE(attitude_at(w, t0 + 15ms, a));  // exactly sample 3
  CHECK(a.roll_rad == Approx(0.003).epsilon(1e-12));
  REQUIRE(attitude_at(w, t0, a));
  CHECK(a.roll_rad == 0.0);
  // After the newest sample (t0 + 45 ms): its attitude, up to 50 ms later.
  REQUIRE(attitude_at(w, t0 + 95ms, a));
  CHECK(a.roll_rad == 0.001 * 9);
  features::Attitude untouched{7.0, 7.0};
  CHECK_FALSE(attitude_at(w, t0 + 96ms, untouched));
  CHECK_FALSE(attitude_at(w, t0 - 1ns, untouched));
  CHECK(untouched.roll_rad == 7.0);
  // A sample without attitude: NaN in the window, and no attitude next to it.
  r.push(1, 5ms, false);
  const ImuWindow& w2 = r.latest();
  CHECK(std::isnan(w2.attitude_rad[10][0]));
  CHECK(w2.roll_rad == static_cast<float>(0.001 * 9));  // the newest that had one
  CHECK_FALSE(attitude_at(w2, t0 + 47ms, untouched));
  REQUIRE(attitude_at(w2, t0 + 44ms, a));
}

TEST_CASE("IMU window: no allocation per sample") {
  Rig r;
  r.push(8);
  const std::uint64_t before = thread_allocations();
  r.push(2 * kN);
  r.writer->restart();
  r.push(5);
  features::Attitude a;
  (void)attitude_at(r.writer->window(), r.clock.now() - 7ms, a);
  CHECK(thread_allocations() - before == 0);
}
