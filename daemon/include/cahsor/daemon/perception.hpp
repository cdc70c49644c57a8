#pragma once
// Perception, the deterministic part (daemon/README.md: camera -> frame cell -> perception ->
// patch cell). Every camera frame becomes the ground patches the learned model
// consumes (models/networks.hpp: [3][64][64] CHW, RGB in [0,1]):
//   - the grid for MPPI: perception.grid_rows x grid_cols footprints on the ground ahead (cut only
//     when the planner runs: it is the grid's one reader),
//   - the shared-control patch: the footprint on the centre line vehicle_patch_ahead_m ahead.
// Each patch is a bird's-eye view of its footprint through the camera calibration (pinhole +
// distortion + mounting), cut by the shared patch code (models/features: features::PatchMap, the
// same code the dataset builder cuts its training patches with): patch row 0 is the far edge,
// column 0 the left edge. The bilinear taps of every patch pixel are computed once at start; per
// frame each patch pixel is four taps of the frame written straight into preallocated float
// buffers, no allocation (cv::remap allocates scratch per call, so the sampling is done there).
//
// The grid's taps stay fixed at start, cut with the body level: rebuilding every grid map per
// frame with the frame's attitude would cost 1.3-1.6x the grid's cut on top of it (56-59 ms of
// taps against a 35-45 ms cut per 160 x 120 frame on the shared 2-core development host,
// daemon/bench/bench_perception). A consumer that needs attitude-true patches of a few cells (the
// planner's world-fixed cache: only new cells per frame) cuts them itself with
// features::PatchMap and PatchSet::attitude (about 75 us of taps and 50 us of cut per cell
// there). The shared-control patch the learned filter uses is not this one but the
// representation's (representation.hpp: the footprint at t + Δ, through the attitude at the
// frame's time, and the models' encoders).

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/bridge/camera/camera_config.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/thread_runner.hpp"
#include "cahsor/daemon/triple_buffer.hpp"
#include "cahsor/features/footprint.hpp"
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
// To place the grid in the world (the planner's world-fixed cache): grid patch (r, c) is the
// footprint centred (PatchExtractor::centre_x(r), centre_y(c)) in the level frame of the vehicle
// at `capture`, cut with the body attitude `grid_attitude`; `attitude` is the IMU's at `capture`
// and `odom_pose` the vehicle's pose then in perception's odometry plane (representation.hpp:
// RepresentationEstimator::describe fills these three).
struct PatchSet {
  std::uint64_t seq = 0;        // patch sets produced
  std::uint64_t frame_seq = 0;  // the CameraImage they were cut from
  MonoTime frame_stamp{};       // its reception
  std::int64_t sender_t_ns = 0;
  MonoTime capture{};                // its capture on this host (representation.hpp capture_time)
  features::Attitude grid_attitude;  // the attitude the grid's taps were built with (level)
  features::Attitude attitude;       // the IMU attitude at capture ...
  bool attitude_valid = false;       // ... when the IMU window had one
  features::PlanarPose odom_pose;    // the rear axle at capture, odometry plane ...
  std::uint64_t odom_segment = 0;    // ... and its segment (0: no odometry; poses of different
                                     // segments are not related)
  int rows = 0, cols = 0;
  std::vector<float> grid;          // [rows * cols][3][64][64], row-major over (row, col)
  std::vector<float> grid_visible;  // [rows * cols] fraction of each footprint inside the image
  std::vector<float> vehicle;       // [3][64][64]
  float vehicle_visible = 0.0f;
};

bridge::camera::CameraCalibration to_calibration(const CameraCalibrationConfig& c);

class PatchExtractor {
 public:
  // Computes every patch's pixel map (start-up; allocates). `grid` false: the shared-control
  // patch alone, no grid (rows() = cols() = 0). The grid's one reader is the planner; without it
  // the 765 patches of the default grid would be cut for nobody, about 40 ms of every 100 ms
  // frame period on the development host (and 190 ms, more than the period, under ASan).
  PatchExtractor(const CameraCalibrationConfig& calibration, const PerceptionConfig& perception,
                 bool grid = true);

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
  TripleBuffer<PatchSet> patches;    // writer: perception; reader: the planner (its patch cache)
  explicit VisionBuffers(const PatchExtractor& extractor);
};

class RepresentationEstimator;  // representation.hpp

// The perception thread's body: the newest camera frame -> every ground patch (PatchExtractor)
// -> the patch cell, and a summary to perception_ring; with a model, first the terrain
// representation (RepresentationEstimator: ψVS, ψI, novelty -> ch.representation), which also
// steps without a frame (odometry, ψI) and says where each frame was (PatchSet capture, attitude,
// odometry pose). step() returns false when no new frame was waiting (it then waits 5 ms on the
// pacer). overruns() counts frames replaced before perception took them. Real-time part: no
// allocation per frame.
class Perception {
 public:
  // `representation` (optional, outlives this) runs in this thread.
  Perception(const PatchExtractor& extractor, VisionBuffers& buffers, Channels& ch,
             const Clock& clock, Pacer& pacer, RepresentationEstimator* representation = nullptr);
  bool step();
  std::uint64_t overruns() const { return buffers_.frames.overwritten(); }
  std::uint64_t produced() const { return seq_; }

 private:
  const PatchExtractor& ex_;
  VisionBuffers& buffers_;
  Channels& ch_;
  const Clock& clock_;
  Pacer& pacer_;
  RepresentationEstimator* rep_;
  std::uint64_t seq_ = 0;
};

// Without a camera: the representation alone, so a profile with the filter on and no camera
// still has ψI (the filter then runs on I, the supervisor's camera-less representation). Renews
// it from the IMU window whenever it is due (RepresentationEstimator's inertia period).
class InertialPerception {
 public:
  InertialPerception(RepresentationEstimator& representation, const Clock& clock, Pacer& pacer)
      : rep_(representation), clock_(clock), pacer_(pacer) {}
  bool step();  // true when ψI was renewed

 private:
  RepresentationEstimator& rep_;
  const Clock& clock_;
  Pacer& pacer_;
};

}  // namespace cahsor::daemon
