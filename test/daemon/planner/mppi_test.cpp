// MPPI in closed loop with the kinematic model (the vehicle simulated at 20 ms, a plan every
// 100 ms): it heads for the waypoint and stops on it, it keeps out of cells the predictor calls
// infeasible, it is deterministic per seed, it creeps on when only a slow command is feasible and
// stops when nothing is.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/planner/course.hpp"
#include "planner_rig.hpp"

using namespace planner_rig;

namespace {

struct Drive {
  bool reached = false;
  double final_speed = 0.0;
  double seconds = 0.0;
  std::vector<std::array<double, 2>> track;  // rear-axle positions every 20 ms
  int min_feasible = 1 << 30;
};

// Drives the course with MPPI until it is done or `limit_s` passed, from `s`. A command below
// `stall_mps` does not move the vehicle (mud: a proportional speed loop against rolling
// resistance).
Drive drive(Mppi& mppi, Course& course, const TerrainMap* map, StepPredictor* pred, double limit_s,
            VehicleState s = {}, double stall_mps = 0.0) {
  AckermannParams p = hunter();
  const AckermannModel sim(p, 0.02);
  Drive d;
  double v_cmd = 0, steer_cmd = 0;
  for (int tick = 0; tick * 0.02 < limit_s; ++tick) {
    if (tick % 5 == 0) {
      course.update(s.x, s.y);
      if (course.done()) {
        v_cmd = 0.0;
      } else {
        const PlanResult r = mppi.plan(s, course.goal(), map, pred);
        v_cmd = r.speed_mps;
        steer_cmd = r.steer_rad;
        d.min_feasible = std::min(d.min_feasible, r.feasible);
      }
    }
    s = sim.step(s, v_cmd < stall_mps ? 0.0 : v_cmd, steer_cmd);
    d.track.push_back({s.x, s.y});
    d.seconds = tick * 0.02;
    if (course.done() && std::abs(s.v) < 0.05) break;
  }
  d.reached = course.done();
  d.final_speed = s.v;
  return d;
}

TerrainMapParams test_map() {
  TerrainMapParams m;
  m.side = 128;
  m.max_new = 128 * 128;
  return m;
}

}  // namespace

TEST_CASE("MPPI, vanilla: heads for the waypoint and stops on it", "[planner]") {
  const PlannerConfig c = config();
  Mppi mppi(c, hunter(), Thresholds{});
  Course course({Waypoint{false, 15.0, 8.0}}, 1.0, false);
  const Drive d = drive(mppi, course, nullptr, nullptr, 30.0);
  REQUIRE(d.reached);
  const auto& end = d.track.back();
  CHECK(std::hypot(end[0] - 15.0, end[1] - 8.0) < 1.5);
  CHECK(std::abs(d.final_speed) < 0.05);
  // Roughly straight there at speed: the direct distance is 17 m, 3 m/s at most.
  CHECK(d.seconds < 17.0 / 3.0 + 6.0);
  // It went there: distance to the goal never grew by more than a turning circle's worth.
  double closest = 1e9;
  for (const auto& p : d.track) {
    const double r = std::hypot(p[0] - 15.0, p[1] - 8.0);
    CHECK(r < closest + 1.0);
    closest = std::min(closest, r);
  }
}

TEST_CASE("MPPI turns round to a waypoint behind it instead of creeping", "[planner]") {
  // Facing away on mud (a command under 0.4 m/s does not move the vehicle): with the distance
  // and speed terms alone the cheapest plan was a creep that went nowhere (HIL: 20 s at 0.15 m/s).
  PlannerConfig c = config();
  c.max_speed_mps = 4.8;
  VehicleState start;
  start.yaw = 2.6;
  Course course({Waypoint{false, 12.0, -5.0}}, 1.0, false);
  Mppi mppi(c, hunter(), Thresholds{});
  CHECK(drive(mppi, course, nullptr, nullptr, 30.0, start, 0.4).reached);
  c.heading_weight = 0.0;
  Mppi without(c, hunter(), Thresholds{});
  Course again({Waypoint{false, 12.0, -5.0}}, 1.0, false);
  CHECK_FALSE(drive(without, again, nullptr, nullptr, 30.0, start, 0.4).reached);
}

