// Perception's cost per camera frame (representation.hpp), on the machine it runs on, printed as
// figures and as ratios of one run:
//   - the parts of the attitude-aware patch: the coarse visibility pre-test, building one
//     footprint's 64 x 64 tap map (4096 projections through the calibration: the per-frame taps),
//     cutting a frame through it;
//   - a whole RepresentationEstimator::step with a frame (placing the footprint at t + Δ, choosing
//     the frame, per-frame taps, Model::vs, Model::inertia, three novelty scores) in a drive at
//     1 m/s, against the 10 Hz camera period;
//   - the planner grid's cut (PatchExtractor, fixed taps) and what rebuilding every grid map with
//     the frame's attitude would cost.
// Usage: bench_perception [WEIGHTS] (default: the shipped models/weights/cahsor_tron.cahw).
// Run from a Release tree: build/<dir>/daemon/bench/bench_perception
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bench_util.hpp"
#include "cahsor/daemon/imu_window.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/representation.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using Clk = std::chrono::steady_clock;

namespace {

double us_since(Clk::time_point t0) {
  return std::chrono::duration<double, std::micro>(Clk::now() - t0).count();
}

CameraCalibrationConfig sim_camera() {
  CameraCalibrationConfig c;  // hunter-sim's camera (config/sim.yaml)
  c.width = 160;
  c.height = 120;
  c.fx = c.fy = 80.0;
  c.cx = 79.5;
  c.cy = 59.5;
  c.x_m = 0.625;
  c.z_m = 0.58;
  c.pitch_deg = 30.0;
  return c;
}

template <typename F>
bench::Percentiles time_it(int n, F f, std::vector<double>& v) {
  v.clear();
  for (int i = 0; i < n; ++i) {
    const auto t0 = Clk::now();
    f(i);
    v.push_back(us_since(t0));
  }
  return bench::percentiles(v);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string weights =
      argc > 1 ? argv[1] : std::string(CAHSOR_SOURCE_DIR) + "/models/weights/cahsor_tron.cahw";
  DaemonConfig cfg;
  cfg.camera.enabled = true;
  cfg.camera.calibration = sim_camera();
  const features::GroundCamera camera(to_calibration(cfg.camera.calibration));
  cv::Mat frame(camera.image_size(), CV_8UC3);
  cv::RNG rng(7);
  rng.fill(frame, cv::RNG::UNIFORM, 0, 256);
  std::vector<double> v;
  std::printf("camera %dx%d (hunter-sim's), footprint %.2f x %.2f m\n", camera.image_size().width,
              camera.image_size().height, cfg.perception.patch_length_m,
              cfg.perception.patch_width_m);

  // ---- the parts of one patch
  features::Footprint fp;
  fp.x_m = 1.5;
  fp.length_m = cfg.perception.patch_length_m;
  fp.width_m = cfg.perception.patch_width_m;
  features::PatchMap map;
  std::vector<std::uint8_t> bytes(features::kPatchFloats);
  const int n = 2000;
  auto att = [](int i) {
    return features::Attitude{0.01 * std::sin(0.1 * i), 0.02 * std::cos(0.1 * i)};
  };
  const bench::Percentiles est = time_it(
      n,
      [&](int i) {
        (void)features::PatchMap::estimate_visible(camera, att(i), fp,
                                                   features::training::kVisibleEstimateStep);
      },
      v);
  bench::print_row("visibility pre-test (256 projections)", v.size(), est, "us");
  const bench::Percentiles build = time_it(
      n, [&](int i) { map.build(camera, att(i), fp); }, v);
  bench::print_row("per-frame taps: PatchMap::build (4096 proj.)", v.size(), build, "us");
  const bench::Percentiles cut = time_it(
      n, [&](int) { map.cut(frame, bytes.data()); }, v);
  bench::print_row("cut through the taps (bytes)", v.size(), cut, "us");
  std::printf("ratio build / cut (p50): %.1f\n", build.p50 / cut.p50);

  // ---- whole steps of the representation in a drive at 1 m/s (fallback to older frames)
  ManualClock mclock;  // the drive's time; the step's parts are timed on the steady clock below
  auto ch = std::make_unique<Channels>();
  auto model = std::make_shared<const models::Model>(models::Model::load(weights));
  RepresentationEstimator est_m(cfg, *model, *ch, SteadyClock::instance());
  ImuWindowWriter imu(ch->imu_window);
  CameraImage cam;
  cam.bgr.create(camera.image_size(), CV_8UC3);
  std::vector<double> step_us, patch_us, vs_us, i_us, nov_us, idle_us;
  int renewed = 0, frames = 0, maps = 0;
  const MonoTime t0 = mclock.now();
  for (int k = 0; k < 200 * 60; ++k) {  // 60 s at 5 ms
    const MonoTime now = mclock.now();
    bridge::imu::ImuSample s;
    s.rx_time = now;
    s.seq = static_cast<std::uint64_t>(k);
    s.present =
        bridge::imu::field::kAccel | bridge::imu::field::kGyro | bridge::imu::field::kAttitude;
    s.accel_mps2 = {0.3 * std::sin(0.1 * k), 0.1 * std::cos(0.37 * k),
                    9.81 + 0.5 * std::sin(0.9 * k)};
    s.gyro_rads = {0.02 * std::sin(0.5 * k), 0.01, 0.1};
    s.roll_rad = 0.03 * std::sin(0.01 * k);
    s.pitch_rad = 0.02 * std::cos(0.013 * k);
    imu.push(s);
    if (k % 4 == 0) {
      VehicleFeedback fb;
      fb.t = fb.motion_t = now;
      fb.linear_velocity_mps = 1.0;
      fb.steering_angle_rad = 0.1 * std::sin(0.001 * k);
      ch->vehicle.write(fb);
    }
    const bool with_frame = k % 20 == 10;
    if (with_frame) {
      rng.fill(cam.bgr, cv::RNG::UNIFORM, 0, 256);
      cam.stamp = now;
      cam.seq = static_cast<std::uint64_t>(k);
    }
    const auto c0 = Clk::now();
    const RepresentationRecord& r = est_m.step(with_frame ? &cam : nullptr, now);
    const double us = us_since(c0);
    if (now - t0 > std::chrono::seconds{3}) {  // after the IMU window filled and the warm-up
      if (with_frame) {
        ++frames;
        step_us.push_back(us);
        if (r.vs_renewed) {
          ++renewed;
          patch_us.push_back(r.patch_us);
          vs_us.push_back(r.vs_us);
        }
        maps += r.maps_built;
        if (r.i_renewed) i_us.push_back(r.i_us);
        nov_us.push_back(r.novelty_us);
      } else {
        idle_us.push_back(us);
      }
    }
    mclock.advance(std::chrono::milliseconds{5});
  }
  std::printf(
      "drive at 1 m/s, 10 Hz camera: %d frames, ψVS renewed at %d, %.2f full tap maps per frame\n",
      frames, renewed, frames ? static_cast<double>(maps) / frames : 0.0);
  const bench::Percentiles st = bench::percentiles(step_us);
  bench::print_row("step with a frame (all of it)", step_us.size(), st, "us");
  bench::print_row("  patch: place, choose, taps, cut", patch_us.size(),
                   bench::percentiles(patch_us), "us");
  bench::print_row("  Model::vs", vs_us.size(), bench::percentiles(vs_us), "us");
  bench::print_row("  Model::inertia", i_us.size(), bench::percentiles(i_us), "us");
  bench::print_row("  novelty x3", nov_us.size(), bench::percentiles(nov_us), "us");
  bench::print_row("step without a frame (5 ms idle loop)", idle_us.size(),
                   bench::percentiles(idle_us), "us");
  std::printf("step with a frame / camera period 100 ms (p50, p99): %.4f, %.4f\n", st.p50 / 1e5,
              st.p99 / 1e5);
  std::printf("per-frame taps / whole step (p50): %.3f\n", build.p50 / (st.p50 > 0 ? st.p50 : 1.0));

  // ---- the planner grid (fixed taps) and rebuilding it with each frame's attitude
  PatchExtractor ex(cfg.camera.calibration, cfg.perception);
  PatchSet out;
  ex.init(out);
  const bench::Percentiles grid = time_it(
      50, [&](int) { ex.extract(frame, out); }, v);
  bench::print_row("planner grid cut, fixed taps (765 patches)", v.size(), grid, "us");
  std::printf(
      "rebuilding all %d grid maps per frame with its attitude: %.1f ms = %.2f x the grid cut, "
      "%.3f of the camera period\n",
      ex.patches() - 1, build.p50 * (ex.patches() - 1) / 1e3,
      build.p50 * (ex.patches() - 1) / grid.p50, build.p50 * (ex.patches() - 1) / 1e5);
  return 0;
}
