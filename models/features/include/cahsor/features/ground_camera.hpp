#pragma once
// The camera's view of the ground, attitude-aware: where a point on the ground appears in a frame,
// given the camera calibration (pinhole + distortion + mounting on the vehicle) and the vehicle
// body's roll and pitch at the frame's time (the IMU's attitude).
//
// Frames (REP-103, metres, radians):
//   level frame L: origin on the ground under the rear-axle centre, x forward along the heading,
//     kept horizontal, y left, z up (gravity). Ground points have z = 0.
//   body frame B (the calibration's "vehicle frame"): the same origin, rotated by the body's
//     attitude: p_L = R_LB p_B, R_LB = Ry(pitch) Rx(roll) (the Z-Y-X Euler angles of the IMU
//     without yaw; pitch + = nose down, roll + = left side up).
// With roll = pitch = 0 this is the flat-ground projection of the calibration alone
// (bridge::camera::project_vehicle_point, to rounding). The body is taken to turn about the
// origin: the few millimetres by which the real pivot moves the camera matter far less than the
// angle.

#include <array>

#include <opencv2/core.hpp>

#include "cahsor/bridge/camera/camera_config.hpp"

namespace cahsor::features {

struct Attitude {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

class GroundCamera {
 public:
  explicit GroundCamera(const bridge::camera::CameraCalibration& calibration);

  // The camera's pose in the level frame at one attitude, for projecting many points:
  // p_camera = rotation * p_level + offset.
  struct View {
    cv::Matx33d rotation;
    cv::Vec3d offset;
  };
  View view(const Attitude& attitude) const;
  // The pixel of a point given in the level frame; false when it is behind the camera. The pixel
  // may lie outside the image (the caller checks the bounds it needs).
  bool project(const View& view, const std::array<double, 3>& p_level, cv::Point2d& pixel) const;
  bool project(const std::array<double, 3>& p_level, const Attitude& attitude,
               cv::Point2d& pixel) const {
    return project(view(attitude), p_level, pixel);
  }
  cv::Size image_size() const { return size_; }
  const bridge::camera::CameraCalibration& calibration() const { return calibration_; }

 private:
  bridge::camera::CameraCalibration calibration_;
  cv::Size size_;
  cv::Matx33d r_cv_;  // R_vc^T: body (vehicle) frame to camera
  cv::Vec3d t_c_;     // -R_vc^T t_vc
};

}  // namespace cahsor::features
