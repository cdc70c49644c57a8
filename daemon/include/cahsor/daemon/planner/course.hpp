#pragma once
// The waypoint course of autonomous mode: waypoints in the local ENU plane (geodetic ones are
// converted once the pose estimate has its ENU origin), the current target, switching to the
// next within waypoint_radius_m, and the end of the course (or back to the first, loop = true).
// An operator's request replaces the course (CourseRequest, the course_request mailbox).
// Pure; allocates only in the constructor (capacity for the configured waypoints or
// CourseRequest::kMaxWaypoints, whichever is more).

#include <array>
#include <cstdint>
#include <vector>

#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/planner/course_request.hpp"
#include "cahsor/daemon/planner/mppi.hpp"

namespace cahsor::daemon::planner {

class Course {
 public:
  Course(const std::vector<Waypoint>& waypoints, double radius_m, bool loop);

  // Replaces the course (no allocation up to the capacity; false, course unchanged, beyond it or
  // for an empty one). Geodetic waypoints are converted with the origin resolve() was given.
  bool assign(const Waypoint* waypoints, int n, bool loop);

  // Geodetic waypoints need the ENU origin: false until resolve() got one.
  bool ready() const { return ready_; }
  bool has_origin() const { return have_origin_; }
  // Converts geodetic waypoints about this origin (the first call wins; later calls are
  // ignored: the pose estimator's origin does not move).
  void resolve(double origin_lat_deg, double origin_lon_deg);

  // Advances past every waypoint within the radius of (x, y); returns the target after that.
  void update(double x_m, double y_m);
  bool done() const { return done_; }
  int target() const { return done_ ? -1 : index_; }
  int size() const { return static_cast<int>(enu_.size()); }
  std::uint64_t laps() const { return laps_; }
  // The target as MPPI takes it (final: the course stops there).
  Goal goal() const;
  double x(int i) const { return enu_[static_cast<std::size_t>(i)][0]; }
  double y(int i) const { return enu_[static_cast<std::size_t>(i)][1]; }

 private:
  void convert();

  std::vector<Waypoint> src_;
  std::vector<std::array<double, 2>> enu_;
  double radius_;
  bool loop_;
  bool have_origin_ = false;
  double origin_lat_ = 0.0, origin_lon_ = 0.0;
  bool ready_ = false;
  bool done_ = false;
  int index_ = 0;
  std::uint64_t laps_ = 0;
};

}  // namespace cahsor::daemon::planner
