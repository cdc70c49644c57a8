#include "cahsor/daemon/planner/course.hpp"

#include <cmath>
#include <stdexcept>

#include "cahsor/bridge/gps/local_frame.hpp"

namespace cahsor::daemon::planner {

Course::Course(const std::vector<Waypoint>& waypoints, double radius_m, bool loop)
    : src_(waypoints), enu_(waypoints.size()), radius_(radius_m), loop_(loop) {
  bool geodetic = false;
  for (std::size_t i = 0; i < src_.size(); ++i) {
    enu_[i] = {src_[i].x_m, src_[i].y_m};
    geodetic = geodetic || src_[i].geodetic;
  }
  ready_ = !geodetic;
  done_ = src_.empty();
}

void Course::resolve(double origin_lat_deg, double origin_lon_deg) {
  if (ready_) return;
  const bridge::gps::LocalEnuFrame frame({origin_lat_deg, origin_lon_deg, 0.0});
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
