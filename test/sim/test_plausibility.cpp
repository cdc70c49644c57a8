// Physical plausibility of hunter-sim on short scripted runs over the test strip
// (config/sim/course_test.yaml: 16 m cells of pavement, grass, rocks, gravel). Where a test
// needs a property (dry pavement), it picks its start from the terrain's ground truth. Each run is
// deterministic for its seed; the assertions compare physical quantities, never wall time.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <vector>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/sim/drivers.hpp"
#include "cahsor/sim/simulation.hpp"

using namespace cahsor::sim;
namespace hunter = cahsor::bridge::hunter;

namespace {

SimConfig test_config(double x, double y, std::uint64_t seed = 7) {
  SimConfig c = load_default_config(seed, default_config_dir() + "/course_test.yaml");
  c.course.start = {x, y, 0.0};
  return c;
}

struct RunStats {
  // sliding: while upright (|roll| < 0.5 rad): the lateral velocity of a vehicle tumbling over
  // is its rotation, not a slide.
  double sliding = 0, roll = 0, bump = 0, max_abs_roll = 0;
  int min_wheels = 4;
  std::vector<double> xs, ys, yaws;
};

// Drives the maneuver through the firmware's command path; averages metrics over [t0, t1).
RunStats run(double x, double y, const std::string& spec, double t0, double t1,
             std::uint64_t seed = 7) {
  Simulation sim(test_config(x, y, seed));
  ManeuverDriver d(ManeuverDriver::parse(spec));
  sim.ecu().enable_can_mode(0);
  RunStats r;
  int n = 0, upright = 0;
  while (!d.done(sim.t())) {
    const DriveCommand c = d.command(sim.world().state(), sim.t());
    sim.ecu().command(c.speed, c.steer, sim.t());
    sim.tick();
    const auto& s = sim.world().state();
    r.xs.push_back(s.pos.x);
    r.ys.push_back(s.pos.y);
    r.yaws.push_back(s.yaw);
    if (sim.t() >= t0 && sim.t() < t1) {
      if (std::abs(s.roll) < 0.5) {
        r.sliding += sim.metrics().sliding;
        ++upright;
      }
      r.roll += sim.metrics().roll;
      r.bump += sim.metrics().bumpiness;
      r.max_abs_roll = std::max(r.max_abs_roll, std::abs(s.roll));
      r.min_wheels = std::min(r.min_wheels, s.wheels_on_ground);
      ++n;
    }
  }
  r.sliding /= std::max(1, upright);
  r.roll /= n;
  r.bump /= n;
  return r;
}

constexpr const char* kFullLock = "2.0:4.8:0,1.5:4.8:0.4";
constexpr const char* kSlowTurn = "2.0:1.0:0,1.5:1.0:0.4";

// A start on the pavement cell of the test strip whose full-lock turn region (the circle the turn
// drives: 5..9.5 m ahead, 0.5 m right .. 4.5 m left) is dry, friction above `mu` everywhere:
// friction varies over the pavement (wet and dusty patches), and rolling over needs grip. The
// first seed from 7 on whose strip has such a place.
struct Start {
  double x, y;
  std::uint64_t seed;
};
Start dry_pavement_start(double mu) {
  for (std::uint64_t seed = 7; seed < 40; ++seed) {
    const SimConfig c = test_config(2, 8, seed);
    const TerrainField f(c.course, seed);
    for (double y0 = 1.5; y0 <= 11.0; y0 += 0.5) {
      for (double x0 = 0.5; x0 <= 6.0; x0 += 0.5) {
        bool dry = true;
        for (double x = x0 + 5; x <= x0 + 9.5 && dry; x += 0.25) {
          for (double y = y0 - 0.5; y <= y0 + 4.5 && dry; y += 0.25)
            dry = f.at(x, y).type == TerrainType::kPavement && f.at(x, y).friction > mu;
        }
        if (dry) return {x0, y0, seed};
      }
    }
  }
  FAIL("no dry pavement on the test strip");
  return {0, 0, 0};
}

}  // namespace

TEST_CASE("sim: full-speed full lock on dry pavement rolls far more than a slow turn", "[sim]") {
  const Start p = dry_pavement_start(1.25);
  const RunStats fast = run(p.x, p.y, kFullLock, 2.0, 3.5, p.seed);
  const RunStats slow = run(p.x, p.y, kSlowTurn, 2.0, 3.5, p.seed);
  INFO("roll metric fast " << fast.roll << " slow " << slow.roll << ", max |roll| "
                           << fast.max_abs_roll);
  CHECK(fast.roll > 10.0 * slow.roll);
  // High friction: the lateral load transfer lifts the inside wheels (and rolls it over).
  CHECK(fast.min_wheels <= 2);
  CHECK(slow.min_wheels == 4);
}

TEST_CASE("sim: the same full-lock turn slides far more on grass than on dry pavement", "[sim]") {
  const Start p = dry_pavement_start(1.25);
  const RunStats pave = run(p.x, p.y, kFullLock, 2.0, 3.5, p.seed);
  const RunStats grass = run(18, 8, kFullLock, 2.0, 3.5);
  INFO("sliding pavement " << pave.sliding << " grass " << grass.sliding << " (seed " << p.seed
                           << " at " << p.x << "," << p.y << ")");
  CHECK(grass.sliding > 3.0 * pave.sliding);
  CHECK(grass.sliding > 0.3);
}

