#include "cahsor/daemon/planner/mppi.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cahsor/bridge/gps/local_frame.hpp"

namespace cahsor::daemon::planner {

namespace {
constexpr double kTwoPi = 6.28318530717958647692;

// |bearing from (x, y) to the goal − yaw| in [0, π].
double heading_error(double x, double y, double yaw, const Goal& goal) {
  return std::abs(bridge::gps::wrap_pi(std::atan2(goal.y_m - y, goal.x_m - x) - yaw));
}
}  // namespace

Mppi::Mppi(const PlannerConfig& cfg, const AckermannParams& vehicle, const Thresholds& thresholds)
    : cfg_(cfg),
      model_(vehicle, cfg.step_s),
      thr_(thresholds),
      k_(cfg.samples),
      t_(cfg.steps),
      rng_(cfg.seed) {
  const auto k = static_cast<std::size_t>(k_), t = static_cast<std::size_t>(t_);
  nominal_.assign(t * 2, 0.0);
  u_.assign(k * t * 2, 0.0);
  path_.assign(k * t * 2, 0.0);
  cost_.assign(k, 0.0);
  feasible_.assign(k, 0);
  q_.resize(k * t);
  q_sample_.assign(k * t, 0);
  out_.assign(k * t * 3, 0.0f);
  weight_.assign(k, 0.0);
}

void Mppi::reset() {
  std::fill(nominal_.begin(), nominal_.end(), 0.0);
  prev_v_ = prev_steer_ = 0.0;
  rng_.seed(cfg_.seed);
  has_spare_ = false;
}

// Box-Muller on the engine's 32-bit words: the same numbers on every standard library.
double Mppi::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = (static_cast<double>(rng_()) + 1.0) / 4294967296.0;  // (0, 1]
  const double u2 = static_cast<double>(rng_()) / 4294967296.0;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(kTwoPi * u2);
  has_spare_ = true;
  return r * std::cos(kTwoPi * u2);
}

// Sample 0 is the nominal sequence itself (clamped), the others nominal + noise.
void Mppi::sample_controls(double v_cap) {
  const double lo = std::min(cfg_.min_speed_mps, v_cap);
  for (int k = 0; k < k_; ++k) {
    for (int t = 0; t < t_; ++t) {
      const auto i = (static_cast<std::size_t>(k) * static_cast<std::size_t>(t_) +
                      static_cast<std::size_t>(t)) *
                     2;
      const double ev = k == 0 ? 0.0 : cfg_.sigma_speed_mps * normal();
      const double es = k == 0 ? 0.0 : cfg_.sigma_steer_rad * normal();
      u_[i] = std::clamp(nominal_[2 * static_cast<std::size_t>(t)] + ev, lo, v_cap);
      const double sl = steer_limit_at(model_.params(), u_[i], cfg_.max_lateral_accel_mps2);
      u_[i + 1] = std::clamp(nominal_[2 * static_cast<std::size_t>(t) + 1] + es, -sl, sl);
    }
  }
}

double Mppi::rollout_sample(int k, const VehicleState& s0, const Goal& goal, const TerrainMap* map,
                            bool terrain, PlanResult& r) {
  const double vmax = cfg_.max_speed_mps;
  const double* u = u_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(t_) * 2;
  double* path = path_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(t_) * 2;
  VehicleState s = s0;
  double cost = 0.0, pv = prev_v_, ps = prev_steer_;
  bool ok = true;
  // A step starts where the last one ended: it is on novel ground when either end is.
  int start_row = -1;
  bool from_novel = terrain && map->lookup(s.x, s.y, start_row) == CellState::kNovel;
  for (int t = 0; t < t_; ++t) {
    const double v = u[2 * t], d = u[2 * t + 1];
    s = model_.step(s, v, d);
    path[2 * t] = s.x;
    path[2 * t + 1] = s.y;
    cost += cfg_.goal_weight * std::hypot(s.x - goal.x_m, s.y - goal.y_m);
    cost -= cfg_.speed_weight * s.v / vmax;
    cost += cfg_.smooth_weight * ((v - pv) * (v - pv) + (d - ps) * (d - ps));
    cost += cfg_.heading_weight *
            std::max(0.0, heading_error(s.x, s.y, s.yaw, goal) - cfg_.heading_free_rad);
    if (terrain) {
      int row = -1;
      const CellState cell = map->lookup(s.x, s.y, row);
      const bool novel = cell == CellState::kNovel || from_novel;
      from_novel = cell == CellState::kNovel;
      if (novel && v > cfg_.novel_speed_mps + 1e-9) ok = false;
      if (cell == CellState::kEncoded) {
        models::Query& q = q_[static_cast<std::size_t>(nq_)];
        q.patch = row;
        q.v = static_cast<float>(v);
        q.steer = static_cast<float>(d);
        q.speed_vx = static_cast<float>(s.v);
        // The kinematic model does not slide: every step carries the measured lateral speed,
        // as the original planner gives every step the measured velocity. With 0 here the
        // heads, whose sliding estimate rests mostly on it, saw no slide in a spin.
        q.speed_vy = static_cast<float>(s0.vy);
        // The heads' history is the commands sent 20 ms apart before this one: the command of
        // the previous step, held for its whole step (the previous output for the first step).
        for (auto& h : q.history.last)
          h = models::Command{static_cast<float>(pv), static_cast<float>(ps)};
        q_sample_[static_cast<std::size_t>(nq_)] = k;
        ++nq_;
      } else {
        ++r.unknown_steps;
        if (cell == CellState::kNovel) {
          ++r.novel_steps;
        } else if (cfg_.unknown == UnknownTerrain::kInfeasible) {
          ok = false;
        }
        cost += cfg_.unknown_weight * s.v / vmax;
      }
    }
    pv = v;
    ps = d;
  }
  feasible_[static_cast<std::size_t>(k)] = ok ? 1 : 0;
  return cost;
}

