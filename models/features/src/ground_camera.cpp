#include "cahsor/features/ground_camera.hpp"

#include <cmath>

#include "cahsor/bridge/camera/undistort.hpp"

namespace cahsor::features {

GroundCamera::GroundCamera(const bridge::camera::CameraCalibration& calibration)
    : calibration_(calibration),
      size_(calibration.intrinsics.width, calibration.intrinsics.height) {
  r_cv_ = bridge::camera::rotation_vc(calibration.extrinsics).t();
  const auto& t = calibration.extrinsics.t_vc_m;
  t_c_ = -(r_cv_ * cv::Vec3d(t[0], t[1], t[2]));
}

GroundCamera::View GroundCamera::view(const Attitude& a) const {
  // p_B = R_LB^T p_L, R_LB = Ry(pitch) Rx(roll); p_C = R_vc^T (p_B - t_vc).
  const double cp = std::cos(a.pitch_rad), sp = std::sin(a.pitch_rad);
  const double cr = std::cos(a.roll_rad), sr = std::sin(a.roll_rad);
  const cv::Matx33d ry(cp, 0, sp, 0, 1, 0, -sp, 0, cp);
  const cv::Matx33d rx(1, 0, 0, 0, cr, -sr, 0, sr, cr);
  return {r_cv_ * (ry * rx).t(), t_c_};
}

bool GroundCamera::project(const View& v, const std::array<double, 3>& p,
                           cv::Point2d& pixel) const {
  const cv::Vec3d c = v.rotation * cv::Vec3d(p[0], p[1], p[2]) + v.offset;
  return bridge::camera::project_camera_point(calibration_, {c[0], c[1], c[2]}, pixel);
}

}  // namespace cahsor::features
