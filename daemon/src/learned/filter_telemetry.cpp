#include "filter_telemetry.hpp"

namespace cahsor::daemon {

std::string model_id(const models::ModelMetadata& m) {
  return m.variant + "@" + m.training.git_commit.substr(0, 12);
}

void to_lcm(const FilterDecision& d, MonoTime t, std::uint64_t tick, const std::string& model,
            filter_decision_t& o) {
  o.t_ns = to_ns(t);
  o.tick = static_cast<std::int64_t>(tick);
  o.outcome = static_cast<std::int8_t>(d.outcome);
  o.representation = static_cast<std::int8_t>(d.representation);
  o.binding = static_cast<std::int8_t>(d.binding);
  o.model_id = model;
  o.human_speed_mps = d.human.speed_mps;
  o.human_steering_rad = d.human.steer_rad;
  o.chosen_speed_mps = d.chosen.speed_mps;
  o.chosen_steering_rad = d.chosen.steer_rad;
  for (int h = 0; h < 3; ++h) {
    o.pred_human[h] = d.predicted_human[static_cast<std::size_t>(h)];
    o.pred_chosen[h] = d.predicted_chosen[static_cast<std::size_t>(h)];
    o.limits[h] = d.limits[static_cast<std::size_t>(h)];
  }
  o.novelty = d.novelty;
  o.novelty_threshold = d.novelty_threshold;
  o.novelty_high = d.novelty_high;
  o.num_candidates = d.candidates;
  o.num_feasible = d.feasible;
  o.compute_ns = d.compute_ns;
  o.representation_seq = static_cast<std::int64_t>(d.representation_seq);
  o.representation_t_ns = d.representation_stamp == MonoTime{} ? 0 : to_ns(d.representation_stamp);
  o.reason.code = static_cast<std::int16_t>(d.reason.code);
  o.reason.text.assign(d.reason.view());
}

}  // namespace cahsor::daemon
