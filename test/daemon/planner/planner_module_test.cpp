// The planner module: pose in, plan out (or nothing without a fresh pose), the course's end, the
// world-fixed cache fed from perception's PatchSets with the shipped weights, no allocation per
// cycle after start, the CPUs of its threads, the grid geometry.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "../perception/sim_camera.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/planner/planner_module.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace cahsor::daemon::planner;
using namespace std::chrono_literals;

namespace {

DaemonConfig base_config() {
  DaemonConfig c;
  c.supervisor.limits.max_steer_rad = 0.38;
  c.supervisor.limits.max_steer_rate_radps = 1.2;
  c.planner.enabled = true;
  c.planner.mode = PlannerMode::kVanilla;
  c.planner.max_speed_mps = 3.0;
  Waypoint w;
  w.x_m = 20.0;
  w.y_m = 0.0;
  c.waypoints = {w};
  return c;
}

GridGeometry sim_grid(const DaemonConfig& c) {
  return grid_geometry(to_calibration(test::sim_camera()), c.perception);
}

PoseEstimate pose_at(MonoTime t, double x, double y, double yaw, double v) {
  PoseEstimate p;
  p.stamp = t;
  p.valid = true;
  p.x_m = x;
  p.y_m = y;
  p.yaw_rad = yaw;
  p.vx_mps = v;
  return p;
}

struct Rig {
  ManualClock clock;
  Mailbox<PoseEstimate> pose;
  Mailbox<PlanCommand> plan;
  TripleBuffer<PatchSet> patches;
  PlannerPorts ports(bool camera) { return {&pose, camera ? &patches : nullptr, &plan}; }
};

}  // namespace

TEST_CASE("PlannerModule: no fresh valid pose, no plan; a pose, a plan toward the waypoint",
          "[planner]") {
  Rig rig;
  const DaemonConfig c = base_config();
  PlannerModule m(c, nullptr, sim_grid(c), rig.ports(false), rig.clock);
  m.step();
  CHECK(rig.plan.version() == 0);
  CHECK(m.stats().no_pose == 1);

  rig.pose.write(pose_at(rig.clock.now(), 0, 0, 0, 0));
  m.step();
  PlanCommand cmd;
  REQUIRE(rig.plan.read(cmd) == 1);
  CHECK(cmd.seq == 1);
  CHECK(cmd.stamp == rig.clock.now());
  CHECK(cmd.pose_stamp == rig.clock.now());
  CHECK(cmd.waypoint == 0);
  CHECK_FALSE(cmd.course_done);
  CHECK(cmd.speed_mps > 0.0);
  CHECK(std::abs(cmd.steer_rad) < 0.2);  // the waypoint is straight ahead
  CHECK(cmd.feasible_samples == 550);

  // The same pose, older than planner.pose_timeout: nothing new.
  rig.clock.advance(250ms);
  m.step();
  CHECK(rig.plan.version() == 1);
  // An invalid pose: nothing either.
  PoseEstimate bad = pose_at(rig.clock.now(), 0, 0, 0, 0);
  bad.valid = false;
  rig.pose.write(bad);
  m.step();
  CHECK(rig.plan.version() == 1);
  CHECK(m.stats().no_pose == 3);
}

TEST_CASE("PlannerModule: on the last waypoint the course is done and the plan is a stop",
          "[planner]") {
  Rig rig;
  const DaemonConfig c = base_config();
  PlannerModule m(c, nullptr, sim_grid(c), rig.ports(false), rig.clock);
  rig.pose.write(pose_at(rig.clock.now(), 19.5, 0.2, 0, 0.3));
  m.step();
  PlanCommand cmd;
  REQUIRE(rig.plan.read(cmd) == 1);
  CHECK(cmd.course_done);
  CHECK(cmd.waypoint == -1);
  CHECK(cmd.speed_mps == 0.0);
}

TEST_CASE("PlannerModule: cahsor mode needs the model", "[planner]") {
  Rig rig;
  DaemonConfig c = base_config();
  c.planner.mode = PlannerMode::kCahsor;
  CHECK_THROWS_AS(PlannerModule(c, nullptr, sim_grid(c), rig.ports(true), rig.clock),
                  std::invalid_argument);
}