void Mppi::apply_predictions(const float* out, int n, PlanResult& r) {
  for (int i = 0; i < n; ++i) {
    const float* p = out + static_cast<std::size_t>(i) * 3;
    const bool slide = std::abs(p[0]) > thr_.sliding_mps, roll = p[1] > thr_.roll_radps2,
               bump = p[2] > thr_.bumpiness_mps3;
    r.infeasible_sliding += slide ? 1 : 0;
    r.infeasible_roll += roll ? 1 : 0;
    r.infeasible_bumpiness += bump ? 1 : 0;
    if (slide || roll || bump) feasible_[static_cast<std::size_t>(q_sample_[i])] = 0;
  }
}

void Mppi::update_nominal(double s_min) {
  double sum = 0.0;
  for (int k = 0; k < k_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    weight_[u] = feasible_[u] ? std::exp(-(cost_[u] - s_min) / cfg_.temperature) : 0.0;
    sum += weight_[u];
  }
  std::fill(nominal_.begin(), nominal_.end(), 0.0);
  for (int k = 0; k < k_; ++k) {
    const double w = weight_[static_cast<std::size_t>(k)] / sum;
    if (w == 0.0) continue;
    const double* u = u_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(t_) * 2;
    for (int i = 0; i < 2 * t_; ++i)
      nominal_[static_cast<std::size_t>(i)] += w * u[i];
  }
}

// Rollouts of every sample, the learned heads on their steps, feasibility. Adds this pass's
// counts to r; returns the feasible samples and sets s_min to their lowest cost.
int Mppi::score(const VehicleState& s, const Goal& goal, const TerrainMap* map,
                StepPredictor* predictor, PlanResult& r, double& s_min) {
  const bool terrain = map != nullptr && predictor != nullptr;
  nq_ = 0;
  for (int k = 0; k < k_; ++k)
    cost_[static_cast<std::size_t>(k)] = rollout_sample(k, s, goal, map, terrain, r);
  r.queries += nq_;
  if (terrain && nq_ > 0) {
    r.status = predictor->predict(q_.data(), nq_, out_.data());
    if (r.status.ok()) {
      apply_predictions(out_.data(), nq_, r);
    } else {
      std::fill(feasible_.begin(), feasible_.end(), std::uint8_t{0});
    }
  }
  int feasible = 0;
  s_min = std::numeric_limits<double>::infinity();
  for (int k = 0; k < k_; ++k) {
    const auto u = static_cast<std::size_t>(k);
    if (feasible_[u]) {
      ++feasible;
      s_min = std::min(s_min, cost_[u]);
    }
  }
  return feasible;
}

// The same steering samples, every step at speed `creep` (steering within its bound there).
void Mppi::set_creep_speed(double creep) {
  const double sl = steer_limit_at(model_.params(), creep, cfg_.max_lateral_accel_mps2);
  for (std::size_t i = 0; i < u_.size(); i += 2) {
    u_[i] = creep;
    u_[i + 1] = std::clamp(u_[i + 1], -sl, sl);
  }
}

PlanResult Mppi::plan(const VehicleState& s, const Goal& goal, const TerrainMap* map,
                      StepPredictor* predictor) {
  PlanResult r;
  double v_cap = cfg_.max_speed_mps;
  const double d = std::hypot(s.x - goal.x_m, s.y - goal.y_m);
  if (d < cfg_.approach_radius_m) v_cap = std::min(v_cap, cfg_.approach_speed_mps);
  if (cfg_.max_speed_lead_mps > 0.0)
    v_cap = std::min(v_cap, std::max(0.0, s.v) + cfg_.max_speed_lead_mps);
  if (goal.final) v_cap = std::min(v_cap, std::sqrt(2.0 * cfg_.stop_decel_mps2 * d));
  sample_controls(v_cap);
  double s_min = 0.0;
  r.feasible = score(s, goal, map, predictor, r, s_min);
  double creep = std::min(cfg_.creep_speed_mps, v_cap);
  if (r.novel_steps > 0) creep = std::min(creep, cfg_.novel_speed_mps);
  if (r.feasible == 0 && r.status.ok() && creep > 0.0) {
    set_creep_speed(creep);
    r.creep = true;
    r.feasible = score(s, goal, map, predictor, r, s_min);
  }
  r.cost = static_cast<float>(s_min);
  if (r.feasible == 0) {
    // Stop, steering held; the next cycle samples around a stop.
    std::fill(nominal_.begin(), nominal_.end(), 0.0);
    for (int t = 0; t < t_; ++t)
      nominal_[2 * static_cast<std::size_t>(t) + 1] = s.steer;
    r.speed_mps = 0.0;
    r.steer_rad = s.steer;
  } else {
    update_nominal(s_min);
    r.speed_mps = nominal_[0];
    // A weighted mean of bounded (speed, steering) pairs can exceed the bound a little.
    const double sl = steer_limit_at(model_.params(), r.speed_mps, cfg_.max_lateral_accel_mps2);
    r.steer_rad = std::clamp(nominal_[1], -sl, sl);
    // Shift for the next cycle: the last command is repeated.
    std::rotate(nominal_.begin(), nominal_.begin() + 2, nominal_.end());
    const auto last = static_cast<std::size_t>(2 * (t_ - 1));
    nominal_[last] = nominal_[last - (t_ > 1 ? 2 : 0)];
    nominal_[last + 1] = nominal_[last + 1 - (t_ > 1 ? 2 : 0)];
  }
  prev_v_ = r.speed_mps;
  prev_steer_ = r.steer_rad;
  return r;
}

}  // namespace cahsor::daemon::planner
