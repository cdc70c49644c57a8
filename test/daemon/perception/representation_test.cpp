// Perception's representation (representation.hpp) on a ManualClock, with the shipped weights:
// the vehicle drives a known Ackermann arc with a known, changing attitude, the camera delivers
// textured frames, and the patch the daemon cuts for a frame must be, byte for byte, the one the
// dataset builder's view code (tools/dataset samples.cpp: SampleBuilder::views) cuts for the same
// frame, attitude and poses; ψVS, ψI and the novelty must be what the models library gives for
// the same inputs.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/imu_window.hpp"
#include "cahsor/daemon/representation.hpp"
#include "sim_camera.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
using cahsor::daemon::test::sim_camera;

namespace {

constexpr int kRep = models::kRep;

std::shared_ptr<const models::Model> shipped_model() {
  static const std::shared_ptr<const models::Model> m =
      std::make_shared<const models::Model>(models::Model::load(CAHSOR_SHIPPED_WEIGHTS));
  return m;
}

double secs(Duration d) {
  return std::chrono::duration<double>(d).count();
}

DaemonConfig config() {
  DaemonConfig c;
  c.camera.enabled = true;
  c.camera.calibration = sim_camera();
  return c;
}

// A drive at constant speed and steering from t0, the attitude changing linearly (so the
// window's interpolation is exact), the IMU at 200 Hz, 0x221 at 50 Hz, the camera at 10 Hz with
// a capture stamp 3 ms before reception. Every frame is kept for the expected side.
struct Drive {
  DaemonConfig cfg = config();
  ManualClock clock;
  std::unique_ptr<Channels> ch = std::make_unique<Channels>();
  std::unique_ptr<ImuWindowWriter> imu = std::make_unique<ImuWindowWriter>(ch->imu_window);
  std::unique_ptr<RepresentationEstimator> est;
  double v = 1.0, steer = 0.1;
  bool feedback = true;
  bool imu_on = true;        // false: the IMU unplugged (no samples)
  bool imu_attitude = true;  // false: samples without roll/pitch (a gap in a live IMU)
  MonoTime t0 = clock.now();
  MonoTime odom_start{};
  std::vector<cv::Mat> frames;  // by seq
  std::vector<MonoTime> captures;
  CameraImage cam;
  cv::RNG rng{12345};
  std::uint64_t allocations = 0;
  int steps_with_frames = 0;