TEST_CASE("MPPI slows to the approach speed near a waypoint", "[planner]") {
  PlannerConfig c = config();
  c.max_speed_mps = 4.8;
  Mppi mppi(c, hunter(), Thresholds{});
  VehicleState s;
  s.v = 4.5;
  for (int i = 0; i < 40; ++i) {
    const PlanResult far = mppi.plan(s, Goal{20.0, 0.0, false}, nullptr, nullptr);
    REQUIRE(far.speed_mps <= 4.8);
  }
  CHECK(mppi.plan(s, Goal{20.0, 0.0, false}, nullptr, nullptr).speed_mps > 3.5);
  for (int i = 0; i < 3; ++i) {
    const PlanResult near = mppi.plan(s, Goal{2.0, 0.0, false}, nullptr, nullptr);
    REQUIRE(near.speed_mps <= c.approach_speed_mps + 1e-12);
  }
}

TEST_CASE("MPPI asks for at most the measured speed plus the lead", "[planner]") {
  PlannerConfig c = config();
  c.max_speed_mps = 4.8;
  const double lead = c.max_speed_lead_mps;
  // The highest speed asked in 30 cycles, the wheels spinning: 0.8 m/s whatever is asked.
  auto top = [&](double bound) {
    c.max_speed_lead_mps = bound;
    Mppi mppi(c, hunter(), Thresholds{});
    VehicleState s;
    s.v = 0.8;
    double t = 0.0;
    for (int i = 0; i < 30; ++i)
      t = std::max(t, mppi.plan(s, Goal{30.0, 0.0, false}, nullptr, nullptr).speed_mps);
    return t;
  };
  const double bounded = top(lead);
  CHECK(bounded <= 0.8 + lead + 1e-12);
  CHECK(bounded > 0.8 + lead - 0.3);  // and it does ask for that much
  CHECK(top(0.0) > 3.0);
}

TEST_CASE("MPPI keeps the lateral acceleration of its commands within the bound", "[planner]") {
  PlannerConfig c = config();
  c.max_speed_mps = 4.8;
  c.approach_radius_m = 0.0;
  const AckermannParams p = hunter();
  // A goal ahead and to the left, at speed: the sharpest turn pays, up to the bound.
  auto worst = [&](double bound) {
    c.max_lateral_accel_mps2 = bound;
    Mppi mppi(c, p, Thresholds{});
    VehicleState s;
    s.v = 4.0;
    double a = 0.0;
    for (int i = 0; i < 40; ++i) {
      const PlanResult r = mppi.plan(s, Goal{5.0, 4.0, false}, nullptr, nullptr);
      a = std::max(a, r.speed_mps * r.speed_mps * std::abs(ackermann_curvature(p, r.steer_rad)));
    }
    return a;
  };
  CHECK(worst(3.0) <= 3.0 + 1e-9);
  CHECK(worst(0.0) > 6.0);  // without it: full lock at speed
}

TEST_CASE("The steering limit at speed meets the lateral acceleration exactly", "[planner]") {
  const AckermannParams p = hunter();
  CHECK(steer_limit_at(p, 0.0, 3.0) == p.max_steer_rad);
  CHECK(steer_limit_at(p, 4.8, 0.0) == p.max_steer_rad);
  CHECK(steer_limit_at(p, 1.0, 3.0) == p.max_steer_rad);  // walking pace: full lock is gentle
  for (double v : {2.5, 3.5, 4.8}) {
    const double d = steer_limit_at(p, v, 3.0);
    CHECK(d < p.max_steer_rad);
    CHECK(v * v * ackermann_curvature(p, d) == Approx(3.0).epsilon(1e-12));
  }
}

TEST_CASE("MPPI gives the heads the measured lateral speed at every step", "[planner]") {
  const PlannerConfig c = config();
  Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
  TerrainMap map(test_map());
  encode_rect(map, -4, 12, -6, 6);
  struct Recorder final : StepPredictor {
    cahsor::models::QueryStatus predict(const cahsor::models::Query* q, int n,
                                        float* out) override {
      for (int i = 0; i < n; ++i) {
        vy.push_back(q[i].speed_vy);
        out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = 0.0f;
      }
      return {};
    }
    std::vector<float> vy;
  } rec;
  VehicleState s;
  s.v = 2.0;
  s.vy = -0.7;
  mppi.plan(s, Goal{10.0, 0.0, false}, &map, &rec);
  REQUIRE(rec.vy.size() == 550u * 8u);
  for (float v : rec.vy)
    REQUIRE(v == -0.7f);
}