TEST_CASE(
    "PlannerModule with the shipped weights: the cache from PatchSets, cells once, "
    "queries, thresholds from the file, no allocation per cycle",
    "[planner]") {
  const models::Model model = models::Model::load(CAHSOR_SHIPPED_MODEL);
  Rig rig;
  DaemonConfig c = base_config();
  c.planner.mode = PlannerMode::kCahsor;
  c.planner.samples = 64;  // a sanitizer build: a smaller cycle, the same code
  c.planner.min_patch_pixels = 40.0;
  c.planner.max_new_cells = 765;  // a whole grid at once
  c.planner.threads = 2;          // this thread and one QueryPool worker, in health
  PatchExtractor ex(test::sim_camera(), c.perception);
  rig.patches.init([&](PatchSet& p) { ex.init(p); });
  HealthRegistry health;
  PlannerPorts ports = rig.ports(true);
  ports.health = &health;
  PlannerModule m(c, &model, sim_grid(c), ports, rig.clock);
  REQUIRE(health.size() == 1);
  CHECK(health[0].view() == "planner_w1");
  CHECK_FALSE(health[0].critical);
  const Thresholds t = m.thresholds();
  const auto& d = model.metadata().label_default_thresholds;
  CHECK(t.sliding_mps == d[0]);
  CHECK(t.roll_radps2 == d[1]);
  CHECK(t.bumpiness_mps3 == d[2]);

  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  auto publish_frame = [&](MonoTime stamp) {
    PatchSet& ps = rig.patches.back();
    for (float& x : ps.grid)
      x = u01(rng);
    std::fill(ps.grid_visible.begin(), ps.grid_visible.end(), 1.0f);
    ps.frame_stamp = stamp;
    ps.capture = stamp;  // the planner places a frame by its capture time
    ps.seq++;
    rig.patches.publish();
  };

  double x = 0.0;
  rig.pose.write(pose_at(rig.clock.now(), x, 0, 0, 2.0));
  publish_frame(rig.clock.now());
  m.step();
  const int first = m.stats().new_cells;
  CHECK(first > 20);
  CHECK(m.map().count(CellState::kUnknown) > 0);  // the far rows are too coarse at 160 x 120
  PlanCommand cmd;
  REQUIRE(rig.plan.read(cmd) == 1);
  // From a standstill the rollouts stay on the near field no frame has shown yet.
  CHECK(m.stats().last.queries + m.stats().last.unknown_steps == 64 * 8);

  // The same view again: nothing new to encode.
  publish_frame(rig.clock.now());
  m.step();
  CHECK(m.stats().new_cells == 0);

  // Driving on at 2 m/s, a frame every 100 ms: only the new ground, never a cell twice.
  std::uint64_t allocs = 0;
  for (int i = 0; i < 6; ++i) {
    rig.clock.advance(100ms);
    x += 0.2;
    rig.pose.write(pose_at(rig.clock.now(), x, 0, 0, 2.0));
    publish_frame(rig.clock.now());
    const std::uint64_t a0 = thread_allocations();
    m.step();
    if (i > 0) allocs += thread_allocations() - a0;
    CHECK(m.stats().new_cells < first);
  }
  CHECK(allocs == 0);
  CHECK(m.stats().last.queries > 0);  // at speed the rollouts reach the encoded cells
  CHECK(m.stats().last.queries + m.stats().last.unknown_steps == 64 * 8);
  CHECK(m.stats().cells_encoded == m.map().encoded_total());
  CHECK(static_cast<int>(m.map().encoded_total()) == m.map().count(CellState::kEncoded));
  REQUIRE(rig.plan.read(cmd) == 8);
  CHECK(cmd.speed_mps >= 0.0);
  CHECK(cmd.samples == 64);
  CHECK(cmd.queries == m.stats().last.queries);
  CHECK(cmd.unknown_steps == m.stats().last.unknown_steps);
  CHECK(cmd.new_cells == m.stats().new_cells);
  CHECK(m.stats().cells_encoded > static_cast<std::uint64_t>(first));  // new ground came in
  CHECK(cmd.feasible_samples == m.stats().last.feasible);
  // The worker reported every batch it was woken for, at this cycle's time, allocating nothing.
  CHECK(health[0].loops.load() > 0);
  CHECK(health[0].last_progress_ns.load() == to_ns(rig.clock.now()));
  CHECK(health[0].allocations.load() == 0);
}

TEST_CASE("PlannerModule: cells whose psi_VS novelty is over the threshold are novel",
          "[planner]") {
  const models::Model model = models::Model::load(CAHSOR_SHIPPED_MODEL);
  // One frame of mid-grey ground; returns (cells encoded, of them novel), checked against the map.
  auto first_frame = [&](double novel_speed, double threshold) {
    Rig rig;
    DaemonConfig c = base_config();
    c.planner.mode = PlannerMode::kCahsor;
    c.planner.samples = 64;
    c.planner.min_patch_pixels = 40.0;
    c.planner.max_new_cells = 765;
    c.planner.threads = 1;
    c.planner.novel_speed_mps = novel_speed;
    c.planner.novelty_threshold = threshold;
    PatchExtractor ex(test::sim_camera(), c.perception);
    rig.patches.init([&](PatchSet& p) { ex.init(p); });
    PlannerModule m(c, &model, sim_grid(c), rig.ports(true), rig.clock);
    PatchSet& ps = rig.patches.back();
    std::fill(ps.grid.begin(), ps.grid.end(), 0.5f);
    std::fill(ps.grid_visible.begin(), ps.grid_visible.end(), 1.0f);
    ps.capture = ps.frame_stamp = rig.clock.now();
    rig.patches.publish();
    rig.pose.write(pose_at(rig.clock.now(), 0, 0, 0, 2.0));
    m.step();
    CHECK(m.map().count(CellState::kNovel) == static_cast<int>(m.stats().cells_novel));
    CHECK(m.stats().novelty.count() == (novel_speed > 0.0 ? m.stats().cells_encoded : 0U));
    return std::pair{m.stats().cells_encoded, m.stats().cells_novel};
  };
  const auto all = first_frame(0.8, 1.0e-6);
  CHECK(all.first > 20);
  CHECK(all.second == all.first);
  const auto none = first_frame(0.8, 1.0e9);
  CHECK(none.first == all.first);
  CHECK(none.second == 0U);
  // Off (novel_speed_mps 0): never judged, whatever the threshold.
  const auto off = first_frame(0.0, 1.0e-6);
  CHECK(off.first == all.first);
  CHECK(off.second == 0U);
}