  explicit Drive(double speed, double steering) : v(speed), steer(steering) {
    est = std::make_unique<RepresentationEstimator>(cfg, *shipped_model(), *ch, clock);
    cam.bgr.create(cfg.camera.calibration.height, cfg.camera.calibration.width, CV_8UC3);
  }
  features::Attitude attitude(MonoTime t) const {
    const double s = secs(t - t0);
    return {0.04 + 0.01 * s, -0.03 + 0.005 * s};
  }
  // The vehicle's true pose (odometry's origin: its first step with feedback).
  features::PlanarPose pose(MonoTime t) const {
    return features::ackermann_advance({}, v, steer, secs(t - odom_start), cfg.geometry.wheelbase_m,
                                       cfg.geometry.track_m);
  }
  // Runs until t0 + duration, stepping every 5 ms; `count_from`: allocations counted in the
  // estimator's steps after this much time (start-up and the first encoder calls excluded).
  void run(Duration duration, Duration count_from = Duration::max()) {
    const MonoTime end = t0 + duration;
    int k = 0;
    while (clock.now() < end) {
      const MonoTime now = clock.now();
      const std::int64_t ms =
          std::chrono::duration_cast<std::chrono::milliseconds>(now - t0).count();
      bridge::imu::ImuSample s;
      s.rx_time = now;
      s.seq = static_cast<std::uint64_t>(k);
      s.present = bridge::imu::field::kAccel | bridge::imu::field::kGyro |
                  (imu_attitude ? bridge::imu::field::kAttitude : 0);
      s.accel_mps2 = {0.3 * std::sin(0.1 * k), 0.1 * std::cos(0.37 * k),
                      9.81 + 0.5 * std::sin(0.9 * k)};
      s.gyro_rads = {0.02 * std::sin(0.5 * k), 0.01, v * 0.1};
      const features::Attitude a = attitude(now);
      s.roll_rad = a.roll_rad;
      s.pitch_rad = a.pitch_rad;
      if (imu_on) imu->push(s);
      if (feedback && ms % 20 == 0) {
        VehicleFeedback fb;
        fb.t = fb.motion_t = now;
        fb.linear_velocity_mps = v;
        fb.steering_angle_rad = steer;
        ch->vehicle.write(fb);
        if (odom_start == MonoTime{}) odom_start = now;
      }
      const CameraImage* frame = nullptr;
      if (ms % 100 == 50) {
        rng.fill(cam.bgr, cv::RNG::UNIFORM, 0, 256);  // texture: any misplaced tap shows
        cam.stamp = now;
        cam.sender_t_ns = to_ns(now - 3ms);
        cam.seq = frames.size();
        frames.push_back(cam.bgr.clone());
        captures.push_back(now - 3ms);
        frame = &cam;
        ++steps_with_frames;
      }
      const std::uint64_t before = thread_allocations();
      est->step(frame, now);
      if (now - t0 >= count_from) allocations += thread_allocations() - before;
      clock.advance(5ms);
      ++k;
    }
  }
};

// What the dataset builder does for one view (tools/dataset/src/samples.cpp, SampleBuilder::views:
// the same calls in the same order) with the poses and attitude given: false when it would not
// take this frame.
bool dataset_view(const DaemonConfig& cfg, const features::PlanarPose& frame_pose,
                  const features::PlanarPose& at, const features::Attitude& att, const cv::Mat& bgr,
                  std::vector<std::uint8_t>& out, float& visible) {
  const bridge::camera::CameraCalibration cal = to_calibration(cfg.camera.calibration);
  const features::GroundCamera camera(cal);
  const features::FootprintSpec spec{features::training::kFootprintCentreXM,
                                     cfg.perception.patch_length_m, cfg.perception.patch_width_m};
  const features::Footprint fp = features::footprint_in_frame(frame_pose, at, spec);
  if (!features::within_view_range(fp, cal, features::training::kMaxViewDistanceM)) return false;
  if (!features::estimate_visible_enough(camera, att, fp, features::training::kMinVisible))
    return false;
  features::PatchMap map;
  if (!features::build_visible_enough(camera, att, fp, features::training::kMinVisible, map))
    return false;
  out.assign(features::kPatchFloats, 0);
  map.cut(bgr, out.data());
  visible = map.visible();
  return true;
}

// The frame the dataset rules take for the sample at `now` (newest first, as the daemon chooses),
// and its patch.
int expected_view(const Drive& d, MonoTime now, std::vector<std::uint8_t>& patch, float& visible) {
  const features::PlanarPose at = d.pose(now + 400ms);
  for (int s = static_cast<int>(d.frames.size()) - 1; s >= 0; --s) {
    const MonoTime c = d.captures[static_cast<std::size_t>(s)];
    if (c < now - 4s) break;
    if (dataset_view(d.cfg, d.pose(c), at, d.attitude(c), d.frames[static_cast<std::size_t>(s)],
                     patch, visible))
      return s;
  }
  return -1;
}

}  // namespace

TEST_CASE("representation: perception's defaults are the training conventions") {
  const PerceptionConfig p;
  namespace tr = features::training;
  CHECK(p.predict_ahead_s == tr::kHorizonS);
  CHECK(p.footprint_centre_x_m == tr::kFootprintCentreXM);
  CHECK(p.min_visible == tr::kMinVisible);
  CHECK(p.history_s == tr::kViewHistoryS);
  CHECK(p.max_view_distance_m == tr::kMaxViewDistanceM);
  CHECK(VehicleGeometryConfig{}.wheelbase_m == features::kHunterWheelbaseM);
  CHECK(VehicleGeometryConfig{}.track_m == features::kHunterTrackM);
}

