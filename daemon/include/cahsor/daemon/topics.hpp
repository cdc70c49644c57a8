#pragma once
// The latest-value topics the learned parts of the daemon share (issue 14): the IMU window that
// the inertial encoder reads, the pose estimate, the terrain representation the shared-control
// filter and the planner consume, and the planner's command. Each is a Mailbox payload in
// Channels (channels.hpp) with exactly one writer, named there. All trivially copyable; every
// stamp is CLOCK_MONOTONIC on this host, MonoTime{} = never.

#include <cstdint>
#include <type_traits>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/models/metadata.hpp"
#include "cahsor/models/networks.hpp"

namespace cahsor::daemon {

// The last models::kImuWindow IMU samples (2 s at 200 Hz), oldest first, vehicle frame, as the
// inertial encoder takes them (models::Model::inertia: accel, gyro [400][3]) and as the dataset
// builder writes its windows (tools/dataset: samples with both accelerometer and gyroscope, after
// the IMU mounting). Each sample keeps its reception time and attitude, so perception finds the
// attitude at a camera frame's time (imu_window.hpp: attitude_at). Written by ImuWindowWriter.
struct ImuWindow {
  MonoTime stamp{};        // reception of the newest sample
  std::uint64_t seq = 0;   // the newest sample's ImuSample::seq
  std::int32_t count = 0;  // valid samples; the window is usable when count == models::kImuWindow
  float accel_mps2[models::kImuWindow][3] = {};
  float gyro_rads[models::kImuWindow][3] = {};
  // Attitude of the newest sample that carried one (WitMotion 0x53 / 0x59).
  float roll_rad = 0.0f, pitch_rad = 0.0f;
  MonoTime t[models::kImuWindow] = {};  // reception of each sample
  // roll, pitch of each sample (rad, vehicle frame; double as the parser gives them and the
  // dataset builder keeps them); NaN for a sample without attitude.
  double attitude_rad[models::kImuWindow][2] = {};
  std::uint64_t resets = 0;  // times the window restarted (gap, device reopened)
};

// The vehicle's pose in the local ENU plane (origin: the first valid GNSS fix, or the start
// position without one), from GNSS, IMU and wheel odometry. Vehicle heading and heading of
// motion are kept apart (they differ while sliding).
struct PoseEstimate {
  MonoTime stamp{};
  std::uint64_t seq = 0;
  bool valid = false;
  bool gnss = false;                       // position anchored to GNSS (false: dead reckoning only)
  double x_m = 0.0, y_m = 0.0;             // east, north of the origin
  double yaw_rad = 0.0;                    // vehicle heading, ENU (0 = east, CCW +)
  double course_rad = 0.0;                 // heading of motion over ground
  double vx_mps = 0.0, vy_mps = 0.0;       // body-frame velocity (forward, left)
  double yaw_rate_rads = 0.0;              // body z, CCW +
  double roll_rad = 0.0, pitch_rad = 0.0;  // IMU attitude
  bool origin_set = false;                 // a GNSS fix has set the ENU origin
  double origin_lat_deg = 0.0, origin_lon_deg = 0.0;  // ENU origin (origin_set)
  double origin_height_m = 0.0;                       // ellipsoidal height of the origin
};

// The terrain representation in force: ψVS (vision + speed) and ψI (inertial), each with the
// time of the data it came from and its novelty score (models::QueryEngine::novelty). psi holds
// [ψVS ‖ ψI] contiguously, so the VSI heads read psi, the VS heads psi, the I heads psi + kRep.
// A part not (yet) computed has its stamp {} and its novelty 0; a part that could not be renewed
// keeps its last value and stamp (the reader judges staleness by the stamps).
struct RepresentationTopic {
  MonoTime vs_stamp{};  // capture of the camera frame ψVS was computed from ({} = none yet)
  MonoTime i_stamp{};   // newest IMU sample of the window ψI was computed from ({} = none yet)
  std::uint64_t seq = 0;
  float psi[2 * models::kRep] = {};
  float novelty_vs = 0.0f, novelty_i = 0.0f, novelty_vsi = 0.0f;
  float patch_visible = 0.0f;  // fraction of the footprint inside the frame ψVS was cut from
  // That frame was cut at the body level (roll = pitch = 0): the IMU had been lost when it was
  // captured (representation.hpp).
  bool vs_attitude_level = false;
  float speed_vx = 0.0f, speed_vy = 0.0f;  // the speed-encoder input ψVS was computed with
  MonoTime vs_t{};  // t of ψVS: it describes the footprint at the predicted pose at t + Δ
  float predict_ahead_s = 0.0f;  // that Δ (perception.predict_ahead_s)
};

// The planner's (MPPI) command for autonomous mode.
struct PlanCommand {
  MonoTime stamp{};       // when the cycle that produced it finished
  MonoTime pose_stamp{};  // the pose it planned from
  std::uint64_t seq = 0;
  double speed_mps = 0.0;      // + forward
  double steer_rad = 0.0;      // inner-wheel angle, + left (the 0x111 convention)
  std::int32_t waypoint = -1;  // target waypoint index (-1: none)
  bool course_done = false;
  float cost = 0.0f;
  std::int32_t feasible_samples = 0;
  bool creep = false;  // none feasible at the sampled speeds: a creep pass ran (mppi.hpp)
  // How the cycle came about (telemetry plan_t; writer: the planner, issue14-planner).
  std::int32_t samples = 0;
  std::int32_t queries = 0;        // rollout steps the learned heads scored
  std::int32_t unknown_steps = 0;  // rollout steps on ground the cache had not encoded, or novel
  std::int32_t novel_steps = 0;    // ... of them on ground novel to the model
  std::int32_t infeasible_sliding = 0, infeasible_roll = 0, infeasible_bumpiness = 0;  // queries
  std::int32_t new_cells = 0;  // cells encoded this cycle (the newest frame's new ground)
  std::int32_t cycle_us = 0;
};

static_assert(std::is_trivially_copyable_v<ImuWindow>);
static_assert(std::is_trivially_copyable_v<PoseEstimate>);
static_assert(std::is_trivially_copyable_v<RepresentationTopic>);
static_assert(std::is_trivially_copyable_v<PlanCommand>);

}  // namespace cahsor::daemon
