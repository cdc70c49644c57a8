#pragma once
// Calibration helpers: camera matrix / distortion as OpenCV objects, and camera-to-vehicle
// projection (used by the BEV homography in models/).

#include <array>

#include <opencv2/core.hpp>

#include "cahsor/bridge/camera/camera_config.hpp"

namespace cahsor::bridge::camera {

cv::Matx33d camera_matrix(const Intrinsics& k);
cv::Mat distortion_vector(const Distortion& d);  // 1x5 CV_64F
cv::Matx33d rotation_vc(const Extrinsics& e);    // from the quaternion (normalised)
// Projects a point given in the vehicle frame into pixel coordinates (with distortion).
// Returns false when the point is behind the camera.
bool project_vehicle_point(const CameraCalibration& c, const std::array<double, 3>& p_vehicle,
                           cv::Point2d& pixel);
// The same from a point already in the camera frame (x right, y down, z forward).
bool project_camera_point(const CameraCalibration& c, const std::array<double, 3>& p_camera,
                          cv::Point2d& pixel);

}  // namespace cahsor::bridge::camera