TEST_CASE("representation: Ackermann odometry follows the arc and runs back along it") {
  const features::PlanarPose p0{1.0, -2.0, 0.3};
  const double L = features::kHunterWheelbaseM, W = features::kHunterTrackM;
  const double w = features::ackermann_yaw_rate(2.0, 0.2, L, W);
  CHECK(w == Approx(2.0 * std::tan(0.2) / (L + std::tan(0.2) * W / 2)));
  CHECK(features::ackermann_yaw_rate(2.0, -0.2, L, W) == -w);
  // Ten small steps are one big one; back again is where it started.
  features::PlanarPose p = p0;
  for (int i = 0; i < 10; ++i)
    p = features::ackermann_advance(p, 2.0, 0.2, 0.05, L, W);
  const features::PlanarPose q = features::ackermann_advance(p0, 2.0, 0.2, 0.5, L, W);
  CHECK(p.x == Approx(q.x).margin(1e-12));
  CHECK(p.y == Approx(q.y).margin(1e-12));
  CHECK(q.yaw == Approx(0.3 + w * 0.5));
  // On the circle of radius v / w about its centre.
  const double r = 2.0 / w;
  const double cx = p0.x - r * std::sin(p0.yaw), cy = p0.y + r * std::cos(p0.yaw);
  CHECK(std::hypot(q.x - cx, q.y - cy) == Approx(r));
  const features::PlanarPose back = features::ackermann_advance(q, 2.0, 0.2, -0.5, L, W);
  CHECK(back.x == Approx(p0.x).margin(1e-12));
  CHECK(back.y == Approx(p0.y).margin(1e-12));
  // Straight: along the heading.
  const features::PlanarPose s = features::ackermann_advance(p0, 1.5, 0.0, 2.0, L, W);
  CHECK(s.x == Approx(1.0 + 3.0 * std::cos(0.3)));
  CHECK(s.y == Approx(-2.0 + 3.0 * std::sin(0.3)));
}

TEST_CASE(
    "representation: the daemon's patch is the dataset builder's patch, from an older "
    "frame when the newest does not see the footprint") {
  Drive d(1.0, 0.1);  // slow: the footprint at t + Δ is under the vehicle's nose, out of view now
  d.run(2455ms, 1500ms);  // the last step (2450 ms) is a frame's
  const MonoTime now = d.clock.now() - 5ms;
  const RepresentationTopic& rep = d.est->representation();
  const RepresentationRecord& rec = d.est->record();
  REQUIRE(rec.vs_status == VsStatus::kRenewed);

  // The last frame's step: ψVS renewed from an older frame than the newest.
  const std::size_t last = d.frames.size() - 1;
  const MonoTime last_step = d.captures[last] + 3ms;
  REQUIRE(last_step == now);
  std::vector<std::uint8_t> expected;
  float visible = 0;
  const int s = expected_view(d, last_step, expected, visible);
  REQUIRE(s >= 0);
  CHECK(static_cast<std::size_t>(s) < last);  // the fallback
  CHECK(rep.vs_t == last_step);
  CHECK(rep.vs_stamp == d.captures[static_cast<std::size_t>(s)]);
  CHECK(rec.vs_frame_seq == static_cast<std::uint64_t>(s));
  CHECK(rep.patch_visible == visible);
  CHECK(rep.patch_visible >= 0.9f);
  // Byte for byte the dataset's patch; the floats are those bytes / 255 (the trainer's input).
  const std::uint8_t* got = d.est->patch_bytes();
  int differ = 0;
  for (std::size_t i = 0; i < expected.size(); ++i)
    differ += got[i] != expected[i];
  CHECK(differ == 0);
  for (std::size_t i = 0; i < expected.size(); ++i)
    REQUIRE(d.est->patch()[i] == static_cast<float>(expected[i]) / 255.0f);

  // The attitude is used: the same footprint cut with the body level differs.
  std::vector<std::uint8_t> level;
  float level_visible = 0;
  const MonoTime c = d.captures[static_cast<std::size_t>(s)];
  REQUIRE(dataset_view(d.cfg, d.pose(c), d.pose(last_step + 400ms), features::Attitude{},
                       d.frames[static_cast<std::size_t>(s)], level, level_visible));
  CHECK(level != expected);

  // ψVS = Model::vs(patch, (vx, vy)), the wheel speed with no side slip (no pose estimate).
  CHECK(rep.speed_vx == 1.0f);
  CHECK(rep.speed_vy == 0.0f);
  const models::Model& m = *shipped_model();
  models::Workspace ws(m, 1);
  std::vector<float> psi(2 * kRep);
  const float speed[2] = {rep.speed_vx, rep.speed_vy};
  m.vs(d.est->patch(), speed, 1, psi.data(), ws);
  for (int i = 0; i < kRep; ++i)
    REQUIRE(rep.psi[i] == psi[static_cast<std::size_t>(i)]);
  // ψI = Model::inertia(the window), renewed at the last step (the window was full).
  auto w = std::make_unique<ImuWindow>();
  REQUIRE(d.ch->imu_window.read(*w) != 0);
  REQUIRE(w->count == models::kImuWindow);
  CHECK(rep.i_stamp == w->stamp);
  CHECK(rep.i_stamp == now);
  m.inertia(&w->accel_mps2[0][0], &w->gyro_rads[0][0], 1, psi.data() + kRep, ws);
  for (int i = 0; i < kRep; ++i)
    REQUIRE(rep.psi[kRep + i] == psi[static_cast<std::size_t>(kRep + i)]);
  // Novelty of each kind on those vectors.
  const models::QueryEngine engine(m);
  float nv = 0, ni = 0, nvsi = 0;
  REQUIRE(engine.novelty(models::HeadSet::kVs, psi.data(), nv).ok());
  REQUIRE(engine.novelty(models::HeadSet::kI, psi.data() + kRep, ni).ok());
  REQUIRE(engine.novelty(models::HeadSet::kVsi, psi.data(), nvsi).ok());
  CHECK(rep.novelty_vs == nv);
  CHECK(rep.novelty_i == ni);
  CHECK(rep.novelty_vsi == nvsi);
  CHECK(nv > 0.0f);
  // The topic carries it.
  auto topic = std::make_unique<RepresentationTopic>();
  REQUIRE(d.ch->representation.read(*topic) != 0);
  CHECK(topic->seq == rep.seq);
  CHECK(topic->vs_stamp == rep.vs_stamp);
  CHECK(topic->predict_ahead_s == 0.4f);

  // After start: no allocation in any step (frames, patch taps, encoders, novelty).
  CHECK(d.allocations == 0);
}

