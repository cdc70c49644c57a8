#pragma once
// What the builder needs to know: the vehicle's own configuration (the cahsord YAML the drive was
// made with: camera.calibration, perception.patch_length_m / patch_width_m, imu.mounting) and the
// dataset's parameters (a YAML file of its own, tools/dataset/README.md). load_config.hpp reads
// both from their files.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "cahsor/bridge/camera/camera_config.hpp"
#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/dataset/pose_track.hpp"
#include "cahsor/dataset/recording.hpp"
#include "cahsor/features/footprint.hpp"

namespace cahsor::dataset {

// A held-out area: a polygon of (latitude, longitude) vertices in degrees (WGS-84), drawn on a
// map the way an operator marks terrain kept out of training.
struct HeldOutRegion {
  std::string name;
  std::vector<std::array<double, 2>> lat_lon_deg;
};

struct DatasetConfig {
  // ---- from the vehicle configuration
  std::string vehicle_config;  // its path, for the manifest
  bridge::camera::CameraCalibration calibration;
  double patch_length_m = 1.0, patch_width_m = 0.66;

  // ---- sampling
  double sample_rate_hz = 10.0;  // 5..10
  double horizon_s =
      features::training::kHorizonS;  // Δ: labels and footprint at t + Δ (the control latency)
  double label_window_s = 0.1;
  double footprint_centre_x_m =
      features::training::kFootprintCentreXM;  // footprint centre ahead of the rear axle (body
                                               // centre)
  int imu_window = 400;                        // 2 s at 200 Hz (models/FORMAT.md 3.4)
  double command_period_s = 0.02;              // the daemon's 50 Hz tick (FORMAT.md 3.6)

  // ---- views: past frames the footprint at t + Δ is cut from
  int max_views = 3;
  int min_views = 2;  // fewer qualifying: flagged kFewViews
  double min_visible =
      features::training::kMinVisible;  // fraction of the patch's pixels inside the frame
  double view_history_s = features::training::kViewHistoryS;  // frames taken in [t - this, t]
  double max_view_distance_m =
      features::training::kMaxViewDistanceM;  // camera to footprint centre (resolution falls with
                                              // range)
  // Every view cut at the body level (roll = pitch = 0) instead of the IMU's attitude, as cahsord
  // cuts its frames while the IMU is lost: to measure what that costs the heads
  // (tools/train/compare_level_cut.py), never for training.
  bool level_views = false;

  // ---- flags
  double rollover_tilt_deg = 45.0;  // tilt beyond this: rolled over
  double upright_settle_s = 1.0;    // after a rollover, until upright this long
  double lift_tilt_deg = 10.0;      // tilt beyond what the suspension allows: wheels lifted
  // Lateral specific force (level frame) at which the inside wheels unload: the static stability
  // factor track / (2 CoM height), in g; held at least lift_min_s.
  double lift_lateral_g = 0.48 / (2 * 0.21);
  double lift_min_s = 0.05;
  double freefall_g = 0.5;        // |specific force| below this (g): in the air
  double freefall_min_s = 0.015;  // ... for at least this long
  bool held_out_log = false;      // the whole log is held out (a held-out location)
  std::vector<HeldOutRegion> held_out_regions;

  // ---- sensors and estimation
  RecordingOptions recording;
  PoseOptions pose;

  // ---- output
  int shard_samples = 1024;
};

}  // namespace cahsor::dataset
