#include "cahsor/features/patch.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::features {

namespace {
// Patch pixel -> ground point for one footprint, its heading's sine and cosine taken once.
struct FootprintAxes {
  explicit FootprintAxes(const Footprint& f)
      : f_(f), c_(std::cos(f.yaw_rad)), s_(std::sin(f.yaw_rad)) {}
  void point(int v, int u, double& x, double& y) const {
    // Offsets in the footprint's own axes: forward (row 0 = far edge), left (column 0 = left).
    const double a = f_.length_m / 2 - (v + 0.5) * f_.length_m / kPatchSide;
    const double b = f_.width_m / 2 - (u + 0.5) * f_.width_m / kPatchSide;
    x = f_.x_m + c_ * a - s_ * b;
    y = f_.y_m + s_ * a + c_ * b;
  }

 private:
  const Footprint& f_;
  double c_, s_;
};
}  // namespace

void footprint_point(const Footprint& f, int v, int u, double& x, double& y) {
  FootprintAxes(f).point(v, u, x, y);
}

PatchMap::PatchMap() : taps_(static_cast<std::size_t>(kPatchPlane)) {}

namespace {
bool inside(const cv::Point2d& px, const cv::Size& size) {
  return px.x >= 0 && px.y >= 0 && px.x <= size.width - 1 && px.y <= size.height - 1;
}
}  // namespace

float PatchMap::build(const GroundCamera& camera, const Attitude& attitude,
                      const Footprint& footprint) {
  const cv::Size size = camera.image_size();
  const int w = size.width, h = size.height;
  width_ = w;
  const GroundCamera::View view = camera.view(attitude);
  const FootprintAxes axes(footprint);
  int visible = 0;
  for (int v = 0; v < kPatchSide; ++v) {
    for (int u = 0; u < kPatchSide; ++u) {
      Tap& t = taps_[static_cast<std::size_t>(v * kPatchSide + u)];
      t = Tap{};
      double x = 0, y = 0;
      axes.point(v, u, x, y);
      cv::Point2d px;
      if (!camera.project(view, {x, y, 0.0}, px) || !inside(px, size)) continue;  // black
      ++visible;
      // Bilinear taps (x0, y0) .. (x0 + 1, y0 + 1), kept inside the image.
      const int x0 = std::min(static_cast<int>(px.x), w - 2);
      const int y0 = std::min(static_cast<int>(px.y), h - 2);
      t.offset = (y0 * w + x0) * 3;
      t.ax = static_cast<float>(px.x - x0);
      t.ay = static_cast<float>(px.y - y0);
    }
  }
  visible_ = static_cast<float>(visible) / static_cast<float>(kPatchPlane);
  return visible_;
}

float PatchMap::estimate_visible(const GroundCamera& camera, const Attitude& attitude,
                                 const Footprint& footprint, int step) {
  const cv::Size size = camera.image_size();
  const GroundCamera::View view = camera.view(attitude);
  const FootprintAxes axes(footprint);
  int visible = 0, total = 0;
  for (int v = step / 2; v < kPatchSide; v += step) {
    for (int u = step / 2; u < kPatchSide; u += step) {
      double x = 0, y = 0;
      axes.point(v, u, x, y);
      cv::Point2d px;
      ++total;
      if (camera.project(view, {x, y, 0.0}, px) && inside(px, size)) ++visible;
    }
  }
  return total == 0 ? 0.0f : static_cast<float>(visible) / static_cast<float>(total);
}

template <typename Out, typename Store>
void PatchMap::sample(const cv::Mat& bgr, Out* out, Store store) const {
  const std::uint8_t* img = bgr.ptr<std::uint8_t>(0);
  const int row = width_ * 3;
  for (int i = 0; i < kPatchPlane; ++i) {
    const Tap& t = taps_[static_cast<std::size_t>(i)];
    if (t.offset < 0) {
      out[i] = out[kPatchPlane + i] = out[2 * kPatchPlane + i] = Out{0};
      continue;
    }
    const std::uint8_t* p00 = img + t.offset;
    const std::uint8_t* p10 = p00 + row;
    const float w00 = (1.0f - t.ax) * (1.0f - t.ay), w01 = t.ax * (1.0f - t.ay);
    const float w10 = (1.0f - t.ax) * t.ay, w11 = t.ax * t.ay;
    for (int c = 0; c < 3; ++c) {
      const float v = w00 * p00[c] + w01 * p00[3 + c] + w10 * p10[c] + w11 * p10[3 + c];
      out[(2 - c) * kPatchPlane + i] = store(v);  // BGR in, RGB planes out
    }
  }
}

void PatchMap::cut(const cv::Mat& bgr, float* out) const {
  constexpr float kScale = 1.0f / 255.0f;
  sample(bgr, out, [](float v) { return std::min(v * kScale, 1.0f); });
}

void PatchMap::cut(const cv::Mat& bgr, std::uint8_t* out) const {
  sample(bgr, out,
         [](float v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L)); });
}

}  // namespace cahsor::features
