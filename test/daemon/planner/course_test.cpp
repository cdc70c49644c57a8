// The waypoint course: switching within the radius, the end of the course, looping, geodetic
// waypoints once the ENU origin is known.
#include <catch2/catch.hpp>

#include <cahsor/course_request_t.hpp>

#include <cmath>
#include <string>

#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/planner/course.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace cahsor::daemon::planner;

namespace {
Waypoint enu(double x, double y) {
  Waypoint w;
  w.x_m = x;
  w.y_m = y;
  return w;
}
}  // namespace

TEST_CASE("Course switches to the next waypoint within the radius and ends on the last",
          "[planner]") {
  Course c({enu(10, 0), enu(10, 10), enu(0, 10)}, 1.0, false);
  REQUIRE(c.ready());
  CHECK(c.target() == 0);
  CHECK_FALSE(c.goal().final);
  c.update(8.5, 0.0);  // 1.5 m off: not yet
  CHECK(c.target() == 0);
  c.update(9.2, 0.3);
  CHECK(c.target() == 1);
  CHECK(c.goal().x_m == 10.0);
  CHECK(c.goal().y_m == 10.0);
  c.update(10.0, 9.5);
  CHECK(c.target() == 2);
  CHECK(c.goal().final);
  CHECK_FALSE(c.done());
  c.update(0.5, 10.0);
  CHECK(c.done());
  CHECK(c.target() == -1);
  c.update(10.0, 0.0);  // done stays done
  CHECK(c.done());
}

TEST_CASE("Course: waypoints reached together are passed in one update", "[planner]") {
  Course c({enu(1, 0), enu(1.5, 0), enu(8, 0)}, 1.0, false);
  c.update(1.2, 0.0);
  CHECK(c.target() == 2);
}

TEST_CASE("Course loops back to the first waypoint, never final", "[planner]") {
  Course c({enu(5, 0), enu(5, 5)}, 1.0, true);
  c.update(5, 0);
  c.update(5, 5);
  CHECK(c.target() == 0);
  CHECK(c.laps() == 1);
  CHECK_FALSE(c.goal().final);
  CHECK_FALSE(c.done());
  // All within the radius: one lap per update, no spin.
  Course tight({enu(0, 0), enu(0.1, 0)}, 1.0, true);
  tight.update(0, 0);
  CHECK(tight.laps() == 1);
}

TEST_CASE("Course: geodetic waypoints wait for the ENU origin", "[planner]") {
  const bridge::gps::LocalEnuFrame frame({30.0, -97.0, 0.0});
  const auto g = frame.to_geodetic({20.0, -5.0, 0.0});
  Waypoint w;
  w.geodetic = true;
  w.lat_deg = g.lat_deg;
  w.lon_deg = g.lon_deg;
  Course c({enu(3, 4), w}, 1.0, false);
  CHECK_FALSE(c.ready());
  c.update(3, 4);  // no switching before the course is ready
  CHECK(c.target() == 0);
  c.resolve(30.0, -97.0);
  REQUIRE(c.ready());
  CHECK(c.x(0) == 3.0);
  CHECK(c.x(1) == Approx(20.0).margin(1e-3));
  CHECK(c.y(1) == Approx(-5.0).margin(1e-3));
  c.resolve(31.0, -96.0);  // the origin does not move
  CHECK(c.x(1) == Approx(20.0).margin(1e-3));
}

TEST_CASE("Course without waypoints is done at once", "[planner]") {
  Course c({}, 1.0, false);
  CHECK(c.done());
  CHECK(c.target() == -1);
}

TEST_CASE("Course: a request replaces the course without allocating; bad ones change nothing",
          "[planner]") {
  Course c({enu(10, 0)}, 1.0, false);
  c.update(10, 0);
  REQUIRE(c.done());
  CourseRequest r;
  r.count = 2;
  r.waypoints[0] = enu(0, 5);
  r.waypoints[1] = enu(5, 5);
  r.loop = true;
  const std::uint64_t a0 = cahsor::daemon::thread_allocations();
  REQUIRE(c.assign(r.waypoints, r.count, r.loop));
  CHECK(cahsor::daemon::thread_allocations() == a0);
  CHECK_FALSE(c.done());
  CHECK(c.target() == 0);
  CHECK(c.size() == 2);
  CHECK(c.goal().y_m == 5.0);
  CHECK_FALSE(c.goal().final);  // a loop
  CHECK_FALSE(c.assign(r.waypoints, 0, false));
  CHECK_FALSE(c.assign(r.waypoints, CourseRequest::kMaxWaypoints + 1, false));
  CHECK(c.size() == 2);
  // Geodetic waypoints of a request after the origin is known: converted at once.
  c.resolve(30.0, -97.0);
  const bridge::gps::LocalEnuFrame frame({30.0, -97.0, 0.0});
  const auto g = frame.to_geodetic({-4.0, 7.0, 0.0});
  r.count = 1;
  r.waypoints[0] = Waypoint{true, 0, 0, g.lat_deg, g.lon_deg};
  REQUIRE(c.assign(r.waypoints, r.count, false));
  CHECK(c.ready());
  CHECK(c.x(0) == Approx(-4.0).margin(1e-3));
  CHECK(c.y(0) == Approx(7.0).margin(1e-3));
}

TEST_CASE("course_from_lcm: a course_request_t as a CourseRequest, or what is wrong with it",
          "[planner]") {
  cahsor::course_request_t m{};
  m.loop = true;
  cahsor::course_waypoint_t a{}, b{};
  a.x_m = 4.0;
  a.y_m = -2.0;
  b.geodetic = true;
  b.lat_deg = 30.0;
  b.lon_deg = -97.0;
  m.waypoints = {a, b};
  m.num_waypoints = 2;
  CourseRequest r;
  REQUIRE(course_from_lcm(m, MonoTime{std::chrono::seconds{3}}, r) == nullptr);
  CHECK(r.count == 2);
  CHECK(r.loop);
  CHECK(r.t == MonoTime{std::chrono::seconds{3}});
  CHECK(r.waypoints[0].x_m == 4.0);
  CHECK_FALSE(r.waypoints[0].geodetic);
  CHECK(r.waypoints[1].geodetic);
  CHECK(r.waypoints[1].lon_deg == -97.0);

  auto err = [&](cahsor::course_request_t x) {
    const char* e = course_from_lcm(x, MonoTime{}, r);
    return std::string(e ? e : "");
  };
  cahsor::course_request_t bad = m;
  bad.waypoints[0].x_m = std::nan("");
  CHECK(err(bad) == "an ENU position out of range");
  bad = m;
  bad.waypoints[1].lat_deg = 90.5;
  CHECK(err(bad) == "a latitude / longitude out of range");
  bad = m;
  bad.waypoints.clear();
  bad.num_waypoints = 0;
  CHECK(err(bad) == "no waypoints");
  bad.waypoints.assign(65, a);
  bad.num_waypoints = 65;
  CHECK(err(bad) == "more than 64 waypoints");
}
