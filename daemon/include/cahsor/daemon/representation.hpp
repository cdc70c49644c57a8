#pragma once
// Perception's learned part: camera frames, the vehicle's motion and the IMU window -> the terrain
// representation the shared-control filter reads (topics.hpp RepresentationTopic,
// ch.representation), computed as the networks were trained (tools/dataset/README.md "What a sample
// is"):
//   - at each new frame, t = now: the vehicle's pose at t + Δ (perception.predict_ahead_s)
//   predicted
//     on the Ackermann arc of its measured speed and steering (ch.vehicle, 0x221);
//   - the footprint the vehicle occupies there (perception.patch_length_m x patch_width_m, centred
//     footprint_centre_x_m ahead of the rear axle, along the heading at t + Δ) placed in the past
//     frames by this module's odometry (the same Ackermann model integrated between steps);
//   - cut from the newest frame taken in [t - history_s, t] that sees at least min_visible of it,
//     within max_view_distance_m, through the calibration and the IMU attitude at that frame's
//     capture time (ImuWindow: attitude_at), with the dataset builder's own code
//     (features::footprint_in_frame, estimate/build_visible_enough, PatchMap::cut);
//   - with the IMU lost (no sample within the IMU timeout before the frame's capture, or none at
//     all), the frame is cut at the body level (roll = pitch = 0: the ground taken to be the plane
//     the wheels stand on) and the record says so (vs_attitude_level), so that the filter keeps
//     ψVS for as long as the IMU is gone (IMU stale -> VS). What that costs the heads, against
//     the IMU-attitude cut of the same drives: tools/train/compare_level_cut.py. A frame in a gap
//     of a live IMU is not cut (the dataset builder drops such samples: tools/dataset README,
//     imu_gap);
//   - ψVS = Model::vs(patch, (vx, vy)): (vx, vy) the body-frame ground velocity from the pose
//     estimate (ch.pose) when it is valid and fresh, else (wheel speed, 0) (the dataset's is the
//     rear-axle ground velocity at t);
//   - ψI = Model::inertia(window) when the IMU window is full (400 samples, 200 Hz, vehicle frame);
//   - the novelty of ψVS, ψI and [ψVS ‖ ψI] (QueryEngine::novelty).
// A part that cannot be renewed (no frame sees the footprint, no vehicle feedback, the IMU window
// not full or stale) keeps its last value and stamp: the reader judges by the stamps.
//
// Differences from training that remain, on purpose: the pose at t + Δ is predicted (training uses
// the pose the vehicle reached); the footprint comes from one frame, the newest that sees it
// (training cut up to views.max frames, spread in time: any one of them is a training input); the
// past frames' poses come from wheel odometry (training: the smoothed GNSS/IMU/wheel track).
//
// Real-time contract after construction: no allocation (frames, maps, patch, the models::Workspace
// all made at start), no lock, no system call but the injected clock. step() is what the
// perception thread calls once per loop: with the newest frame when there is a new one, and with
// none at the loop's idle rate (odometry, ψI without a camera).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/features/footprint.hpp"
#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"
#include "cahsor/representation_t.hpp"

namespace cahsor::daemon {

// A frame's capture time on this host: the sender's stamp (an LCM camera on this host: the same
// CLOCK_MONOTONIC, as image_t.t_ns says and as the dataset builder reads it) when it lies within
// the second before reception, else the reception time.
MonoTime capture_time(const CameraImage& frame);

// Planar dead reckoning of the rear-axle centre from the vehicle's speed and steering (0x221),
// Ackermann, integrated between updates. Invalid while there is no fresh motion feedback; each
// loss starts a new segment (poses of different segments are not related).
class Odometry {
 public:
  Odometry(const VehicleGeometryConfig& geometry, Duration feedback_timeout);
  void update(const VehicleFeedback& fb, MonoTime now);
  bool valid() const { return valid_; }
  std::uint64_t segment() const { return segment_; }
  // The pose at t on the current arc (t near the last update: forward to predict, back to place a
  // frame captured a little before).
  features::PlanarPose at(MonoTime t) const;
  double speed() const { return v_; }
  double steer() const { return steer_; }

