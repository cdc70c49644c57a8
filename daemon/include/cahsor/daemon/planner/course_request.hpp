#pragma once
// A new waypoint course asked for at run time: the payload of Channels::course_request (writer:
// the LCM course receiver; reader: the planner, which replaces its course with it). Trivially
// copyable, fixed capacity.

#include <cstdint>
#include <type_traits>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/config.hpp"

namespace cahsor::daemon::planner {

// A new course asked for at run time (a Mailbox payload: trivially copyable, fixed capacity).
struct CourseRequest {
  static constexpr int kMaxWaypoints = 64;
  MonoTime t{};            // reception
  std::int32_t count = 0;  // waypoints[0, count) in order
  bool loop = false;
  Waypoint waypoints[kMaxWaypoints] = {};
};
static_assert(std::is_trivially_copyable_v<CourseRequest>);

}  // namespace cahsor::daemon::planner
