#include "cahsor/daemon/perception.hpp"

#include <algorithm>
#include <cmath>

#include "cahsor/bridge/camera/undistort.hpp"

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
                               const PerceptionConfig& perception)
    : cfg_(perception), size_(calibration.width, calibration.height) {
  const bridge::camera::CameraCalibration cal = to_calibration(calibration);
  const int n = patches();
  const auto taps = static_cast<std::size_t>(n) * kPatchSide * kPatchSide;
  taps_.assign(taps, Tap{});
  visible_.assign(static_cast<std::size_t>(n), 0.0f);
  const double len = cfg_.patch_length_m, wid = cfg_.patch_width_m;
  const int w = size_.width, h = size_.height;
  for (int p = 0; p < n; ++p) {
    const bool vehicle = p == n - 1;
    const double gx = vehicle ? cfg_.vehicle_patch_ahead_m : centre_x(p / cfg_.grid_cols);
    const double gy = vehicle ? 0.0 : centre_y(p % cfg_.grid_cols);
    int inside = 0;
    for (int v = 0; v < kPatchSide; ++v) {
      for (int u = 0; u < kPatchSide; ++u) {
        // Row 0 = far edge, column 0 = left edge: a bird's-eye view looking forward.
        const double x = gx + len / 2 - (v + 0.5) * len / kPatchSide;
        const double y = gy + wid / 2 - (u + 0.5) * wid / kPatchSide;
        cv::Point2d px;
        const bool front = bridge::camera::project_vehicle_point(cal, {x, y, 0.0}, px);
        Tap& t = taps_[(static_cast<std::size_t>(p) * kPatchSide + v) * kPatchSide + u];
        if (!front || px.x < 0 || px.y < 0 || px.x > w - 1 || px.y > h - 1) continue;  // black
        ++inside;
        // Bilinear taps (x0, y0) .. (x0 + 1, y0 + 1), kept inside the image.
        const int x0 = std::min(static_cast<int>(px.x), w - 2);
        const int y0 = std::min(static_cast<int>(px.y), h - 2);
        t.offset = (y0 * w + x0) * 3;
        t.ax = static_cast<float>(px.x - x0);
        t.ay = static_cast<float>(px.y - y0);
      }
    }
    visible_[static_cast<std::size_t>(p)] =
        static_cast<float>(inside) / static_cast<float>(kPatchSide * kPatchSide);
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

void PatchExtractor::cut(const cv::Mat& bgr, int patch, float* out) const {
  constexpr float kScale = 1.0f / 255.0f;
  constexpr int kPlane = kPatchSide * kPatchSide;
  const std::uint8_t* img = bgr.ptr<std::uint8_t>(0);
  const int row = size_.width * 3;
  const Tap* taps = taps_.data() + static_cast<std::size_t>(patch) * kPlane;
  for (int i = 0; i < kPlane; ++i) {
    const Tap& t = taps[i];
    if (t.offset < 0) {
      out[i] = out[kPlane + i] = out[2 * kPlane + i] = 0.0f;
      continue;
    }
    const std::uint8_t* p00 = img + t.offset;
    const std::uint8_t* p10 = p00 + row;
    const float w00 = (1.0f - t.ax) * (1.0f - t.ay), w01 = t.ax * (1.0f - t.ay);
    const float w10 = (1.0f - t.ax) * t.ay, w11 = t.ax * t.ay;
    for (int c = 0; c < 3; ++c) {
      const float v = w00 * p00[c] + w01 * p00[3 + c] + w10 * p10[c] + w11 * p10[3 + c];
      out[(2 - c) * kPlane + i] = std::min(v * kScale, 1.0f);  // BGR in, RGB planes out
    }
  }
}

void PatchExtractor::extract(const cv::Mat& bgr, PatchSet& out) const {
  const int g = cfg_.grid_rows * cfg_.grid_cols;
  for (int p = 0; p < g; ++p) {
    cut(bgr, p, out.grid.data() + static_cast<std::size_t>(p) * kPatchFloats);
    out.grid_visible[static_cast<std::size_t>(p)] = visible_[static_cast<std::size_t>(p)];
  }
  cut(bgr, g, out.vehicle.data());
  out.vehicle_visible = visible_[static_cast<std::size_t>(g)];
}

}  // namespace cahsor::daemon