TEST_CASE("MPPI on an all-feasible encoded world: every step queried, same goal reached",
          "[planner]") {
  const PlannerConfig c = config();
  Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
  TerrainMap map(test_map());
  encode_rect(map, -4, 20, -6, 12);
  TablePredictor pred(map, [](double, double) { return false; });
  Course course({Waypoint{false, 15.0, 8.0}}, 1.0, false);
  const Drive d = drive(mppi, course, &map, &pred, 30.0);
  REQUIRE(d.reached);
  CHECK(pred.calls > 10);
  CHECK(pred.queries == static_cast<long>(pred.calls) * 550 * 8);
  CHECK(d.min_feasible == 550);
}

TEST_CASE("MPPI keeps out of a strip of infeasible cells and gets round it", "[planner]") {
  const PlannerConfig c = config();
  Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
  TerrainMap map(test_map());
  encode_rect(map, -4, 24, -8, 8);
  // A wall across the direct line, open below y = -1.5.
  auto blocked = [](double x, double y) { return x > 6.0 && x < 7.0 && y > -1.5 && y < 3.0; };
  TablePredictor pred(map, blocked);
  Course course({Waypoint{false, 14.0, 0.0}}, 1.0, false);
  const Drive d = drive(mppi, course, &map, &pred, 40.0);
  REQUIRE(d.reached);
  // MPPI checks the cells under its rollouts' step positions (0.45 m apart at 3 m/s), and the
  // vehicle follows the averaged plan: it may cut a corner of the strip by less than a step,
  // never go through it.
  int inside = 0;
  for (const auto& p : d.track) {
    INFO("at " << p[0] << ", " << p[1]);
    REQUIRE_FALSE((p[0] > 6.25 && p[0] < 6.75 && p[1] > -1.25 && p[1] < 2.75));
    inside += blocked(p[0], p[1]) ? 1 : 0;
  }
  CHECK(inside < 10);  // 20 ms samples: under 0.2 s in a blocked cell
}

TEST_CASE("MPPI is deterministic for a seed", "[planner]") {
  PlannerConfig c = config();
  auto run = [&](std::uint32_t seed) {
    c.seed = seed;
    Mppi m(c, hunter(), Thresholds{});
    std::vector<double> out;
    VehicleState s;
    for (int i = 0; i < 20; ++i) {
      const PlanResult r = m.plan(s, Goal{10.0, 3.0, false}, nullptr, nullptr);
      out.push_back(r.speed_mps);
      out.push_back(r.steer_rad);
      s = m.model().step(s, r.speed_mps, r.steer_rad);
    }
    return out;
  };
  CHECK(run(3) == run(3));
  CHECK(run(3) != run(4));
  // reset() starts the same sequence again.
  c.seed = 3;
  Mppi m(c, hunter(), Thresholds{});
  const double first = m.plan(VehicleState{}, Goal{10.0, 3.0, false}, nullptr, nullptr).steer_rad;
  m.plan(VehicleState{}, Goal{10.0, 3.0, false}, nullptr, nullptr);
  m.reset();
  CHECK(m.plan(VehicleState{}, Goal{10.0, 3.0, false}, nullptr, nullptr).steer_rad == first);
}

TEST_CASE("MPPI with nothing feasible, at any speed, stops, steering held", "[planner]") {
  PlannerConfig c = config();
  for (double creep : {0.0, 0.8}) {
    c.creep_speed_mps = creep;
    Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
    TerrainMap map(test_map());
    encode_rect(map, -4, 12, -6, 6);
    TablePredictor pred(map, [](double, double) { return true; });
    VehicleState s;
    s.v = 2.0;
    s.steer = 0.1;
    const PlanResult r = mppi.plan(s, Goal{10.0, 0.0, false}, &map, &pred);
    CHECK(r.feasible == 0);
    CHECK(r.speed_mps == 0.0);
    CHECK(r.steer_rad == 0.1);
    CHECK(r.infeasible_sliding == r.queries);
    CHECK(std::isinf(r.cost));
    // The creep pass ran (the same rollouts again, all at the creep speed) when one is set.
    CHECK(r.creep == (creep > 0.0));
    CHECK(pred.calls == (creep > 0.0 ? 2 : 1));
  }
}