TEST_CASE("NoveltyHistogram: quantiles within a bin (10^(1/24)) of the values'", "[planner]") {
  NoveltyHistogram h;
  CHECK(h.quantile(0.5) == 0.0f);
  for (int i = 1; i <= 100; ++i)
    h.add(static_cast<float>(i));  // 1 .. 100
  CHECK(h.count() == 100);
  const double step = std::pow(10.0, 1.0 / 24.0);
  CHECK(h.quantile(0.5) >= 50.0f);
  CHECK(static_cast<double>(h.quantile(0.5)) <= 50.0 * step);
  CHECK(h.quantile(0.9) >= 90.0f);
  CHECK(static_cast<double>(h.quantile(0.9)) <= 90.0 * step);
  CHECK(h.quantile(1.0) >= 100.0f);
  h.add(1e9f);  // above the range: counted in the last bin
  CHECK(h.quantile(1.0) == Approx(1e4));
}

TEST_CASE("PlannerModule: the pose at a frame's time comes from the pose history", "[planner]") {
  PoseHistory h;
  const MonoTime t0{std::chrono::seconds{10}};
  h.push(pose_at(t0, 0, 0, 0, 2.0));
  h.push(pose_at(t0 + 100ms, 0.2, 0, 0, 2.0));
  PoseEstimate p;
  REQUIRE(h.at(t0 + 50ms, p));
  CHECK(p.x_m == Approx(0.1));  // the pose at t0, moved on 50 ms at 2 m/s
  REQUIRE(h.at(t0 + 130ms, p));
  CHECK(p.x_m == Approx(0.26));
  REQUIRE(h.at(t0 - 10ms, p));  // before every pose: the oldest, moved back
  CHECK(p.x_m == Approx(-0.02));
  CHECK_FALSE(PoseHistory{}.at(t0, p));
}

TEST_CASE("planner_cpus: away from the control CPU, or as configured", "[planner]") {
  PlannerConfig p;
  p.threads = 2;
  CHECK(planner_cpus(p, 0, 2) == std::vector<int>{1, 1});
  CHECK(planner_cpus(p, 1, 4) == std::vector<int>{0, 2});
  CHECK(planner_cpus(p, -1, 4) == std::vector<int>{0, 1});
  CHECK(planner_cpus(p, 0, 1).empty());
  p.cpus = {3, 2};
  CHECK(planner_cpus(p, 0, 4) == std::vector<int>{3, 2});
}

TEST_CASE("grid_geometry: the centres PatchExtractor cuts, pixels falling with distance",
          "[planner]") {
  const DaemonConfig c = base_config();
  const PatchExtractor ex(test::sim_camera(), c.perception);
  const GridGeometry g = sim_grid(c);
  REQUIRE(g.rows == ex.rows());
  REQUIRE(g.cols == ex.cols());
  for (int r = 0; r < g.rows; ++r) {
    for (int col = 0; col < g.cols; ++col) {
      const auto i = static_cast<std::size_t>(r * g.cols + col);
      REQUIRE(g.x_m[i] == ex.centre_x(r));
      REQUIRE(g.y_m[i] == ex.centre_y(col));
    }
  }
  const int mid = g.cols / 2;
  for (int r = 1; r < g.rows; ++r) {
    CHECK(g.pixels[static_cast<std::size_t>(r * g.cols + mid)] <
          g.pixels[static_cast<std::size_t>((r - 1) * g.cols + mid)]);
  }
}

TEST_CASE("PlannerModule: an operator's course request replaces the course", "[planner]") {
  Rig rig;
  Mailbox<CourseRequest> requests;
  const DaemonConfig c = base_config();
  PlannerPorts ports = rig.ports(false);
  ports.course_request = &requests;
  PlannerModule m(c, nullptr, sim_grid(c), ports, rig.clock);
  rig.pose.write(pose_at(rig.clock.now(), 19.8, 0, 0, 0));
  m.step();
  PlanCommand cmd;
  rig.plan.read(cmd);
  REQUIRE(cmd.course_done);
  CourseRequest r;
  r.count = 1;
  r.waypoints[0].x_m = 19.8;
  r.waypoints[0].y_m = 10.0;  // to the left
  requests.write(r);
  m.step();
  rig.plan.read(cmd);
  CHECK_FALSE(cmd.course_done);
  CHECK(cmd.waypoint == 0);
  CHECK(cmd.steer_rad > 0.0);
  CHECK(m.stats().courses_accepted == 1);
  r.count = 0;  // empty: refused, the course stays
  requests.write(r);
  m.step();
  CHECK(m.stats().courses_refused == 1);
  CHECK(m.course().size() == 1);
}
