#pragma once
// A local East-North-Up frame about an origin on the WGS-84 ellipsoid, and velocity in the
// vehicle frame. Conversion goes geodetic -> ECEF -> ENU (exact, no flat-earth approximation),
// so it is sub-millimetre consistent over any distance the vehicle drives.
// Conventions: ENU x east, y north, z up; ENU yaw measured from east, counter-clockwise;
// NED heading measured from north, clockwise; vehicle frame x forward, y left, z up (REP-103).

#include <array>
#include <optional>

#include "cahsor/bridge/gps/gnss_fix.hpp"

namespace cahsor::bridge::gps {

inline constexpr double kWgs84A = 6378137.0;
inline constexpr double kWgs84F = 1.0 / 298.257223563;

struct Geodetic {
  double lat_deg = 0, lon_deg = 0, height_m = 0;  // height above the ellipsoid
};

std::array<double, 3> geodetic_to_ecef(const Geodetic& g);
Geodetic ecef_to_geodetic(const std::array<double, 3>& ecef);

class LocalEnuFrame {
 public:
  explicit LocalEnuFrame(const Geodetic& origin);
  std::array<double, 3> to_enu(const Geodetic& g) const;
  Geodetic to_geodetic(const std::array<double, 3>& enu) const;
  const Geodetic& origin() const { return origin_; }

 private:
  Geodetic origin_;
  std::array<double, 3> origin_ecef_{};
  std::array<double, 9> r_enu_ecef_{};  // row-major rotation ECEF -> ENU
};

// Heading/yaw conversions (radians). Result of yaw_from_heading is wrapped to (-pi, pi].
double yaw_enu_from_heading_ned(double heading_ned_rad);
double heading_ned_from_yaw_enu(double yaw_enu_rad);
double wrap_pi(double a);

// NED velocity -> ENU velocity.
inline std::array<double, 3> enu_from_ned(const std::array<double, 3>& ned) {
  return {ned[1], ned[0], -ned[2]};
}
// World ENU velocity -> vehicle frame (forward, left, up) for a vehicle with ENU yaw (pitch and
// roll ignored: planar). forward = cos(yaw) vE + sin(yaw) vN, left = -sin(yaw) vE + cos(yaw) vN.
std::array<double, 3> vehicle_velocity(const std::array<double, 3>& vel_enu, double yaw_enu_rad);

// The origin policy: a configured origin, or the first fix that has a valid position.
struct LocalFrameConfig {
  std::optional<Geodetic> origin;  // unset: the first valid fix becomes the origin
  // Which fixes may become the origin when none is configured.
  FixStatus min_origin_status = FixStatus::kAutonomous;
};

struct LocalFix {
  std::array<double, 3> enu_m{};  // position in the local frame
  std::array<double, 3> vel_enu_mps{};
  bool velocity_valid = false;
};

class LocalFrameTracker {
 public:
  explicit LocalFrameTracker(LocalFrameConfig config = {});
  // False (and out untouched) when the fix has no valid position or there is no origin yet and
  // this fix may not become one.
  bool convert(const GnssFix& fix, LocalFix& out);
  bool has_origin() const { return frame_.has_value(); }
  const std::optional<LocalEnuFrame>& frame() const { return frame_; }

 private:
  LocalFrameConfig config_;
  std::optional<LocalEnuFrame> frame_;
};

}  // namespace cahsor::bridge::gps