namespace {
// Over the bumpiness threshold on every step commanded above `limit` m/s, under it below.
class FastIsRough final : public StepPredictor {
 public:
  explicit FastIsRough(double limit) : limit_(limit) {}
  cahsor::models::QueryStatus predict(const cahsor::models::Query* q, int n, float* out) override {
    for (int i = 0; i < n; ++i) {
      out[3 * i] = out[3 * i + 1] = 0.0f;
      out[3 * i + 2] = static_cast<double>(q[i].v) > limit_ ? 200.0f : 50.0f;
    }
    ++calls;
    return {};
  }
  int calls = 0;

 private:
  double limit_;
};
}  // namespace

TEST_CASE("MPPI with nothing feasible at the sampled speeds creeps on where the creep speed is",
          "[planner]") {
  // Every sampled speed is at least 2 m/s (min_speed) and over the limit there; 0.8 m/s is not.
  PlannerConfig c = config();
  c.min_speed_mps = 2.0;
  c.creep_speed_mps = 0.8;
  Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
  TerrainMap map(test_map());
  encode_rect(map, -4, 12, -6, 6);
  FastIsRough pred(1.0);
  VehicleState s;
  s.v = 2.0;
  const PlanResult r = mppi.plan(s, Goal{10.0, 3.0, false}, &map, &pred);
  CHECK(r.creep);
  CHECK(pred.calls == 2);
  CHECK(r.feasible == 550);
  CHECK(r.speed_mps == Approx(0.8));
  // Toward the goal (left, ahead), within the steering bound at that speed.
  CHECK(r.steer_rad > 0.0);
  CHECK(r.steer_rad <= steer_limit_at(hunter(), 0.8, c.max_lateral_accel_mps2) + 1e-12);
  // Both passes counted: the first one's 550 x 8 queries all over, the creep pass's none.
  CHECK(r.queries == 2 * 550 * 8);
  CHECK(r.infeasible_bumpiness == 550 * 8);
  CHECK(std::isfinite(r.cost));
}

TEST_CASE("MPPI on unknown ground: a penalty, or infeasible by configuration", "[planner]") {
  PlannerConfig c = config();
  TerrainMap empty(test_map());
  TablePredictor pred(empty, [](double, double) { return false; });
  VehicleState s;
  s.v = 1.0;
  {
    Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
    const PlanResult r = mppi.plan(s, Goal{10.0, 0.0, false}, &empty, &pred);
    CHECK(r.feasible == 550);
    CHECK(r.unknown_steps == 550 * 8);
    CHECK(r.queries == 0);
    CHECK(pred.calls == 0);
    CHECK(r.speed_mps > 0.0);
  }
  {
    c.unknown = UnknownTerrain::kInfeasible;
    Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
    const PlanResult r = mppi.plan(s, Goal{10.0, 0.0, false}, &empty, &pred);
    CHECK(r.feasible == 0);
    CHECK(r.speed_mps == 0.0);
  }
}