 private:
  VehicleGeometryConfig geometry_;
  Duration timeout_;
  bool valid_ = false;
  std::uint64_t segment_ = 0;
  MonoTime t_{};
  features::PlanarPose pose_;
  double v_ = 0.0, steer_ = 0.0;
};

// A frame kept for later views of the footprint.
struct HistoryFrame {
  cv::Mat bgr;  // preallocated, the calibration's size
  MonoTime capture{};
  std::uint64_t seq = 0;
  features::PlanarPose pose;    // odometry at capture
  std::uint64_t segment = 0;    // odometry segment of `pose`
  features::Attitude attitude;  // the IMU's at capture; or the body level, see attitude_level
  bool attitude_valid = false;  // the IMU window had an attitude at capture
  bool attitude_level = false;  // it did not and the IMU was lost: cut at the body level
};

// The last `capacity` frames, consecutive ones at least `spacing` apart (a newer frame replaces the
// newest until the spacing is reached, so the newest frame is always there). Oldest evicted.
class FrameHistory {
 public:
  FrameHistory(int capacity, cv::Size size, Duration spacing);
  // The slot the next frame goes into (filled by the caller, then commit()).
  HistoryFrame& next(MonoTime capture);
  void commit();
  void clear() { size_ = 0; }
  int size() const { return size_; }
  // i = 0: newest.
  const HistoryFrame& newest(int i) const;

 private:
  std::vector<HistoryFrame> slots_;
  int head_ = -1;  // newest slot
  int size_ = 0;
  bool replace_ = false;  // next() reuses the newest slot
  Duration spacing_;
};

// The record as telemetry publishes it on CAHSOR_REPRESENTATION.
representation_t to_lcm(const RepresentationRecord& r);

class RepresentationEstimator {
 public:
  // `model` is shared, not owned (immutable after load; the filter uses the same one): it must
  // outlive the estimator (the composition root holds it).
  RepresentationEstimator(const DaemonConfig& cfg, const models::Model& model, Channels& ch,
                          const Clock& clock);
  // Loads the weight file and owns it (models::WeightFileError naming it on any problem).
  RepresentationEstimator(const DaemonConfig& cfg, const std::string& weights_path, Channels& ch,
                          const Clock& clock);
  RepresentationEstimator(const RepresentationEstimator&) = delete;
  RepresentationEstimator& operator=(const RepresentationEstimator&) = delete;

  // One loop of the perception thread: `frame` the newest camera frame when it is new (BGR at the
  // calibration's size), else nullptr. Writes ch.representation when ψVS or ψI was renewed.
  const RepresentationRecord& step(const CameraImage* frame, MonoTime now);

  // Fills the PatchSet fields that place a frame in the world (capture, attitude, odometry pose:
  // perception.hpp) for frame `frame_seq` when it is the newest in the history (the step just
  // given it); false otherwise (fields untouched).
  bool describe(std::uint64_t frame_seq, PatchSet& out) const;

  const RepresentationTopic& representation() const { return rep_; }
  const RepresentationRecord& record() const { return rec_; }
  // The patch ψVS was last computed from ([3][64][64] RGB in [0, 1]; and as the bytes it was cut
  // to, the dataset's form) and its footprint in that frame's level frame.
  const float* patch() const { return patch_.data(); }
  const std::uint8_t* patch_bytes() const { return patch_bytes_.data(); }
  const features::Footprint& footprint() const { return footprint_; }
  const Odometry& odometry() const { return odom_; }
  const FrameHistory& history() const { return history_; }
  const models::Model& model() const { return *model_; }

 private:
  RepresentationEstimator(const DaemonConfig& cfg, std::unique_ptr<const models::Model> owned,
                          Channels& ch, const Clock& clock);
  void remember(const CameraImage& frame, MonoTime now);
  // No IMU sample within the IMU timeout before `capture` (or none at all).
  bool imu_lost_at(MonoTime capture) const;
  VsStatus renew_vs(MonoTime now);
  bool renew_i(MonoTime now, bool new_frame);
  void speed_input(MonoTime now, float& vx, float& vy);

  PerceptionConfig cfg_;
  Duration feedback_timeout_, imu_timeout_;
  std::unique_ptr<const models::Model> owned_;  // the path constructor's
  const models::Model* model_;
  models::QueryEngine engine_;
  models::Workspace ws_;
  Channels& ch_;
  const Clock& clock_;
  features::GroundCamera camera_;
  features::FootprintSpec spec_;
  Odometry odom_;
  FrameHistory history_;
  features::PatchMap map_;
  features::Footprint footprint_;
  std::vector<float> patch_;               // [kPatchFloats]
  std::vector<std::uint8_t> patch_bytes_;  // the same, as cut (the dataset's bytes)
  // Topic copies (big: kept here, not on the stack).
  ImuWindow imu_;
  VehicleFeedback vehicle_;
  PoseEstimate pose_;
  RepresentationTopic rep_;
  RepresentationRecord rec_;
  MonoTime last_i_{};
  std::uint64_t i_window_seq_ = 0;
  std::uint64_t vs_frame_seq_ = 0;
};

}  // namespace cahsor::daemon
