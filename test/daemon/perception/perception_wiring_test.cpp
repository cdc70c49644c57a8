// The perception module with the representation (Perception + RepresentationEstimator, as the
// daemon wires them): the representation steps with each frame and without one, the patch set
// says where its frame was, nothing allocates per step. The representation's own rules are in
// representation_test.cpp.
#include <catch2/catch.hpp>

#include <chrono>
#include <memory>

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

const models::Model& model() {
  static const auto m =
      std::make_unique<const models::Model>(models::Model::load(CAHSOR_SHIPPED_WEIGHTS));
  return *m;
}

struct Wired {
  DaemonConfig cfg;
  ManualClock clock;
  cahsor::test::ManualPacer pacer{clock};
  std::unique_ptr<Channels> ch = std::make_unique<Channels>();
  std::unique_ptr<PatchExtractor> ex;
  std::unique_ptr<VisionBuffers> vision;
  std::unique_ptr<RepresentationEstimator> rep;
  std::unique_ptr<Perception> p;
  std::unique_ptr<ImuWindowWriter> imu = std::make_unique<ImuWindowWriter>(ch->imu_window);
  std::uint64_t seq = 0;
  Wired() {
    cfg.camera.enabled = true;
    cfg.camera.calibration = sim_camera();
    cfg.perception.grid_rows = 2;
    cfg.perception.grid_cols = 3;
    ex = std::make_unique<PatchExtractor>(cfg.camera.calibration, cfg.perception);
    vision = std::make_unique<VisionBuffers>(*ex);
    rep = std::make_unique<RepresentationEstimator>(cfg, model(), *ch, clock);
    p = std::make_unique<Perception>(*ex, *vision, *ch, clock, pacer, rep.get());
  }
  // The vehicle at 1.5 m/s and a level IMU sample, as of now.
  void sensors() {
    VehicleFeedback fb;
    fb.t = fb.motion_t = clock.now();
    fb.linear_velocity_mps = 1.5;
    ch->vehicle.write(fb);
    bridge::imu::ImuSample s;
    s.rx_time = clock.now();
    s.seq = ++seq;
    s.present =
        bridge::imu::field::kAccel | bridge::imu::field::kGyro | bridge::imu::field::kAttitude;
    s.accel_mps2 = {0.0, 0.0, 9.81};
    s.roll_rad = 0.02;
    imu->push(s);
  }
  void frame(std::uint64_t k) {
    CameraImage& img = vision->frames.back();
    img.bgr.setTo(cv::Scalar(static_cast<double>(k % 200), 90, 160));
    img.seq = k;
    img.stamp = clock.now();
    img.sender_t_ns = to_ns(clock.now() - 2ms);
    vision->frames.publish();
  }
};

}  // namespace

TEST_CASE(
    "Perception with the representation: stepped with and without frames, the patch set "
    "placed, no allocation") {
  Wired w;
  std::uint64_t allocations = 0;
  int frames = 0;
  for (int k = 0; k < 600; ++k) {  // 3 s: the loop's 5 ms pause is its clock
    w.sensors();
    const bool with_frame = k % 20 == 10;
    if (with_frame) w.frame(static_cast<std::uint64_t>(k));
    const std::uint64_t before = thread_allocations();
    const bool made = w.p->step();
    if (k > 300) allocations += thread_allocations() - before;
    CHECK(made == with_frame);
    if (!made) continue;
    ++frames;
    REQUIRE(w.vision->patches.take());
    const PatchSet& ps = w.vision->patches.front();
    CHECK(ps.capture == w.clock.now() - 2ms);  // the sender's stamp
    CHECK(ps.attitude_valid);
    CHECK(ps.attitude.roll_rad == Approx(0.02));
    CHECK(ps.grid_attitude.roll_rad == 0.0);
    CHECK(ps.odom_segment == 1);
    w.clock.advance(5ms);  // a frame's step is not paced (the loop takes the next at once)
  }
  CHECK(allocations == 0);
  // One representation record per frame step, and the ψI-only steps between frames.
  RepresentationRecord r;
  int with_frames = 0, renewed = 0;
  while (w.ch->representation_ring.try_pop(r)) {
    with_frames += r.vs_status != VsStatus::kNoFrame;
    renewed += r.vs_renewed;
  }
  CHECK(with_frames == frames);
  CHECK(renewed > 0);
  auto topic = std::make_unique<RepresentationTopic>();
  REQUIRE(w.ch->representation.read(*topic) != 0);
  CHECK(topic->vs_stamp != MonoTime{});
  CHECK(topic->i_stamp != MonoTime{});  // 3 s of IMU at 200 Hz: the window filled
}
