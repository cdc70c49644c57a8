#include "cahsor/daemon/planner/planner_module.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/features/ground_camera.hpp"

namespace cahsor::daemon::planner {

namespace {

// The image area (pixels) of a ground rectangle, from its projected corners (shoelace); 0 when
// a corner is behind the camera.
float projected_pixels(const features::GroundCamera& cam, double cx, double cy, double length,
                       double width) {
  const double hx = length / 2, hy = width / 2;
  const std::array<std::array<double, 2>, 4> corners = {
      {{cx + hx, cy + hy}, {cx + hx, cy - hy}, {cx - hx, cy - hy}, {cx - hx, cy + hy}}};
  std::array<cv::Point2d, 4> px;
  const auto view = cam.view(features::Attitude{});
  for (std::size_t i = 0; i < 4; ++i) {
    if (!cam.project(view, {corners[i][0], corners[i][1], 0.0}, px[i])) return 0.0f;
  }
  double a = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    const cv::Point2d& p = px[i];
    const cv::Point2d& q = px[(i + 1) % 4];
    a += p.x * q.y - q.x * p.y;
  }
  return static_cast<float>(std::abs(a) / 2.0);
}

AckermannParams vehicle_params(const DaemonConfig& c) {
  AckermannParams p;
  p.wheelbase_m = c.planner.wheelbase_m;
  p.track_m = c.planner.track_m;
  p.max_steer_rad = c.supervisor.limits.max_steer_rad;
  p.max_steer_rate_radps = c.supervisor.limits.max_steer_rate_radps;
  p.speed_tau_s = c.planner.speed_tau_s;
  return p;
}

TerrainMapParams map_params(const PlannerConfig& p) {
  TerrainMapParams m;
  m.cell_m = p.cell_m;
  m.side = p.cache_cells;
  m.min_visible = p.min_visible;
  m.min_patch_pixels = p.min_patch_pixels;
  m.max_new = p.max_new_cells;
  return m;
}

Thresholds thresholds_of(const PlannerConfig& p, const models::Model* model) {
  std::array<float, 3> d{};
  if (model != nullptr) d = model->metadata().label_default_thresholds;
  auto pick = [](double configured, float file) {
    return configured > 0.0 ? static_cast<float>(configured) : file;
  };
  return {pick(p.max_sliding_mps, d[0]), pick(p.max_roll_radps2, d[1]),
          pick(p.max_bumpiness_mps3, d[2])};
}

const models::Model* checked_model(const PlannerConfig& p, const models::Model* model) {
  if (p.mode == PlannerMode::kCahsor && model == nullptr)
    throw std::invalid_argument("planner: mode cahsor needs the model (model.weights)");
  return p.mode == PlannerMode::kCahsor ? model : nullptr;
}

}  // namespace

GridGeometry grid_geometry(const bridge::camera::CameraCalibration& calibration,
                           const PerceptionConfig& p) {
  GridGeometry g;
  g.rows = p.grid_rows;
  g.cols = p.grid_cols;
  const features::GroundCamera cam(calibration);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      const double x = p.grid_near_m + r * p.grid_row_step_m;
      const double y = ((p.grid_cols - 1) / 2.0 - c) * p.grid_col_step_m;
      g.x_m.push_back(x);
      g.y_m.push_back(y);
      g.pixels.push_back(projected_pixels(cam, x, y, p.patch_length_m, p.patch_width_m));
    }
  }
  return g;
}

std::vector<int> planner_cpus(const PlannerConfig& cfg, int control_cpu, int online_cpus) {
  if (!cfg.cpus.empty()) return cfg.cpus;
  std::vector<int> free;
  for (int c = 0; c < online_cpus; ++c) {
    if (c != control_cpu) free.push_back(c);
  }
  std::vector<int> out;
  if (free.empty()) return out;  // one CPU only: no pinning at all
  for (int i = 0; i < cfg.threads; ++i)
    out.push_back(free[static_cast<std::size_t>(i) % free.size()]);
  return out;
}

int pin_current_thread(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<unsigned>(cpu), &set);
  return pthread_setaffinity_np(pthread_self(), sizeof set, &set);
}

