// The perception thread's module (Perception::step) on a ManualClock: one patch set and one
// telemetry summary per new frame, nothing (and a 5 ms wait) without one, frames replaced before
// perception took them counted as overruns, no allocation per frame.
#include <catch2/catch.hpp>

#include <chrono>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/perception.hpp"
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
