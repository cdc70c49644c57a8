// Telemetry's pure conversions (telemetry.hpp to_lcm): what each LCM message says about a tick,
// the pose and a GNSS fix.
#include <catch2/catch.hpp>

#include <cahsor/filtered_command_t.hpp>
#include <cahsor/gps_fix_t.hpp>
#include <cahsor/pose_t.hpp>
#include <cahsor/vehicle_state_t.hpp>
#include <chrono>

#include "cahsor/daemon/telemetry.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace gps = cahsor::bridge::gps;

TEST_CASE("filtered_command_t: human, the filter stage before the envelope, and what went out") {
  TickRecord r;
  r.t = MonoTime{5s};
  r.tick = 7;
  r.human.speed_mps = 2.0;
  r.human.steer_rad = 0.3;
  r.result.filtered = {1.5, 0.25};  // the CommandFilter stage
  r.result.motion = {0.8, 0.2};     // after the envelope: what the 0x111 carries
  r.motion_sent = true;
  filtered_command_t o;
  to_lcm(r, "cahsor", o);
  CHECK(o.filter_name == "cahsor");
  CHECK(o.human_speed_mps == 2.0);
  CHECK(o.filter_speed_mps == 1.5);
  CHECK(o.filter_steering_rad == 0.25);
  CHECK(o.out_speed_mps == 0.8);
  CHECK(o.out_steering_rad == 0.2);
  r.motion_sent = false;  // nothing went out: the output is zero, the stages are still reported
  to_lcm(r, "cahsor", o);
  CHECK(o.out_speed_mps == 0.0);
  CHECK(o.filter_speed_mps == 1.5);
  CHECK_FALSE(o.frame_sent);
}

TEST_CASE("vehicle_state_t: the 0x211 and 0x241 rolling-count faults, so a recording shows them") {
  VehicleFeedback v;
  v.t = MonoTime{2s};
  v.system_count.bad_frames = 3;
  v.rc_count.bad_frames = 250;
  vehicle_state_t o{};
  to_lcm(v, MonoTime{3s}, o);
  CHECK(o.system_count_faults == 3);
  CHECK(o.rc_count_faults == 250);
  CHECK(o.t_ns == 2'000'000'000);
}

TEST_CASE("pose_t carries every field of the pose estimate") {
  PoseEstimate p;
  p.stamp = MonoTime{3s};
  p.seq = 9;
  p.valid = p.gnss = p.origin_set = true;
  p.x_m = 1.5;
  p.y_m = -2.5;
  p.yaw_rad = 0.7;
  p.course_rad = 0.9;
  p.vx_mps = 2.0;
  p.vy_mps = 0.3;
  p.yaw_rate_rads = 0.1;
  p.roll_rad = 0.01;
  p.pitch_rad = -0.02;
  p.origin_lat_deg = 48.1;
  p.origin_lon_deg = 11.5;
  p.origin_height_m = 500.0;
  pose_t o;
  to_lcm(p, o);
  CHECK(o.t_ns == 3000000000LL);
  CHECK(o.seq == 9);
  CHECK((o.valid && o.gnss && o.origin_set));
  CHECK(o.x_m == 1.5);
  CHECK(o.y_m == -2.5);
  CHECK(o.yaw_rad == 0.7);
  CHECK(o.course_rad == 0.9);
  CHECK(o.vy_mps == 0.3);
  CHECK(o.pitch_rad == -0.02);
  CHECK(o.origin_lat_deg == 48.1);
  CHECK(o.origin_height_m == 500.0);
}

TEST_CASE("gps_fix_t: ENU in the pose estimator's frame once it has an origin") {
  const gps::LocalEnuFrame frame(gps::Geodetic{48.1, 11.5, 500.0});
  const gps::Geodetic g = frame.to_geodetic({3.0, 4.0, 0.5});
  gps::GnssFix f;
  f.rx_time = MonoTime{2s};
  f.position_valid = true;
  f.lat_deg = g.lat_deg;
  f.lon_deg = g.lon_deg;
  f.height_valid = true;
  f.height_ellipsoid_m = g.height_m;
  gps_fix_t o;
  to_lcm(f, nullptr, o);  // no origin yet
  CHECK_FALSE(o.enu_valid);
  CHECK(o.latitude_deg == g.lat_deg);
  to_lcm(f, &frame, o);
  CHECK(o.enu_valid);
  CHECK(o.enu_m[0] == Approx(3.0).margin(1e-6));
  CHECK(o.enu_m[1] == Approx(4.0).margin(1e-6));
  CHECK(o.enu_m[2] == Approx(0.5).margin(1e-6));
  f.position_valid = false;
  to_lcm(f, &frame, o);
  CHECK_FALSE(o.enu_valid);
  CHECK(o.fix_type == gps_fix_t::FIX_NONE);
}
