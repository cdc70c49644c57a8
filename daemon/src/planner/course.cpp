#include "cahsor/daemon/planner/course.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "cahsor/bridge/gps/local_frame.hpp"

namespace cahsor::daemon::planner {

Course::Course(const std::vector<Waypoint>& waypoints, double radius_m, bool loop)
    : radius_(radius_m), loop_(loop) {
  const std::size_t cap =
      std::max(waypoints.size(), static_cast<std::size_t>(CourseRequest::kMaxWaypoints));
  src_.reserve(cap);
  enu_.reserve(cap);
  if (waypoints.empty()) {
    done_ = true;
    ready_ = true;
  } else {
    assign(waypoints.data(), static_cast<int>(waypoints.size()), loop);
  }
}

bool Course::assign(const Waypoint* waypoints, int n, bool loop) {
  if (n < 1 || static_cast<std::size_t>(n) > src_.capacity()) return false;
  src_.assign(waypoints, waypoints + n);
  enu_.resize(static_cast<std::size_t>(n));
  bool geodetic = false;
  for (std::size_t i = 0; i < src_.size(); ++i) {
    enu_[i] = {src_[i].x_m, src_[i].y_m};
    geodetic = geodetic || src_[i].geodetic;
  }
  loop_ = loop;
  index_ = 0;
  laps_ = 0;
  done_ = false;
  ready_ = !geodetic;
  if (geodetic && have_origin_) convert();
  return true;
}

void Course::resolve(double origin_lat_deg, double origin_lon_deg) {
  if (have_origin_) return;
  have_origin_ = true;
  origin_lat_ = origin_lat_deg;
  origin_lon_ = origin_lon_deg;
  if (!ready_) convert();
}

void Course::convert() {
  const bridge::gps::LocalEnuFrame frame({origin_lat_, origin_lon_, 0.0});
  for (std::size_t i = 0; i < src_.size(); ++i) {
    if (!src_[i].geodetic) continue;
    // On the origin's ellipsoid height: the plane position of a waypoint, not its altitude.
    const auto e = frame.to_enu({src_[i].lat_deg, src_[i].lon_deg, 0.0});
    enu_[i] = {e[0], e[1]};
  }
  ready_ = true;
}

void Course::update(double x_m, double y_m) {
  if (!ready_ || done_) return;
  // At most one lap per call: a course of waypoints all within the radius must not spin.
  for (int n = 0; n < size(); ++n) {
    const auto& w = enu_[static_cast<std::size_t>(index_)];
    if (std::hypot(x_m - w[0], y_m - w[1]) > radius_) return;
    if (index_ + 1 < size()) {
      ++index_;
    } else if (loop_) {
      index_ = 0;
      ++laps_;
    } else {
      done_ = true;
      return;
    }
  }
}

Goal Course::goal() const {
  if (done_ || !ready_) return {};
  const auto& w = enu_[static_cast<std::size_t>(index_)];
  return Goal{w[0], w[1], !loop_ && index_ + 1 == size()};
}

}  // namespace cahsor::daemon::planner
