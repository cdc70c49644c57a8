#include "cahsor/bridge/camera/undistort.hpp"

#include <cmath>

namespace cahsor::bridge::camera {

cv::Matx33d camera_matrix(const Intrinsics& k) {
  return {k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1};
}

cv::Mat distortion_vector(const Distortion& d) {
  cv::Mat m(1, 5, CV_64F);
  for (int i = 0; i < 5; ++i)
    m.at<double>(0, i) = d.coeffs[static_cast<std::size_t>(i)];
  return m;
}

cv::Matx33d rotation_vc(const Extrinsics& e) {
  double w = e.q_vc_wxyz[0], x = e.q_vc_wxyz[1], y = e.q_vc_wxyz[2], z = e.q_vc_wxyz[3];
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (n <= 0) return cv::Matx33d::eye();
  w /= n;
  x /= n;
  y /= n;
  z /= n;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
          2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
}

bool project_vehicle_point(const CameraCalibration& c, const std::array<double, 3>& p_vehicle,
                           cv::Point2d& pixel) {
  // p_camera = R_vc^T (p_vehicle - t_vc)
  const cv::Matx33d r = rotation_vc(c.extrinsics);
  const cv::Vec3d d(p_vehicle[0] - c.extrinsics.t_vc_m[0], p_vehicle[1] - c.extrinsics.t_vc_m[1],
                    p_vehicle[2] - c.extrinsics.t_vc_m[2]);
  const cv::Vec3d pc = r.t() * d;
  return project_camera_point(c, {pc[0], pc[1], pc[2]}, pixel);
}

bool project_camera_point(const CameraCalibration& c, const std::array<double, 3>& pc,
                          cv::Point2d& pixel) {
  if (pc[2] <= 1e-9) return false;
  const double x = pc[0] / pc[2], y = pc[1] / pc[2];
  const auto& k = c.distortion.coeffs;  // k1 k2 p1 p2 k3 (OpenCV plumb bob)
  const double r2 = x * x + y * y;
  const double radial = 1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2;
  const double xd = x * radial + 2 * k[2] * x * y + k[3] * (r2 + 2 * x * x);
  const double yd = y * radial + k[2] * (r2 + 2 * y * y) + 2 * k[3] * x * y;
  pixel.x = c.intrinsics.fx * xd + c.intrinsics.cx;
  pixel.y = c.intrinsics.fy * yd + c.intrinsics.cy;
  return true;
}

}  // namespace cahsor::bridge::camera
