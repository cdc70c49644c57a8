#include "learned_model.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "cahsor/models/weights.hpp"

namespace cahsor::daemon {
namespace {

[[noreturn]] void refuse(const DaemonConfig& c, const std::string& what) {
  throw ConfigError(c.file + ": model.weights: " + what);
}

}  // namespace

std::unique_ptr<const models::Model> load_model(const DaemonConfig& c,
                                                const models::Kernels& kernels) {
  if (c.model.weights.empty())
    refuse(c, "not set (filter.enabled and planner.mode cahsor need the weight file)");
  std::unique_ptr<const models::Model> m;
  try {
    m = std::make_unique<const models::Model>(models::Model::load(c.model.weights, kernels));
  } catch (const models::WeightFileError& e) {
    refuse(c, e.what());
  }
  const models::ModelMetadata& md = m->metadata();
  if (md.is_random() && !c.model.allow_random) {
    refuse(c, c.model.weights +
                  " holds random test weights (variant 'random'), not a trained model; "
                  "model.allow_random: true is for tests only");
  }
  // Each user needs its own head set (the filter VSI, degrading to VS and I; the planner VS); a
  // file trained for one representation only (e.g. variant end-to-end-vs) serves the planner.
  auto need = [&](models::HeadSet set, const char* name, const char* user) {
    if (!md.has_head_set(set)) {
      refuse(c, c.model.weights + " (variant '" + md.variant + "') has no trained " + name +
                    " heads: " + user + " needs them");
    }
  };
  if (c.filter.enabled) need(models::HeadSet::kVsi, "vsi", "the shared-control filter");
  if (c.planner.enabled && c.planner.mode == PlannerMode::kCahsor)
    need(models::HeadSet::kVs, "vs", "the planner (planner.mode cahsor)");
  const double period = c.supervisor.control_period_s;
  if (std::fabs(md.command_period_s - period) > 1e-3 * period) {
    char b[160];
    std::snprintf(b, sizeof b,
                  " was trained with commands %.4f s apart; control.rate_hz gives %.4f s",
                  md.command_period_s, period);
    refuse(c, c.model.weights + b);
  }
  return m;
}

SharedControlConfig shared_control_config(const DaemonConfig& c, const models::Model& m) {
  const FilterConfig& f = c.filter;
  const models::ModelMetadata& md = m.metadata();
  SharedControlConfig s;
  s.speed_candidates = f.speed_candidates;
  s.steer_candidates = f.steer_candidates;
  s.steer_span_rad = f.steer_span_rad;
  s.max_steer_rad = c.supervisor.limits.max_steer_rad;
  s.speed_scale_mps = std::max(c.supervisor.limits.max_speed_fwd_mps, 0.1);
  s.steer_scale_rad = std::max(c.supervisor.limits.max_steer_rad, 0.01);
  const double limits[3] = {f.max_sliding_mps, f.max_roll_radps2, f.max_bumpiness_mps3};
  for (int h = 0; h < 3; ++h) {
    s.limits[h] = limits[h] > 0.0 ? static_cast<float>(limits[h])
                                  : md.label_default_thresholds[static_cast<std::size_t>(h)];
  }
  const double novelty[3] = {f.novelty_vs, f.novelty_i, f.novelty_vsi};
  for (const models::HeadSet k : models::kHeadSets) {
    const int i = models::index_of(k);
    s.novelty_thresholds[static_cast<std::size_t>(i)] =
        novelty[i] > 0.0 ? static_cast<float>(novelty[i]) : md.novelty_model(k).default_threshold();
  }
  s.max_age = f.representation_timeout;
  return s;
}

}  // namespace cahsor::daemon
