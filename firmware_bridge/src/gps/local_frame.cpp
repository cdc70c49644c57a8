#include "cahsor/bridge/gps/local_frame.hpp"

#include <cmath>
#include <numbers>

namespace cahsor::bridge::gps {

namespace {
constexpr double kE2 = kWgs84F * (2.0 - kWgs84F);  // first eccentricity squared
}  // namespace

std::array<double, 3> geodetic_to_ecef(const Geodetic& g) {
  const double lat = g.lat_deg * kDegToRad, lon = g.lon_deg * kDegToRad;
  const double s = std::sin(lat), c = std::cos(lat);
  const double n = kWgs84A / std::sqrt(1.0 - kE2 * s * s);
  return {(n + g.height_m) * c * std::cos(lon), (n + g.height_m) * c * std::sin(lon),
          (n * (1.0 - kE2) + g.height_m) * s};
}

Geodetic ecef_to_geodetic(const std::array<double, 3>& e) {
  // Bowring's start plus Newton iterations on latitude: converges to < 1e-12 rad in 3-4 steps
  // for any point near the surface.
  const double x = e[0], y = e[1], z = e[2];
  const double p = std::hypot(x, y);
  const double lon = std::atan2(y, x);
  double lat = std::atan2(z, p * (1.0 - kE2));
  double h = 0;
  for (int i = 0; i < 8; ++i) {
    const double s = std::sin(lat);
    const double n = kWgs84A / std::sqrt(1.0 - kE2 * s * s);
    const double c = std::cos(lat);
    h = std::abs(c) > 1e-12 ? p / c - n : std::abs(z) - n * (1.0 - kE2);
    const double next = std::atan2(z, p * (1.0 - kE2 * n / (n + h)));
    if (std::abs(next - lat) < 1e-15) {
      lat = next;
      break;
    }
    lat = next;
  }
  return {lat / kDegToRad, lon / kDegToRad, h};
}

LocalEnuFrame::LocalEnuFrame(const Geodetic& origin) : origin_(origin) {
  origin_ecef_ = geodetic_to_ecef(origin);
  const double lat = origin.lat_deg * kDegToRad, lon = origin.lon_deg * kDegToRad;
  const double sl = std::sin(lat), cl = std::cos(lat), so = std::sin(lon), co = std::cos(lon);
  r_enu_ecef_ = {-so, co, 0.0, -sl * co, -sl * so, cl, cl * co, cl * so, sl};
}

std::array<double, 3> LocalEnuFrame::to_enu(const Geodetic& g) const {
  const auto p = geodetic_to_ecef(g);
  const double d[3] = {p[0] - origin_ecef_[0], p[1] - origin_ecef_[1], p[2] - origin_ecef_[2]};
  std::array<double, 3> out{};
  for (int r = 0; r < 3; ++r) {
    out[r] =
        r_enu_ecef_[3 * r] * d[0] + r_enu_ecef_[3 * r + 1] * d[1] + r_enu_ecef_[3 * r + 2] * d[2];
  }
  return out;
}

Geodetic LocalEnuFrame::to_geodetic(const std::array<double, 3>& enu) const {
  std::array<double, 3> p = origin_ecef_;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) {
      p[c] += r_enu_ecef_[3 * r + c] * enu[r];  // transpose
    }
  }
  return ecef_to_geodetic(p);
}

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);  // [-pi, pi]
  return a <= -std::numbers::pi ? a + 2.0 * std::numbers::pi : a;
}

double yaw_enu_from_heading_ned(double h) {
  return wrap_pi(std::numbers::pi / 2.0 - h);
}

double heading_ned_from_yaw_enu(double yaw) {
  double h = std::fmod(std::numbers::pi / 2.0 - yaw, 2.0 * std::numbers::pi);
  return h < 0 ? h + 2.0 * std::numbers::pi : h;
}

std::array<double, 3> vehicle_velocity(const std::array<double, 3>& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v[0] + s * v[1], -s * v[0] + c * v[1], v[2]};
}

LocalFrameTracker::LocalFrameTracker(LocalFrameConfig config) : config_(config) {
  if (config_.origin) frame_.emplace(*config_.origin);
}

bool LocalFrameTracker::convert(const GnssFix& fix, LocalFix& out) {
  if (!fix.position_valid) return false;
  const double h = fix.height_valid ? fix.height_ellipsoid_m : 0.0;
  if (!frame_) {
    if (static_cast<int>(fix.status) < static_cast<int>(config_.min_origin_status) ||
        fix.status == FixStatus::kDeadReckoning || fix.status == FixStatus::kTimeOnly) {
      return false;
    }
    frame_.emplace(Geodetic{fix.lat_deg, fix.lon_deg, h});
  }
  out.enu_m = frame_->to_enu(Geodetic{fix.lat_deg, fix.lon_deg, h});
  out.velocity_valid = fix.velocity_valid;
  out.vel_enu_mps = enu_from_ned(fix.vel_ned_mps);
  return true;
}

}  // namespace cahsor::bridge::gps