TEST_CASE(
    "representation: fast enough, the newest frame sees the footprint; the pose "
    "estimate's velocity is the speed input when it is fresh") {
  Drive d(3.5, -0.05);
  d.run(1000ms);
  const RepresentationTopic& rep = d.est->representation();
  std::vector<std::uint8_t> expected;
  float visible = 0;
  const std::size_t last = d.frames.size() - 1;
  const MonoTime last_step = d.captures[last] + 3ms;
  REQUIRE(expected_view(d, last_step, expected, visible) == static_cast<int>(last));
  CHECK(d.est->record().vs_frame_seq == last);
  CHECK(std::equal(expected.begin(), expected.end(), d.est->patch_bytes()));
  // What places the frame in the world for the planner's cache (PatchSet).
  PatchSet set;
  CHECK_FALSE(d.est->describe(last - 1, set));  // only the newest
  REQUIRE(d.est->describe(last, set));
  CHECK(set.capture == d.captures[last]);
  REQUIRE(set.attitude_valid);
  CHECK(set.attitude.roll_rad == Approx(d.attitude(set.capture).roll_rad).epsilon(1e-12));
  CHECK(set.attitude.pitch_rad == Approx(d.attitude(set.capture).pitch_rad).epsilon(1e-12));
  CHECK(set.odom_segment == d.est->odometry().segment());
  CHECK(set.odom_pose.x == Approx(d.pose(set.capture).x).margin(1e-9));
  CHECK(set.odom_pose.y == Approx(d.pose(set.capture).y).margin(1e-9));
  CHECK(set.odom_pose.yaw == Approx(d.pose(set.capture).yaw).margin(1e-9));
  CHECK(rep.i_stamp == MonoTime{});  // 1 s of IMU: the window is not full, no ψI
  CHECK(rep.novelty_i == 0.0f);
  CHECK(rep.novelty_vsi == 0.0f);

  PoseEstimate pose;
  pose.valid = true;
  pose.stamp = d.clock.now();
  pose.vx_mps = 3.4;
  pose.vy_mps = 0.12;
  d.ch->pose.write(pose);
  d.run(1100ms);
  CHECK(rep.speed_vx == 3.4f);
  CHECK(rep.speed_vy == 0.12f);
}

