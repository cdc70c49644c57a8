#pragma once
// Perception, the deterministic part (daemon/README.md: camera -> frame cell -> perception ->
// patch cell). Every camera frame becomes the ground patches the learned model
// consumes (models/networks.hpp: [3][64][64] CHW, RGB in [0,1]):
//   - the grid for MPPI: perception.grid_rows x grid_cols footprints on the ground ahead,
//   - the shared-control patch: the footprint on the centre line vehicle_patch_ahead_m ahead.
// Each patch is a bird's-eye view of its footprint through the camera calibration (pinhole +
// distortion + mounting), cut by the shared patch code (models/features: features::PatchMap, the
// same code the dataset builder cuts its training patches with): patch row 0 is the far edge,
// column 0 the left edge. The bilinear taps of every patch pixel are computed once at start; per
// frame each patch pixel is four taps of the frame written straight into preallocated float
// buffers, no allocation (cv::remap allocates scratch per call, so the sampling is done there).
//
// What is not here yet, on purpose: the body attitude (the patch code takes the IMU's roll and
// pitch; the daemon still cuts with the body level, taps fixed at start), the original's rolling
// time history of grid rows and the under-vehicle patch from past frames (both need odometry
// poses), and any model inference (the CAHSOR filter consumes PatchSet later).

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/bridge/camera/camera_config.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/thread_runner.hpp"
#include "cahsor/daemon/triple_buffer.hpp"
#include "cahsor/features/patch.hpp"

namespace cahsor::daemon {

inline constexpr int kPatchSide = features::kPatchSide;
inline constexpr int kPatchFloats = features::kPatchFloats;

// The camera thread's output: the newest frame, resized to the calibration's image size, BGR.
struct CameraImage {
  MonoTime stamp{};              // reception on this host
  std::int64_t sender_t_ns = 0;  // the sender's capture time (LCM source)
  std::uint64_t seq = 0;         // frames delivered by the source
  cv::Mat bgr;                   // CV_8UC3, calibration width x height (preallocated)
};

// Perception's output for the learned filter and the planner.
struct PatchSet {
  std::uint64_t seq = 0;        // patch sets produced
  std::uint64_t frame_seq = 0;  // the CameraImage they were cut from
  MonoTime frame_stamp{};
  std::int64_t sender_t_ns = 0;
  int rows = 0, cols = 0;
  std::vector<float> grid;          // [rows * cols][3][64][64], row-major over (row, col)
  std::vector<float> grid_visible;  // [rows * cols] fraction of each footprint inside the image
  std::vector<float> vehicle;       // [3][64][64]
  float vehicle_visible = 0.0f;
};

bridge::camera::CameraCalibration to_calibration(const CameraCalibrationConfig& c);

class PatchExtractor {
 public:
  // Computes every patch's pixel map (start-up; allocates).
  PatchExtractor(const CameraCalibrationConfig& calibration, const PerceptionConfig& perception);

  int rows() const { return cfg_.grid_rows; }
  int cols() const { return cfg_.grid_cols; }
  int patches() const { return cfg_.grid_rows * cfg_.grid_cols + 1; }  // grid + vehicle patch
  cv::Size image_size() const { return size_; }
  // Ground centre (vehicle frame, m) of grid patch (r, c).
  double centre_x(int r) const;
  double centre_y(int c) const;

  // Shapes `out` (start-up).
  void init(PatchSet& out) const;
  // Cuts every patch of `bgr` (image_size(), CV_8UC3, continuous) into `out` (shaped by
  // init()). Real-time part: no allocation.
  void extract(const cv::Mat& bgr, PatchSet& out) const;

 private:
  PerceptionConfig cfg_;
  cv::Size size_;
  std::vector<features::PatchMap> maps_;  // grid patches row-major, then the vehicle patch
};

// The camera -> perception hand-over: frames from the camera reader, patch sets from perception
// (to the learned filter). Shaped once at start-up for the extractor's image and grid.
struct VisionBuffers {
  TripleBuffer<CameraImage> frames;  // writer: camera reader; reader: perception
  TripleBuffer<PatchSet> patches;    // writer: perception; reader: the learned filter
  explicit VisionBuffers(const PatchExtractor& extractor);
};

// The perception thread's body: the newest camera frame -> every ground patch (PatchExtractor)
// -> the patch cell, and a summary to perception_ring. step() returns false when no new frame was
// waiting (it then waits 5 ms on the pacer). overruns() counts frames replaced before perception
// took them. Real-time part: no allocation per frame.
class Perception {
 public:
  Perception(const PatchExtractor& extractor, VisionBuffers& buffers, Channels& ch,
             const Clock& clock, Pacer& pacer);
  bool step();
  std::uint64_t overruns() const { return buffers_.frames.overwritten(); }
  std::uint64_t produced() const { return seq_; }

 private:
  const PatchExtractor& ex_;
  VisionBuffers& buffers_;
  Channels& ch_;
  const Clock& clock_;
  Pacer& pacer_;
  std::uint64_t seq_ = 0;
};

}  // namespace cahsor::daemon
