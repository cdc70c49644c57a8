#include "cahsor/features/ground_camera.hpp"

#include <cmath>

#include "cahsor/bridge/camera/undistort.hpp"

namespace cahsor::features {

GroundCamera::GroundCamera(const bridge::camera::CameraCalibration& calibration)
    : calibration_(calibration),
      size_(calibration.intrinsics.width, calibration.intrinsics.height) {}

bool GroundCamera::project(const std::array<double, 3>& p_level, const Attitude& a,
                           cv::Point2d& pixel) const {
  std::array<double, 3> p = p_level;
  if (a.roll_rad != 0.0 || a.pitch_rad != 0.0) {
    // p_B = R_LB^T p_L with R_LB = Ry(pitch) Rx(roll): first Ry(-pitch), then Rx(-roll).
    const double cp = std::cos(a.pitch_rad), sp = std::sin(a.pitch_rad);
    const double cr = std::cos(a.roll_rad), sr = std::sin(a.roll_rad);
    const double x1 = cp * p[0] - sp * p[2];
    const double z1 = sp * p[0] + cp * p[2];
    const double y1 = p[1];
    p = {x1, cr * y1 + sr * z1, -sr * y1 + cr * z1};
  }
  return bridge::camera::project_vehicle_point(calibration_, p, pixel);
}

}  // namespace cahsor::features
