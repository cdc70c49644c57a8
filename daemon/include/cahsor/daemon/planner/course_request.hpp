#pragma once
// A new waypoint course asked for at run time: the payload of Channels::course_request (writer:
// the LCM course receiver; reader: the planner, which replaces its course with it). Trivially
// copyable, fixed capacity.

#include <cmath>
#include <cstddef>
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

// A decoded course_request_t (daemon/lcmtypes) as a CourseRequest: nullptr when it is usable,
// else what is wrong (out is then unspecified). The same ranges as the `waypoints` key.
// A template over the LCM type, so this header needs no generated code.
template <class Msg>
const char* course_from_lcm(const Msg& m, MonoTime t, CourseRequest& out) {
  if (m.num_waypoints < 1) return "no waypoints";
  if (m.num_waypoints > CourseRequest::kMaxWaypoints) return "more than 64 waypoints";
  if (static_cast<std::size_t>(m.num_waypoints) != m.waypoints.size()) return "malformed";
  out.t = t;
  out.count = m.num_waypoints;
  out.loop = m.loop != 0;
  auto in = [](double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; };
  for (std::int32_t i = 0; i < m.num_waypoints; ++i) {
    const auto& w = m.waypoints[static_cast<std::size_t>(i)];
    Waypoint& o = out.waypoints[i];
    o = Waypoint{};
    o.geodetic = w.geodetic != 0;
    if (o.geodetic) {
      if (!in(w.lat_deg, -90.0, 90.0) || !in(w.lon_deg, -180.0, 180.0))
        return "a latitude / longitude out of range";
      o.lat_deg = w.lat_deg;
      o.lon_deg = w.lon_deg;
    } else {
      if (!in(w.x_m, -1e6, 1e6) || !in(w.y_m, -1e6, 1e6)) return "an ENU position out of range";
      o.x_m = w.x_m;
      o.y_m = w.y_m;
    }
  }
  return nullptr;
}

}  // namespace cahsor::daemon::planner