// Pavement has micro-roughness too (about 1 mm RMS), rocks have stones of 4-12 cm.
TEST_CASE("sim: rocks at speed shake far more than pavement at the same speed", "[sim]") {
  const RunStats pave = run(2, 8, "3.0:3.0:0", 1.5, 3.0);
  const RunStats rocks = run(33, 8, "3.0:3.0:0", 1.5, 3.0);
  INFO("bumpiness pavement " << pave.bump << " rocks " << rocks.bump);
  CHECK(rocks.bump > 10.0 * pave.bump);
}

TEST_CASE("sim: same seed gives the identical trajectory, another seed another world", "[sim]") {
  const RunStats a = run(33, 8, "1.5:3.0:0,1.0:3.0:0.3", 0.0, 2.5, 11);
  const RunStats b = run(33, 8, "1.5:3.0:0,1.0:3.0:0.3", 0.0, 2.5, 11);
  const RunStats c = run(33, 8, "1.5:3.0:0,1.0:3.0:0.3", 0.0, 2.5, 12);
  REQUIRE(a.xs.size() == b.xs.size());
  CHECK(a.xs == b.xs);
  CHECK(a.ys == b.ys);
  CHECK(a.yaws == b.yaws);
  // Different seed: different rocks, so a different path over them.
  CHECK(a.xs != c.xs);
}

TEST_CASE("sim: 0x111 obeyed only after 0x421, and the vehicle stops after the 500 ms timeout",
          "[sim]") {
  Simulation sim(test_config(2, 8));
  auto& ecu = sim.ecu();
  const auto enable =
      hunter::HunterCodec::encode(hunter::ControlModeCommand{hunter::kControlModeCan}).frame;
  const auto move = hunter::HunterCodec::encode(hunter::MotionCommand{2.0, 0.0}).frame;
  // Standby after power-on: motion frames are ignored.
  for (int i = 0; i < 200; ++i) {  // 1 s
    if (i % 4 == 0) CHECK_FALSE(ecu.on_frame(move, sim.t()));
    sim.tick();
  }
  CHECK(std::abs(sim.world().state().speed) < 0.05);
  CHECK(ecu.status().mode == hunter::ControlMode::kStandby);
  // 0x421 then 0x111 at 50 Hz for 2 s: the vehicle drives at the commanded speed.
  REQUIRE(ecu.on_frame(enable, sim.t()));
  for (int i = 0; i < 400; ++i) {
    if (i % 4 == 0) CHECK(ecu.on_frame(move, sim.t()));
    sim.tick();
  }
  CHECK(ecu.status().mode == hunter::ControlMode::kCan);
  CHECK(sim.world().state().speed == Approx(2.0).margin(0.1));
  const double last = sim.t();
  // Frames stop. Until 500 ms have passed the last command holds ...
  while (sim.t() < last + 0.45)
    sim.tick();
  CHECK(ecu.status().mode == hunter::ControlMode::kCan);
  CHECK(sim.world().state().speed > 1.8);
  // ... then the firmware stops the vehicle and reports the timeout.
  while (sim.t() < last + 0.5 + 2.0 / sim.config().vehicle.max_decel + 0.5)
    sim.tick();
  CHECK(ecu.status().mode == hunter::ControlMode::kStandby);
  CHECK((ecu.status().error_code & kErrHostCommTimeout) != 0);
  CHECK(std::abs(sim.world().state().speed) < 0.05);
  CHECK(std::abs(sim.world().state().vel_body.x) < 0.05);
  // A new 0x111 resumes without another 0x421 (SE-MAN: the error clears itself).
  CHECK(ecu.on_frame(move, sim.t()));
  sim.tick();
  CHECK(ecu.status().mode == hunter::ControlMode::kCan);
  CHECK(ecu.status().error_code == 0);
}

TEST_CASE("sim: injected driver fault stops the vehicle and is reported in 0x211", "[sim]") {
  Simulation sim(test_config(2, 8));
  auto& ecu = sim.ecu();
  ecu.enable_can_mode(0);
  for (int i = 0; i < 300; ++i) {
    ecu.command(2.0, 0.0, sim.t());
    sim.tick();
  }
  REQUIRE(sim.world().state().speed > 1.5);
  ecu.set_injected_faults(hunter::kSeErrRearRightDriverComm);
  for (int i = 0; i < 300; ++i) {
    ecu.command(2.0, 0.0, sim.t());
    sim.tick();
  }
  CHECK(std::abs(sim.world().state().speed) < 0.05);
  std::vector<cahsor::bridge::CanFrame> fb;
  ecu.feedback(sim.t() + 1.0, fb);
  bool seen = false;
  for (const auto& f : fb) {
    const auto r = hunter::HunterCodec::decode_frame(f);
    if (const auto* ss = r.ok() ? std::get_if<hunter::SystemState>(&*r.message) : nullptr) {
      seen = true;
      CHECK((ss->error_code & hunter::kSeErrRearRightDriverComm) != 0);
      CHECK(ss->vehicle_state == hunter::VehicleState::kException);
    }
  }
  CHECK(seen);
}

TEST_CASE("sim: the loop course's six waypoints cross every terrain", "[sim]") {
  const SimConfig c = load_default_config(1);
  const TerrainField t(c.course, 1, false);
  REQUIRE(c.course.waypoints.size() == 6);
  std::vector<bool> seen(5, false);
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& a = c.course.waypoints[i];
    const auto& b = c.course.waypoints[(i + 1) % 6];
    for (double f = 0; f <= 1.0; f += 0.01) {
      seen[static_cast<std::size_t>(
          t.type_at(a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])))] = true;
    }
  }
  for (int k = 0; k < 5; ++k) {
    INFO("terrain " << terrain_name(static_cast<TerrainType>(k)));
    CHECK(seen[static_cast<std::size_t>(k)]);
  }
}