void PoseHistory::push(const PoseEstimate& p) {
  ring_[static_cast<std::size_t>(head_)] = p;
  head_ = (head_ + 1) % kSize;
  n_ = std::min(n_ + 1, kSize);
}

bool PoseHistory::at(MonoTime t, PoseEstimate& out) const {
  if (n_ == 0) return false;
  // Newest first; the oldest when every pose is later than t.
  int k = 0;
  for (int i = 0; i < n_; ++i) {
    k = (head_ - 1 - i + kSize) % kSize;
    if (ring_[static_cast<std::size_t>(k)].stamp <= t) break;
  }
  const PoseEstimate& best = ring_[static_cast<std::size_t>(k)];
  out = best;
  const double dt = std::chrono::duration<double>(t - best.stamp).count();
  const double c = std::cos(best.yaw_rad), s = std::sin(best.yaw_rad);
  out.x_m += (c * best.vx_mps - s * best.vy_mps) * dt;
  out.y_m += (s * best.vx_mps + c * best.vy_mps) * dt;
  out.yaw_rad += best.yaw_rate_rads * dt;
  out.stamp = t;
  return true;
}

PoolHealth::PoolHealth(HealthRegistry& reg, int threads, const Clock& clock)
    : slots_(static_cast<std::size_t>(std::max(threads, 1)), nullptr),
      base_(slots_.size(), 0),
      clock_(clock) {
  for (std::size_t i = 1; i < slots_.size(); ++i) {
    slots_[i] = reg.add("planner_w" + std::to_string(i), false);
    if (slots_[i] == nullptr)
      throw std::runtime_error("planner: no health slot left for QueryPool worker " +
                               std::to_string(i) + " (planner.threads too large)");
  }
}

void PoolHealth::worker_started(int worker) {
  const auto i = static_cast<std::size_t>(worker);
  if (i >= slots_.size() || slots_[i] == nullptr) return;
  base_[i] = thread_allocations();
  slots_[i]->allocations.store(0, std::memory_order_relaxed);
}

void PoolHealth::batch_done(int worker) {
  const auto i = static_cast<std::size_t>(worker);
  if (i >= slots_.size() || slots_[i] == nullptr) return;
  slots_[i]->progress(clock_.now());
  slots_[i]->allocations.store(static_cast<std::int64_t>(thread_allocations() - base_[i]),
                               std::memory_order_relaxed);
}

PlannerModule::PlannerModule(const DaemonConfig& cfg, const models::Model* model, GridGeometry grid,
                             PlannerPorts ports, const Clock& clock)
    : cfg_(cfg.planner),
      pose_timeout_(cfg.planner.pose_timeout),
      ports_(ports),
      clock_(clock),
      grid_(std::move(grid)),
      cpus_(planner_cpus(cfg.planner, cfg.control.cpu,
                         static_cast<int>(std::thread::hardware_concurrency()))),
      thr_(thresholds_of(cfg.planner, checked_model(cfg.planner, model))),
      course_(cfg.waypoints, cfg.planner.waypoint_radius_m, cfg.planner.loop),
      map_(map_params(cfg.planner)),
      mppi_(cfg.planner, vehicle_params(cfg), thr_) {
  if (ports_.pose == nullptr || ports_.plan == nullptr)
    throw std::invalid_argument("planner: the pose and plan mailboxes are required");
  const models::Model* m = checked_model(cfg.planner, model);
  const auto cells = static_cast<std::size_t>(grid_.rows * grid_.cols);
  views_.resize(cells);
  if (m == nullptr) return;
  engine_ = std::make_unique<models::QueryEngine>(*m);
  ws_ = std::make_unique<models::Workspace>(*m, cfg_.max_new_cells);
  cache_ = std::make_unique<models::PatchCache>(map_.slots());
  cache_->set_size(map_.slots());
  staging_ = std::make_unique<models::PatchCache>(cfg_.max_new_cells);
  staged_patches_.assign(static_cast<std::size_t>(cfg_.max_new_cells) * kPatchFloats, 0.0f);
  // The pool's threads: worker i on cpus_[i] (this thread's own CPU is the caller's business).
  if (ports_.health != nullptr)
    pool_health_ = std::make_unique<PoolHealth>(*ports_.health, cfg_.threads, clock_);
  pool_ =
      std::make_unique<models::QueryPool>(*engine_, cfg_.threads, 128, cpus_, pool_health_.get());
  predictor_ = std::make_unique<PoolPredictor>(*pool_, *cache_);
  model_ = m;
  vision_.assign(static_cast<std::size_t>(cfg_.max_new_cells) * models::kRep, 0.0f);
  if (cfg_.novel_speed_mps > 0.0) {
    psi_vs_.assign(vision_.size(), 0.0f);
    speeds_.assign(static_cast<std::size_t>(cfg_.max_new_cells) * 2, 0.0f);
    novelty_threshold_ =
        cfg_.novelty_threshold > 0.0
            ? static_cast<float>(cfg_.novelty_threshold)
            : m->metadata().novelty_model(models::HeadSet::kVs).default_threshold();
  }
}

