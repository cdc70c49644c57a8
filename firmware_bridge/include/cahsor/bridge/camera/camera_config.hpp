#pragma once
// Camera configuration: which source, plus the calibration the perception code needs
// (pinhole intrinsics, OpenCV distortion, camera-to-vehicle extrinsics). Plain structs; the
// daemon parses YAML into them.

#include <array>
#include <string>

namespace cahsor::bridge::camera {

struct Intrinsics {
  int width = 0, height = 0;  // image size the calibration belongs to
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

// OpenCV plumb-bob order: k1, k2, p1, p2, k3 (all zero = no distortion).
struct Distortion {
  std::array<double, 5> coeffs{};
};

// Camera pose in the vehicle frame (x forward, y left, z up, origin at the rear axle centre on
// the ground): p_vehicle = R_vc * p_camera + t_vc. Camera axes are OpenCV's: x right, y down,
// z forward (optical axis). R_vc as a quaternion (w, x, y, z).
struct Extrinsics {
  std::array<double, 3> t_vc_m{0, 0, 0};
  std::array<double, 4> q_vc_wxyz{0.5, -0.5, 0.5, -0.5};  // optical frame looking forward
};

struct CameraCalibration {
  Intrinsics intrinsics;
  Distortion distortion;
  Extrinsics extrinsics;
};

enum class CameraSourceKind {
  kV4l2,       // uri = "/dev/video0" (opened with CAP_V4L2)
  kGStreamer,  // uri = a GStreamer pipeline ending in appsink (CAP_GSTREAMER)
  kFile,       // uri = a video file (CAP_FFMPEG); end of file = end of stream unless loop
  kLcm,        // uri = LCM URL; channel = LCM channel carrying cahsor::image_t
};

struct CameraConfig {
  CameraSourceKind kind = CameraSourceKind::kV4l2;
  std::string uri = "/dev/video0";
  std::string channel = "CAHSOR_CAMERA";  // kLcm only
  // Requested capture mode for V4L2 (0 = leave the driver's default).
  int width = 0, height = 0;
  double fps = 0;
  std::string fourcc = "MJPG";  // V4L2 pixel format request ("" = default)
  bool loop_file = false;       // kFile: rewind at the end (replay tests, demos)
  std::string name = "front";
  CameraCalibration calibration;
};

}  // namespace cahsor::bridge::camera
