#pragma once
// Ground patches: the bird's-eye view of a rectangle on the ground, cut from a camera frame
// through GroundCamera (the calibration and the body attitude at the frame's time). The one
// implementation behind the daemon's perception and the dataset builder (tools/dataset), so a
// patch the model was trained on and a patch it sees on the vehicle are cut the same way.
//
// A patch is [3][64][64] CHW, R, G, B planes (the learned model's input, models/FORMAT.md 3.1).
// Row 0 is the footprint's far (front) edge, column 0 its left edge, as seen looking along the
// footprint's heading. Pixels whose ground point is outside the frame (or behind the camera)
// are black (0) and do not count as visible.
//
// Two steps: PatchMap::build() computes, per patch pixel, the frame pixel its ground point
// projects to as a byte offset and bilinear weights (allocates nothing once sized, but projects
// 4096 points); cut() samples a frame through that map (no allocation, no projection). A fixed
// camera pose and footprint (the daemon's grid) builds once and cuts every frame.

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/features/ground_camera.hpp"

namespace cahsor::features {

inline constexpr int kPatchSide = 64;
inline constexpr int kPatchPlane = kPatchSide * kPatchSide;
inline constexpr int kPatchFloats = 3 * kPatchPlane;

// A rectangle on the ground in a frame's level frame (ground_camera.hpp): centre, the heading
// of its length axis (0 = the vehicle's forward direction at the frame's time), length along
// that axis, width across it.
struct Footprint {
  double x_m = 0.0, y_m = 0.0;
  double yaw_rad = 0.0;
  double length_m = 1.0, width_m = 0.66;
};

// The ground point (level frame, z = 0) at the centre of patch pixel (row v, column u).
void footprint_point(const Footprint& f, int v, int u, double& x, double& y);

class PatchMap {
 public:
  PatchMap();  // sized for one patch; every pixel invisible
  // Maps every patch pixel of `footprint` into frames of `camera` taken at body attitude
  // `attitude`. Returns the visible fraction (also visible()).
  float build(const GroundCamera& camera, const Attitude& attitude, const Footprint& footprint);
  // The visible fraction from a coarse step x step subsample of the pixels (step divides 64):
  // the cheap test before a full build().
  static float estimate_visible(const GroundCamera& camera, const Attitude& attitude,
                                const Footprint& footprint, int step);
  float visible() const { return visible_; }

  // Samples `bgr` (CV_8UC3, camera.image_size(), continuous) through the map: RGB planes in
  // [0, 1] into out[kPatchFloats], or rounded to 0..255 into out[kPatchFloats] bytes.
  void cut(const cv::Mat& bgr, float* out) const;
  void cut(const cv::Mat& bgr, std::uint8_t* out) const;

 private:
  // One patch pixel: the frame pixel (x0, y0) as a byte offset (-1: not visible) and the
  // bilinear weights towards (x0 + 1, y0 + 1).
  struct Tap {
    std::int32_t offset = -1;
    float ax = 0.0f, ay = 0.0f;
  };
  template <typename Out, typename Store>
  void sample(const cv::Mat& bgr, Out* out, Store store) const;

  std::vector<Tap> taps_;  // [64][64]
  int width_ = 0;          // frame width the offsets are for
  float visible_ = 0.0f;
};

}  // namespace cahsor::features
