// The perception thread's module (Perception::step) on a ManualClock: one patch set and one
// telemetry summary per new frame, nothing (and a 5 ms wait) without one, frames replaced before
// perception took them counted as overruns, no allocation per frame. Without a camera
// (InertialPerception::step): ψI from the IMU window every inertia period, nothing once the IMU
// is stale.
#include <catch2/catch.hpp>

#include <chrono>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/imu_window.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/representation.hpp"
#include "manual_pacer.hpp"
#include "sim_camera.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
using cahsor::daemon::test::sim_camera;

namespace {
struct Bench {
  ManualClock clock;
  cahsor::test::ManualPacer pacer{clock};
  Channels ch;
  PatchExtractor ex;
  VisionBuffers vision{ex};
  Perception p{ex, vision, ch, clock, pacer};
  Bench() : ex(sim_camera(), small()) {}
  static PerceptionConfig small() {
    PerceptionConfig c;
    c.grid_rows = 2;
    c.grid_cols = 3;
    return c;
  }
  void frame(std::uint64_t seq, const cv::Scalar& bgr) {
    CameraImage& img = vision.frames.back();
    img.bgr.setTo(bgr);
    img.seq = seq;
    img.stamp = clock.now();
    img.sender_t_ns = 42;
    vision.frames.publish();
  }
};
}  // namespace

TEST_CASE("Perception: no frame waiting is no work and a 5 ms wait") {
  Bench b;
  const MonoTime t0 = b.clock.now();
  CHECK_FALSE(b.p.step());
  CHECK(b.clock.now() == t0 + 5ms);
  PerceptionRecord r;
  CHECK_FALSE(b.ch.perception_ring.try_pop(r));
}

TEST_CASE("Perception: each new frame is one patch set and one summary, without allocating") {
  Bench b;
  b.frame(7, cv::Scalar(0, 0, 255));  // red
  const MonoTime stamp = b.clock.now();
  CHECK(b.p.step());
  REQUIRE(b.vision.patches.take());
  const PatchSet& ps = b.vision.patches.front();
  CHECK(ps.seq == 1);
  CHECK(ps.frame_seq == 7);
  CHECK(ps.frame_stamp == stamp);
  CHECK(ps.sender_t_ns == 42);
  PerceptionRecord r;
  REQUIRE(b.ch.perception_ring.try_pop(r));
  CHECK(r.seq == 1);
  CHECK(r.frame_seq == 7);
  CHECK(r.rows == 2);
  CHECK(r.cols == 3);
  CHECK(r.vehicle_visible == 1.0f);
  CHECK(r.grid_visible_mean == Approx(1.0f));
  CHECK(r.vehicle_mean_rgb[0] == Approx(1.0f));  // R
  CHECK(r.vehicle_mean_rgb[2] == Approx(0.0f));
  CHECK(r.frames_skipped == 0);

  // Two frames before the next step: one was replaced unseen.
  b.frame(8, cv::Scalar(0, 255, 0));
  b.frame(9, cv::Scalar(0, 255, 0));
  const std::uint64_t before = thread_allocations();
  CHECK(b.p.step());
  CHECK(thread_allocations() - before == 0);
  CHECK(b.p.overruns() == 1);
  REQUIRE(b.ch.perception_ring.try_pop(r));
  CHECK(r.frame_seq == 9);
  CHECK(r.frames_skipped == 1);
  CHECK(r.vehicle_mean_rgb[1] == Approx(1.0f));
  CHECK(b.p.produced() == 2);
}

TEST_CASE("Perception without the grid (no planner): the shared-control patch alone") {
  ManualClock clock;
  cahsor::test::ManualPacer pacer{clock};
  Channels ch;
  const PatchExtractor ex(sim_camera(), Bench::small(), false);
  CHECK(ex.rows() == 0);
  CHECK(ex.cols() == 0);
  CHECK(ex.patches() == 1);
  VisionBuffers vision{ex};
  Perception p{ex, vision, ch, clock, pacer};
  CameraImage& img = vision.frames.back();
  img.bgr.setTo(cv::Scalar(255, 0, 0));  // blue
  img.seq = 3;
  vision.frames.publish();
  CHECK(p.step());
  REQUIRE(vision.patches.take());
  const PatchSet& ps = vision.patches.front();
  CHECK(ps.grid.empty());
  CHECK(ps.grid_visible.empty());
  PerceptionRecord r;
  REQUIRE(ch.perception_ring.try_pop(r));
  CHECK(r.rows == 0);
  CHECK(r.cols == 0);
  CHECK(r.grid_visible_mean == 0.0f);
  CHECK(r.vehicle_visible == 1.0f);
  CHECK(r.vehicle_mean_rgb[2] == Approx(1.0f));  // B
  CHECK(r.vehicle_mean_rgb[0] == Approx(0.0f));
}

TEST_CASE("InertialPerception: psi_I from the IMU window every 100 ms and none once it is stale") {
  const models::Model model = models::Model::load(CAHSOR_SHIPPED_WEIGHTS);
  ManualClock clock;
  cahsor::test::ManualPacer pacer{clock};
  auto ch = std::make_unique<Channels>();
  ImuWindowWriter imu(ch->imu_window);
  DaemonConfig cfg;  // no camera
  RepresentationEstimator est(cfg, model, *ch, clock);
  InertialPerception ip(est, clock, pacer);
  MonoTime next_sample = clock.now();
  std::uint64_t k = 0;
  // The IMU at 200 Hz up to now (the thread's 10 ms waits in between).
  auto feed = [&] {
    for (; next_sample <= clock.now(); next_sample += 5ms, ++k) {
      bridge::imu::ImuSample s;
      s.rx_time = next_sample;
      s.seq = k;
      s.present = bridge::imu::field::kAccel | bridge::imu::field::kGyro;
      s.accel_mps2 = {0.2 * std::sin(0.3 * static_cast<double>(k)), 0.1, 9.81};
      s.gyro_rads = {0.01, 0.02 * std::cos(0.2 * static_cast<double>(k)), 0.05};
      imu.push(s);
    }
  };
  const MonoTime t0 = clock.now();
  int renewed = 0;
  MonoTime first{};
  std::uint64_t allocations = 0;
  while (clock.now() < t0 + 4s) {
    feed();
    const MonoTime before_step = clock.now();
    const std::uint64_t a = thread_allocations();
    const bool r = ip.step();
    if (first != MonoTime{}) allocations += thread_allocations() - a;
    CHECK(clock.now() == before_step + 10ms);  // one loop: a tenth of the inertia period
    if (!r) continue;
    ++renewed;
    if (first == MonoTime{}) first = before_step;
    RepresentationTopic rep;
    REQUIRE(ch->representation.read(rep) != 0);
    CHECK(rep.i_stamp == imu.window().stamp);  // the newest sample of the window it used
    CHECK(rep.vs_stamp == MonoTime{});         // no camera: never a ψVS
  }
  // The window is full after 400 samples (2 s); then one ψI every 100 ms.
  CHECK(first - t0 >= 1990ms);
  CHECK(first - t0 <= 2010ms);
  CHECK(renewed >= 20);
  CHECK(renewed <= 21);
  CHECK(allocations == 0);
  // The IMU stops: the window goes stale and nothing is renewed from it.
  const MonoTime stop = clock.now();
  int after_stale = 0;
  while (clock.now() < stop + 1s) {
    const bool r = ip.step();
    if (r && clock.now() - stop > 200ms) ++after_stale;
  }
  CHECK(after_stale == 0);
}