TEST_CASE("MPPI on novel ground: no head is asked, and no command there above novel_speed_mps",
          "[planner]") {
  PlannerConfig c = config();
  c.novel_speed_mps = 0.8;
  TerrainMap map(test_map());
  encode_rect(map, -4, 12, -6, 6, [](double, double) { return true; });
  TablePredictor pred(map, [](double, double) { return false; });  // would allow anything
  VehicleState s;
  s.v = 1.5;  // sampled speeds up to 2.5 m/s (the lead)
  {
    Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
    const PlanResult r = mppi.plan(s, Goal{10.0, 0.0, false}, &map, &pred);
    CHECK(pred.calls == 0);
    CHECK(r.queries == 0);
    CHECK(r.novel_steps == 550 * 8);
    CHECK(r.unknown_steps == 550 * 8);
    CHECK_FALSE(r.creep);
    CHECK(r.feasible > 0);
    CHECK(r.feasible < 550);  // the samples with a step above 0.8 m/s are out
    CHECK(r.speed_mps > 0.0);
    CHECK(r.speed_mps <= 0.8 + 1e-9);
  }
  {
    // Every sampled speed at least 2 m/s: the creep pass runs at 0.8, not at creep_speed 1.0.
    c.min_speed_mps = 2.0;
    c.creep_speed_mps = 1.0;
    Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
    const PlanResult r = mppi.plan(s, Goal{10.0, 0.0, false}, &map, &pred);
    CHECK(r.creep);
    CHECK(r.feasible == 550);
    CHECK(r.speed_mps == Approx(0.8));
    CHECK(pred.calls == 0);
  }
}

TEST_CASE("MPPI across a novel strip: full speed before it, novel_speed_mps on it", "[planner]") {
  PlannerConfig c = config();
  c.novel_speed_mps = 0.8;
  Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
  TerrainMap map(test_map());
  auto strip = [](double x, double) { return x > 8.0 && x < 11.0; };
  encode_rect(map, -4, 24, -8, 8, strip);
  TablePredictor pred(map, [](double, double) { return false; });
  Course course({Waypoint{false, 18.0, 0.0}}, 1.0, false);
  AckermannParams p = hunter();
  const AckermannModel sim(p, 0.02);
  VehicleState s;
  double v_cmd = 0.0, steer_cmd = 0.0, top_before = 0.0, top_on = 0.0;
  for (int tick = 0; tick * 0.02 < 40.0 && !course.done(); ++tick) {
    if (tick % 5 == 0) {
      course.update(s.x, s.y);
      const PlanResult r = mppi.plan(s, course.goal(), &map, &pred);
      v_cmd = r.speed_mps;
      steer_cmd = r.steer_rad;
      if (s.x < 4.0) top_before = std::max(top_before, v_cmd);
      if (strip(s.x, s.y)) top_on = std::max(top_on, v_cmd);
    }
    s = sim.step(s, v_cmd, steer_cmd);
  }
  CHECK(course.done());  // it crosses the strip, slowly, rather than stopping before it
  CHECK(top_before > 2.0);
  CHECK(top_on > 0.0);
  CHECK(top_on <= 0.8 + 1e-9);
}

TEST_CASE("MPPI respects the speed and steering limits", "[planner]") {
  PlannerConfig c = config();
  c.max_speed_mps = 1.2;
  Mppi mppi(c, hunter(), Thresholds{});
  VehicleState s;
  for (int i = 0; i < 30; ++i) {
    const PlanResult r = mppi.plan(s, Goal{-5.0, 20.0, false}, nullptr, nullptr);
    REQUIRE(r.speed_mps <= 1.2 + 1e-12);
    REQUIRE(r.speed_mps >= 0.0);
    REQUIRE(std::abs(r.steer_rad) <= 0.38 + 1e-12);
    s = mppi.model().step(s, r.speed_mps, r.steer_rad);
  }
  CHECK(s.v > 0.5);
}

TEST_CASE("MPPI allocates nothing per cycle", "[planner]") {
  const PlannerConfig c = config();
  Mppi mppi(c, hunter(), Thresholds{1.0f, 10.0f, 100.0f});
  TerrainMap map(test_map());
  encode_rect(map, -4, 12, -6, 6);
  TablePredictor pred(map, [](double x, double) { return x > 5.0; });
  VehicleState s;
  mppi.plan(s, Goal{10.0, 0.0, false}, &map, &pred);
  const std::uint64_t a0 = cahsor::daemon::thread_allocations();
  for (int i = 0; i < 10; ++i) {
    const PlanResult r = mppi.plan(s, Goal{10.0, 0.0, true}, &map, &pred);
    s = mppi.model().step(s, r.speed_mps, r.steer_rad);
  }
  mppi.plan(s, Goal{10.0, 0.0, false}, nullptr, nullptr);
  CHECK(cahsor::daemon::thread_allocations() == a0);
}
