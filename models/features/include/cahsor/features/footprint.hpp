#pragma once
// Where the ground footprint of a sample lies in a past camera frame, and which frames see it:
// the one implementation behind the dataset builder's views (tools/dataset samples.cpp) and the
// daemon's perception (daemon representation.hpp), so the patch a head was trained on and the
// patch it is given on the vehicle are placed, selected and cut the same way.
//
// A sample at time t describes the ground the vehicle occupies at t + Δ: the footprint
// (length x width) centred `centre_x_m` ahead of the rear-axle centre, along the vehicle's heading
// at t + Δ. It is cut from a past frame (taken at most `history_s` before t) in which at least
// `min_visible` of its pixels fall inside the image, through the calibration and the IMU attitude
// at that frame's time (ground_camera.hpp, patch.hpp).
//
// Poses here are planar (x, y, yaw of the rear-axle centre in any one world plane, metres and
// radians, yaw CCW +); only differences of two poses in the same plane are used.

#include "cahsor/bridge/camera/camera_config.hpp"
#include "cahsor/features/ground_camera.hpp"
#include "cahsor/features/patch.hpp"

namespace cahsor::features {

// The conventions the shipped weights were trained with (tools/dataset defaults, README
// "Dataset parameters"); the daemon's perception defaults to the same values.
namespace training {
inline constexpr double kHorizonS = 0.4;             // Δ: the footprint (and labels) at t + Δ
inline constexpr double kFootprintCentreXM = 0.275;  // footprint centre ahead of the rear axle
inline constexpr double kMinVisible = 0.9;           // fraction of the footprint inside the frame
inline constexpr double kViewHistoryS = 4.0;         // frames taken in [t - this, t]
inline constexpr double kMaxViewDistanceM = 4.0;     // camera to footprint centre
inline constexpr int kVisibleEstimateStep = 4;       // PatchMap::estimate_visible's pre-test
}  // namespace training

// The Hunter SE's Ackermann geometry (AgileX hunter_ros2 issue 30: wheelbase 0.55 m; track
// between the URDF's 0.49-0.50 m and the SE manual's 0.46 m).
inline constexpr double kHunterWheelbaseM = 0.55;
inline constexpr double kHunterTrackM = 0.48;

struct PlanarPose {
  double x = 0.0, y = 0.0, yaw = 0.0;
};

// Steady Ackermann yaw rate (rad/s, CCW +) of the rear-axle centre at speed v (m/s) with the
// inner front wheel at `steer` (rad, left +: the Hunter's 0x111/0x221 convention).
double ackermann_yaw_rate(double v, double steer, double wheelbase_m, double track_m);

// `p` advanced by dt seconds (negative: back) on the Ackermann arc of (v, steer): exact for a
// constant speed and steering angle.
PlanarPose ackermann_advance(const PlanarPose& p, double v, double steer, double dt,
                             double wheelbase_m, double track_m);

struct FootprintSpec {
  double centre_x_m = training::kFootprintCentreXM;
  double length_m = 1.0, width_m = 0.66;
};

// The footprint of a vehicle at pose `at` (the pose at t + Δ) in the level frame of a frame taken
// at pose `frame` (ground_camera.hpp: x along the heading at the frame's time).
Footprint footprint_in_frame(const PlanarPose& frame, const PlanarPose& at,
                             const FootprintSpec& spec);

// The footprint's centre within max_distance_m of the camera (horizontally): farther, a patch is
// cut from too few pixels to be trusted.
bool within_view_range(const Footprint& fp, const bridge::camera::CameraCalibration& calibration,
                       double max_distance_m);

// Whether a frame sees `fp` well enough to cut it, in two steps (a caller may do others between
// them, as the dataset builder orders its candidates): the coarse pre-test on a subsample of the
// pixels (cheap), then the full map, built into `map` (so cut() can follow); each passes when its
// visible fraction reaches min_visible.
bool estimate_visible_enough(const GroundCamera& camera, const Attitude& attitude,
                             const Footprint& fp, double min_visible);
bool build_visible_enough(const GroundCamera& camera, const Attitude& attitude, const Footprint& fp,
                          double min_visible, PatchMap& map);

}  // namespace cahsor::features
