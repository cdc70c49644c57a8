#include "cahsor/daemon/perception.hpp"

#include <cmath>

#include "cahsor/daemon/representation.hpp"

namespace cahsor::daemon {

namespace {

struct Quat {
  double w, x, y, z;
};
Quat operator*(const Quat& a, const Quat& b) {
  return {
      a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
      a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}
constexpr double kDeg = 3.14159265358979323846 / 180.0;

}  // namespace

bridge::camera::CameraCalibration to_calibration(const CameraCalibrationConfig& c) {
  bridge::camera::CameraCalibration k;
  k.intrinsics = {c.width, c.height, c.fx, c.fy, c.cx, c.cy};
  k.distortion.coeffs = {c.k1, c.k2, c.p1, c.p2, c.k3};
  k.extrinsics.t_vc_m = {c.x_m, c.y_m, c.z_m};
  // Optical frame looking forward (camera z = vehicle x, camera x = -y, camera y = -z), then
  // tilted down about the vehicle y axis, then turned about z: R_vc = Rz(yaw) Ry(pitch) R0.
  const Quat q0{0.5, -0.5, 0.5, -0.5};
  const double p = c.pitch_deg * kDeg, y = c.yaw_deg * kDeg;
  const Quat qp{std::cos(p / 2), 0.0, std::sin(p / 2), 0.0};
  const Quat qy{std::cos(y / 2), 0.0, 0.0, std::sin(y / 2)};
  const Quat q = qy * (qp * q0);
  k.extrinsics.q_vc_wxyz = {q.w, q.x, q.y, q.z};
  return k;
}

PatchExtractor::PatchExtractor(const CameraCalibrationConfig& calibration,
                               const PerceptionConfig& perception, bool grid)
    : cfg_(perception), size_(calibration.width, calibration.height) {
  if (!grid) cfg_.grid_rows = cfg_.grid_cols = 0;
  const features::GroundCamera camera(to_calibration(calibration));
  const int n = patches();
  maps_.resize(static_cast<std::size_t>(n));
  for (int p = 0; p < n; ++p) {
    const bool vehicle = p == n - 1;
    features::Footprint f;
    f.x_m = vehicle ? cfg_.vehicle_patch_ahead_m : centre_x(p / cfg_.grid_cols);
    f.y_m = vehicle ? 0.0 : centre_y(p % cfg_.grid_cols);
    f.length_m = cfg_.patch_length_m;
    f.width_m = cfg_.patch_width_m;
    // The body level: the daemon does not feed the IMU attitude to perception yet.
    maps_[static_cast<std::size_t>(p)].build(camera, features::Attitude{}, f);
  }
}

double PatchExtractor::centre_x(int r) const {
  return cfg_.grid_near_m + r * cfg_.grid_row_step_m;
}
double PatchExtractor::centre_y(int c) const {
  return ((cfg_.grid_cols - 1) / 2.0 - c) * cfg_.grid_col_step_m;
}

void PatchExtractor::init(PatchSet& out) const {
  const auto g = static_cast<std::size_t>(cfg_.grid_rows * cfg_.grid_cols);
  out.rows = cfg_.grid_rows;
  out.cols = cfg_.grid_cols;
  out.grid.assign(g * kPatchFloats, 0.0f);
  out.grid_visible.assign(g, 0.0f);
  out.vehicle.assign(kPatchFloats, 0.0f);
}

void PatchExtractor::extract(const cv::Mat& bgr, PatchSet& out) const {
  out.grid_attitude = features::Attitude{};  // the taps were built level (constructor)
  const int g = cfg_.grid_rows * cfg_.grid_cols;
  for (int p = 0; p < g; ++p) {
    const features::PatchMap& m = maps_[static_cast<std::size_t>(p)];
    m.cut(bgr, out.grid.data() + static_cast<std::size_t>(p) * kPatchFloats);
    out.grid_visible[static_cast<std::size_t>(p)] = m.visible();
  }
  const features::PatchMap& v = maps_[static_cast<std::size_t>(g)];
  v.cut(bgr, out.vehicle.data());
  out.vehicle_visible = v.visible();
}

VisionBuffers::VisionBuffers(const PatchExtractor& extractor) {
  frames.init([&](CameraImage& f) { f.bgr.create(extractor.image_size(), CV_8UC3); });
  patches.init([&](PatchSet& p) { extractor.init(p); });
}

Perception::Perception(const PatchExtractor& extractor, VisionBuffers& buffers, Channels& ch,
                       const Clock& clock, Pacer& pacer, RepresentationEstimator* representation)
    : ex_(extractor),
      buffers_(buffers),
      ch_(ch),
      clock_(clock),
      pacer_(pacer),
      rep_(representation) {}

namespace {

PerceptionRecord summary(const PatchSet& out) {
  PerceptionRecord r;
  r.seq = out.seq;
  r.frame_seq = out.frame_seq;
  r.frame_stamp = out.frame_stamp;
  r.sender_t_ns = out.sender_t_ns;
  r.rows = static_cast<std::int16_t>(out.rows);
  r.cols = static_cast<std::int16_t>(out.cols);
  float vis = 0.0f;
  for (float v : out.grid_visible)
    vis += v;
  r.grid_visible_mean =
      out.grid_visible.empty() ? 0.0f : vis / static_cast<float>(out.grid_visible.size());
  r.vehicle_visible = out.vehicle_visible;
  constexpr int kPlane = kPatchSide * kPatchSide;
  for (int c = 0; c < 3; ++c) {
    float sum = 0.0f;
    for (int i = 0; i < kPlane; ++i)
      sum += out.vehicle[static_cast<std::size_t>(c * kPlane + i)];
    r.vehicle_mean_rgb[c] = sum / kPlane;
  }
  return r;
}

}  // namespace

bool Perception::step() {
  using namespace std::chrono_literals;
  const bool frame = buffers_.frames.take();
  // The representation first: it is what the control thread waits for.
  if (rep_ != nullptr) rep_->step(frame ? &buffers_.frames.front() : nullptr, clock_.now());
  if (!frame) {
    pacer_.sleep_until(clock_.now() + 5ms);
    return false;
  }
  const CameraImage& img = buffers_.frames.front();
  PatchSet& out = buffers_.patches.back();
  const MonoTime t0 = clock_.now();
  ex_.extract(img.bgr, out);
  out.seq = ++seq_;
  out.frame_seq = img.seq;
  out.frame_stamp = img.stamp;
  out.sender_t_ns = img.sender_t_ns;
  if (rep_ == nullptr || !rep_->describe(img.seq, out)) {
    out.capture = capture_time(img);
    out.attitude_valid = false;
    out.odom_segment = 0;
  }
  buffers_.patches.publish();
  const MonoTime t1 = clock_.now();

  PerceptionRecord r = summary(out);
  r.t = t1;
  r.frames_skipped = buffers_.frames.overwritten();
  r.extract_us = static_cast<std::int32_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(t1 - t0).count());
  ch_.perception_ring.try_push(r);
  return true;
}

bool InertialPerception::step() {
  using namespace std::chrono_literals;
  const bool renewed = rep_.step(nullptr, clock_.now()).i_renewed;
  pacer_.sleep_until(clock_.now() + 10ms);  // a tenth of the inertia period
  return renewed;
}

}  // namespace cahsor::daemon
