#pragma once
// One training sample per sample time t (DatasetConfig::sample_rate_hz, on the 0x111 ticks when
// the log has them), everything in it from the recorded sensors (tools/dataset/README.md has the
// arrays, units and frames):
//   views     the ground footprint the vehicle occupies at t + Δ (pose track), cut from up to
//             max_views different past frames taken in [t - history, t] in which at least
//             min_visible of it is in view, each through the camera calibration and the IMU
//             attitude at that frame's time (features::PatchMap, the daemon's patch code);
//   imu       the last imu_window accelerometer and gyroscope samples up to t (vehicle frame);
//   velocity  (forward, left) ground velocity of the rear-axle centre at t;
//   command   the 0x111 command of the tick at t and the three sent before it (FORMAT.md 3.6);
//   labels    at t + Δ: sliding (lateral ground velocity), roll (|angular acceleration about
//             x|), bumpiness (|jerk along z|), each over label_window_s (features/labels.hpp);
//   flags     what makes a sample unfit for some uses (rolled over, wheels off the ground, held
//             out, ...): every sample is kept and flagged, none is dropped.

#include <array>
#include <cstdint>
#include <list>
#include <map>
#include <vector>

#include <opencv2/core.hpp>

#include "cahsor/dataset/config.hpp"
#include "cahsor/dataset/pose_track.hpp"
#include "cahsor/dataset/recording.hpp"
#include "cahsor/features/ground_camera.hpp"

namespace cahsor::dataset {

namespace flag {
inline constexpr std::uint32_t kRollover = 1u << 0;       // rolled over within [t - 2 s, t + Δ]
inline constexpr std::uint32_t kAirborne = 1u << 1;       // wheels off the ground in [t, t + Δ]
inline constexpr std::uint32_t kHeldOut = 1u << 2;        // footprint at t + Δ on held-out ground
inline constexpr std::uint32_t kFewViews = 1u << 3;       // fewer than min_views views
inline constexpr std::uint32_t kNoCommand = 1u << 4;      // no 0x111 of the tick at t
inline constexpr std::uint32_t kNotCanMode = 1u << 5;     // the vehicle was not in CAN command mode
inline constexpr std::uint32_t kPoseInvalid = 1u << 6;    // no pose at t or t + Δ
inline constexpr std::uint32_t kImuGap = 1u << 7;         // IMU window with a gap or too short
inline constexpr std::uint32_t kDiscontinuity = 1u << 8;  // the vehicle was carried in the window
inline constexpr int kCount = 9;
const char* name(int bit);  // "rollover", "airborne", ...
}  // namespace flag

struct Sample {
  double t = 0;
  std::int64_t index = 0;  // sample number within its log
  int views = 0;
  std::vector<std::uint8_t> patches;   // [max_views][3][64][64], unused views 0
  std::vector<float> view_visible;     // [max_views]
  std::vector<float> view_age_s;       // [max_views]: t - the frame's time
  std::vector<std::int64_t> view_seq;  // [max_views]: the frame's image_t.seq, -1 unused
  std::vector<float> accel, gyro;      // [imu_window][3]
  std::array<float, 2> velocity{};
  std::array<float, 8> command{};
  std::array<float, 3> labels{};
  std::uint32_t flags = 0;
  std::array<double, 5> pose_t{}, pose_label{};  // x, y, yaw, roll, pitch at t and t + Δ
};

struct SampleStats {
  std::uint64_t frames_decoded = 0, frame_errors = 0;
  std::array<std::uint64_t, flag::kCount> flag_counts{};
  std::vector<std::uint64_t> view_histogram;  // samples with 0..max_views views
};

class SampleBuilder {
 public:
  SampleBuilder(const Recording& rec, const PoseTrack& pose, const LogParser& log,
                const DatasetConfig& cfg);
  const std::vector<double>& times() const { return times_; }
  // Builds sample i (deterministic: a function of the log and the configuration).
  void build(std::size_t i, Sample& out);
  const SampleStats& stats() const { return stats_; }

 private:
  struct Interval {
    double t0, t1;
  };
  void make_times();
  void make_events();
  bool overlaps(const std::vector<Interval>& v, double t0, double t1) const;
  void imu_window(double t, Sample& out);
  void commands(double t, Sample& out);
  void labels(double tau, Sample& out);
  void views(double t, double tau, Sample& out);
  bool held_out(double x, double y) const;
  const cv::Mat* frame(std::size_t i);

  const Recording& rec_;
  const PoseTrack& pose_;
  const LogParser& log_;
  const DatasetConfig& cfg_;
  features::GroundCamera camera_;
  std::vector<double> times_;
  std::vector<double> imu_t_, gyro_x_, accel_z_;
  std::vector<Interval> rolled_, lifted_;
  std::vector<std::vector<std::array<double, 2>>> regions_enu_;
  // Decoded frames, newest last (consecutive samples share most of their frames).
  std::map<std::size_t, cv::Mat> cache_;
  std::list<std::size_t> cache_order_;
  SampleStats stats_;
};

}  // namespace cahsor::dataset
