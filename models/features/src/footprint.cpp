#include "cahsor/features/footprint.hpp"

#include <cmath>

namespace cahsor::features {

double ackermann_yaw_rate(double v, double steer, double wheelbase_m, double track_m) {
  // Inner wheel at |steer|: turning radius of the rear-axle centre L / tan|δ| + track / 2.
  const double t = std::tan(std::abs(steer));
  const double r = v * t / (wheelbase_m + t * track_m / 2);
  return steer >= 0 ? r : -r;
}

PlanarPose ackermann_advance(const PlanarPose& p, double v, double steer, double dt,
                             double wheelbase_m, double track_m) {
  const double w = ackermann_yaw_rate(v, steer, wheelbase_m, track_m);
  const double dyaw = w * dt;
  PlanarPose out;
  out.yaw = p.yaw + dyaw;
  if (std::abs(dyaw) < 1e-9) {
    // Straight (to rounding): the arc's chord along the mean heading.
    out.x = p.x + v * dt * std::cos(p.yaw + dyaw / 2);
    out.y = p.y + v * dt * std::sin(p.yaw + dyaw / 2);
  } else {
    const double r = v / w;
    out.x = p.x + r * (std::sin(out.yaw) - std::sin(p.yaw));
    out.y = p.y - r * (std::cos(out.yaw) - std::cos(p.yaw));
  }
  return out;
}

Footprint footprint_in_frame(const PlanarPose& frame, const PlanarPose& at,
                             const FootprintSpec& spec) {
  // The footprint's centre in the world, then in the frame's level axes.
  const double cx = at.x + std::cos(at.yaw) * spec.centre_x_m;
  const double cy = at.y + std::sin(at.yaw) * spec.centre_x_m;
  const double c = std::cos(frame.yaw), s = std::sin(frame.yaw);
  Footprint fp;
  fp.x_m = c * (cx - frame.x) + s * (cy - frame.y);
  fp.y_m = -s * (cx - frame.x) + c * (cy - frame.y);
  fp.yaw_rad = at.yaw - frame.yaw;
  fp.length_m = spec.length_m;
  fp.width_m = spec.width_m;
  return fp;
}

bool within_view_range(const Footprint& fp, const bridge::camera::CameraCalibration& calibration,
                       double max_distance_m) {
  const auto& t = calibration.extrinsics.t_vc_m;
  return std::hypot(fp.x_m - t[0], fp.y_m - t[1]) <= max_distance_m;
}

bool estimate_visible_enough(const GroundCamera& camera, const Attitude& attitude,
                             const Footprint& fp, double min_visible) {
  return static_cast<double>(PatchMap::estimate_visible(
             camera, attitude, fp, training::kVisibleEstimateStep)) >= min_visible;
}

bool build_visible_enough(const GroundCamera& camera, const Attitude& attitude, const Footprint& fp,
                          double min_visible, PatchMap& map) {
  return static_cast<double>(map.build(camera, attitude, fp)) >= min_visible;
}

}  // namespace cahsor::features