PlannerModule::~PlannerModule() = default;

void NoveltyHistogram::add(float novelty) {
  const double lg = std::log10(std::max(static_cast<double>(novelty), 1e-2)) + 2.0;
  bins_[static_cast<std::size_t>(std::clamp(static_cast<int>(lg * 24.0), 0, kBins))]++;
  ++n_;
}

float NoveltyHistogram::quantile(double q) const {
  if (n_ == 0) return 0.0f;
  std::uint64_t acc = 0;
  for (int b = 0; b <= kBins; ++b) {
    acc += bins_[static_cast<std::size_t>(b)];
    if (static_cast<double>(acc) >= q * static_cast<double>(n_))
      return static_cast<float>(std::pow(10.0, std::min(b + 1, kBins) / 24.0 - 2.0));
  }
  return static_cast<float>(std::pow(10.0, kBins / 24.0 - 2.0));
}

bool PlannerModule::fresh_pose(MonoTime now, PoseEstimate& pose) {
  const std::uint64_t v = ports_.pose->read(pose_);
  if (v != 0 && v != Mailbox<PoseEstimate>::kContended && v != pose_version_) {
    pose_version_ = v;
    if (pose_.valid) poses_.push(pose_);
  }
  pose = pose_;
  return pose_version_ != 0 && pose.valid && now - pose.stamp <= pose_timeout_;
}

void PlannerModule::ingest(const PatchSet& ps) {
  PoseEstimate at;
  if (!poses_.at(ps.capture, at)) return;
  const int n = std::min(ps.rows * ps.cols, grid_.rows * grid_.cols);
  const double c = std::cos(at.yaw_rad), s = std::sin(at.yaw_rad);
  for (int i = 0; i < n; ++i) {
    const auto u = static_cast<std::size_t>(i);
    FootprintView& v = views_[u];
    v.x_m = at.x_m + c * grid_.x_m[u] - s * grid_.y_m[u];
    v.y_m = at.y_m + s * grid_.x_m[u] + c * grid_.y_m[u];
    v.visible = ps.grid_visible[u];
    v.pixels = grid_.pixels[u];
  }
  const int k = map_.select(views_.data(), n);
  const NewCell* sel = map_.selected();
  for (int j = 0; j < k; ++j) {
    std::memcpy(staged_patches_.data() + static_cast<std::size_t>(j) * kPatchFloats,
                ps.grid.data() + static_cast<std::size_t>(sel[j].view) * kPatchFloats,
                sizeof(float) * kPatchFloats);
  }
  if (k > 0) {
    model_->vision(staged_patches_.data(), k, vision_.data(), *ws_);
    engine_->cache_from_vision(vision_.data(), k, 0, *staging_);
    for (int j = 0; j < k; ++j)
      std::memcpy(cache_->row(sel[j].slot), staging_->row(j), sizeof(float) * models::kRep);
    if (novelty_threshold_ > 0.0f) judge_novelty(k, at);
  }
  map_.commit();
  ++stats_.frames;
  stats_.new_cells = k;
  stats_.cells_encoded += static_cast<std::uint64_t>(k);
}