TEST_CASE(
    "representation: at a standstill nothing sees the footprint; without motion "
    "feedback there is no prediction; ψI goes on") {
  Drive d(0.0, 0.0);  // the footprint under the vehicle: no frame ever sees it
  d.run(2200ms);
  const RepresentationTopic& rep = d.est->representation();
  CHECK(d.est->record().vs_status != VsStatus::kRenewed);
  CHECK(rep.vs_stamp == MonoTime{});
  CHECK(rep.novelty_vs == 0.0f);
  REQUIRE(rep.i_stamp != MonoTime{});  // the window filled after 2 s
  CHECK(rep.novelty_i > 0.0f);
  CHECK(rep.novelty_vsi == 0.0f);  // no ψVS to join

  Drive n(1.0, 0.0);
  n.feedback = false;
  n.run(600ms);
  CHECK(n.est->record().vs_status == VsStatus::kNoFrame);  // the last step had no frame
  CHECK_FALSE(n.est->odometry().valid());
  CHECK(n.est->representation().vs_stamp == MonoTime{});
  // The telemetry ring has one record per frame step, each saying why.
  RepresentationRecord r;
  int records = 0;
  while (n.ch->representation_ring.try_pop(r)) {
    ++records;
    CHECK(r.vs_status == VsStatus::kNoVehicle);
  }
  CHECK(records == n.steps_with_frames);
  const representation_t m = to_lcm(r);
  CHECK(m.vs_status == 2);
  CHECK(m.vs_t_ns == 0);
}

TEST_CASE(
    "representation: with the IMU lost, ψVS goes on from frames cut at the body level; a frame "
    "in a gap of a live IMU is not cut") {
  Drive d(3.5, -0.05);  // fast: the newest frame sees the footprint
  d.run(1055ms);        // the last step (1050 ms) is a frame's
  REQUIRE(d.est->record().vs_status == VsStatus::kRenewed);
  CHECK_FALSE(d.est->representation().vs_attitude_level);
  const MonoTime imu_last = d.clock.now() - 5ms;

  d.imu_on = false;
  d.run(4055ms);  // 3 s without the IMU
  const RepresentationTopic& rep = d.est->representation();
  const RepresentationRecord& rec = d.est->record();
  REQUIRE(rec.vs_status == VsStatus::kRenewed);
  const std::size_t last = d.frames.size() - 1;
  CHECK(rec.vs_frame_seq == last);  // the newest frame, captured 3 s after the IMU's last sample
  CHECK(rep.vs_stamp == d.captures[last]);
  CHECK(rep.vs_stamp > imu_last + 2s);
  CHECK(rep.vs_attitude_level);
  CHECK(rec.vs_attitude_level);
  CHECK(to_lcm(rec).vs_attitude_level);
  // The dataset's cut of that frame at the body level, byte for byte.
  std::vector<std::uint8_t> level;
  float visible = 0;
  const MonoTime last_step = d.captures[last] + 3ms;
  REQUIRE(dataset_view(d.cfg, d.pose(d.captures[last]), d.pose(last_step + 400ms),
                       features::Attitude{}, d.frames[last], level, visible));
  CHECK(std::equal(level.begin(), level.end(), d.est->patch_bytes()));
  // ψI is not renewed without the IMU; the PatchSet says there was no IMU attitude.
  CHECK(rep.i_stamp <= imu_last);
  PatchSet set;
  REQUIRE(d.est->describe(last, set));
  CHECK_FALSE(set.attitude_valid);

  // The IMU live but without attitude: its frames are not cut (as the dataset drops such samples),
  // and no older frame sees the footprint at this speed.
  Drive g(3.5, -0.05);
  g.run(1055ms);
  REQUIRE(g.est->record().vs_status == VsStatus::kRenewed);
  const MonoTime before_gap = g.est->representation().vs_stamp;
  g.imu_attitude = false;
  g.run(2055ms);
  CHECK(g.est->record().vs_status == VsStatus::kNotVisible);
  CHECK(g.est->representation().vs_stamp == before_gap);
  CHECK_FALSE(g.est->representation().vs_attitude_level);
}