// ψVS of each new cell at the speed the vehicle had when the frame was taken (the representation
// a drive over it at that speed has, what the novelty statistics were fitted on), and its novelty.
void PlannerModule::judge_novelty(int k, const PoseEstimate& at) {
  for (int j = 0; j < k; ++j) {
    speeds_[2 * static_cast<std::size_t>(j)] = static_cast<float>(at.vx_mps);
    speeds_[2 * static_cast<std::size_t>(j) + 1] = static_cast<float>(at.vy_mps);
  }
  model_->vs_from_vision(vision_.data(), speeds_.data(), k, psi_vs_.data(), *ws_);
  for (int j = 0; j < k; ++j) {
    float novelty = 0.0f;
    const float* psi = psi_vs_.data() + static_cast<std::size_t>(j) * models::kRep;
    if (!engine_->novelty(models::HeadSet::kVs, psi, novelty).ok()) continue;
    stats_.novelty.add(novelty);
    if (novelty > novelty_threshold_) {
      map_.mark_novel(j);
      ++stats_.cells_novel;
    }
  }
}

void PlannerModule::take_course_request() {
  if (ports_.course_request == nullptr) return;
  const std::uint64_t v = ports_.course_request->read(request_);
  if (v == 0 || v == Mailbox<CourseRequest>::kContended || v == request_version_) return;
  request_version_ = v;
  if (course_.assign(request_.waypoints, request_.count, request_.loop)) {
    mppi_.reset();  // the old nominal sequence was for the old course
    ++stats_.courses_accepted;
  } else {
    ++stats_.courses_refused;
  }
}

void PlannerModule::step() {
  const MonoTime now = clock_.now();
  ++stats_.cycles;
  PoseEstimate pose;
  const bool have_pose = fresh_pose(now, pose);
  stats_.new_cells = 0;
  if (engine_ && ports_.patches != nullptr && ports_.patches->take())
    ingest(ports_.patches->front());
  if (!have_pose) {
    ++stats_.no_pose;
    return;
  }
  take_course_request();
  if (!course_.has_origin() && pose.gnss) course_.resolve(pose.origin_lat_deg, pose.origin_lon_deg);
  course_.update(pose.x_m, pose.y_m);

  PlanCommand cmd;
  cmd.pose_stamp = pose.stamp;
  cmd.waypoint = course_.target();
  cmd.course_done = course_.done();
  if (course_.ready() && !course_.done()) {
    VehicleState s;
    s.x = pose.x_m;
    s.y = pose.y_m;
    s.yaw = pose.yaw_rad;
    s.v = pose.vx_mps;
    s.vy = pose.vy_mps;
    s.steer = last_steer_;
    const PlanResult r = mppi_.plan(s, course_.goal(), engine_ ? &map_ : nullptr, predictor_.get());
    stats_.last = r;
    cmd.speed_mps = r.speed_mps;
    cmd.steer_rad = r.steer_rad;
    cmd.cost = r.cost;
    cmd.feasible_samples = r.feasible;
    cmd.creep = r.creep;
    cmd.samples = mppi_.samples();
    cmd.queries = r.queries;
    cmd.unknown_steps = r.unknown_steps;
    cmd.novel_steps = r.novel_steps;
    cmd.infeasible_sliding = r.infeasible_sliding;
    cmd.infeasible_roll = r.infeasible_roll;
    cmd.infeasible_bumpiness = r.infeasible_bumpiness;
  } else {
    // No course yet (geodetic waypoints before the ENU origin) or the course is done: stop.
    cmd.speed_mps = 0.0;
    cmd.steer_rad = last_steer_;
    cmd.feasible_samples = 0;
  }
  last_steer_ = cmd.steer_rad;
  cmd.new_cells = stats_.new_cells;
  cmd.seq = ++seq_;
  cmd.stamp = clock_.now();
  cmd.cycle_us = static_cast<std::int32_t>(
      std::chrono::duration_cast<std::chrono::microseconds>(cmd.stamp - now).count());
  ports_.plan->write(cmd);
  ++stats_.plans;
}

}  // namespace cahsor::daemon::planner
