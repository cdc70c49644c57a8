#pragma once
// MPPI (model predictive path integral control, Williams et al., ICRA 2017) as the CAHSOR paper
// drives its GPS waypoint loop: samples x steps action sequences (the paper's 550 x 8) around
// the nominal one, each rolled out through the kinematic Ackermann model (ackermann.hpp); every
// rollout step on an encoded ground cell is a query of the learned VS heads (the cell's cached
// patch, the step's command and predicted speed, the commands before it), and a step whose
// predicted sliding, roll or bumpiness exceeds its threshold makes the whole sample infeasible
// (the paper's "infinitely large cost"). The feasible samples are averaged with weights
// exp(−(S − S_min) / λ) into the next nominal sequence, whose first command is the output.
//
// Cost of a sample, summed over its steps t = 1..T (positions p_t, speeds v_t, commands u_t):
//   goal_weight · ‖p_t − goal‖                      progress to the waypoint
// − speed_weight · v_t / max_speed                   speed
// + smooth_weight · ‖u_t − u_(t−1)‖²                 smoothness (u_0: the previous output)
// + heading_weight · max(0, |bearing_t − yaw_t| − heading_free)   facing the waypoint
// + unknown_weight · v_t / max_speed                 per step on an unknown cell (kPenalty), or
//                                                    the sample is infeasible (kInfeasible)
// A step ending on a novel cell (TerrainMap kNovel: ground the model has not learnt) is not sent
// to the heads and costs as on an unknown cell; a step that starts or ends on one and commands
// more than novel_speed_mps makes the sample infeasible (the filter's unknown-terrain cap, for
// the planner: the vehicle slows before novel ground and stays slow until it is off it).
// Steering is sampled within the limit and within the lateral-acceleration bound at the step's
// commanded speed (steer_limit_at: v²·κ ≤ max_lateral_accel).
// Speeds are sampled in [min_speed, cap], cap = max_speed, at most the measured speed plus
// max_speed_lead (traction), approach_speed within approach_radius of the waypoint, and sqrt(2 ·
// stop_decel · d) on the way to a final waypoint d metres away (the course ends at a standstill on
// it). Each query's speed is the step's forward speed and the measured lateral speed
// (VehicleState::vy), which the kinematic rollout cannot predict.
// With no feasible sample, the same steering samples are rolled out and scored again with every
// step at creep_speed (at most the cap, and at most novel_speed_mps when the first pass met novel
// ground; creep = true): near a standstill the sampled speeds run up
// to the measured speed + max_speed_lead, and a step at the top of that range can be over a
// threshold where a slow one is not, so a vehicle that has stopped would otherwise stay stopped.
// The creep pass's feasible samples are averaged as usual. With none there either (or
// creep_speed 0, or a failed query) the output is a stop (speed 0, steering held), feasible = 0.
//
// Pure: no I/O, no clock, no thread of its own; the terrain comes in through a TerrainMap and a
// StepPredictor (the learned heads, or a test's table). Deterministic for a given seed and input
// sequence (its own normal sampler, not std::normal_distribution, whose algorithm is the
// library's). Nothing allocates after construction.

#include <cstdint>
#include <random>
#include <vector>

#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/planner/ackermann.hpp"
#include "cahsor/daemon/planner/terrain_map.hpp"
#include "cahsor/models/query.hpp"

namespace cahsor::daemon::planner {

// Predicts (sliding, roll, bumpiness) for rollout steps: out [n][3] physical.
class StepPredictor {
 public:
  virtual ~StepPredictor() = default;
  virtual models::QueryStatus predict(const models::Query* q, int n, float* out) = 0;
};

struct Thresholds {
  float sliding_mps = 0.0f, roll_radps2 = 0.0f, bumpiness_mps3 = 0.0f;
};

struct Goal {
  double x_m = 0.0, y_m = 0.0;
  bool final = false;  // the course ends here: arrive at a standstill
};

struct PlanResult {
  double speed_mps = 0.0, steer_rad = 0.0;
  float cost = 0.0f;      // the lowest feasible sample cost (+inf: none)
  int feasible = 0;       // feasible samples
  int queries = 0;        // rollout steps sent to the predictor
  int unknown_steps = 0;  // rollout steps on ground not encoded, or novel (below)
  int novel_steps = 0;    // ... of them on novel ground
  int infeasible_sliding = 0, infeasible_roll = 0, infeasible_bumpiness = 0;  // queries over
  bool creep = false;  // nothing feasible at the sampled speeds; the counts are of both passes
  models::QueryStatus status;  // the predictor's (a failed query: no feasible sample)
};

class Mppi {
 public:
  // cfg: samples, steps, step_s, speeds, noise, weights, unknown policy, seed.
  Mppi(const PlannerConfig& cfg, const AckermannParams& vehicle, const Thresholds& thresholds);

  // Back to the start: nominal sequence zero, previous command zero, the sampler re-seeded.
  void reset();
  // One cycle from state s towards goal. map == nullptr or predictor == nullptr: no terrain
  // terms (vanilla MPPI).
  PlanResult plan(const VehicleState& s, const Goal& goal, const TerrainMap* map,
                  StepPredictor* predictor);

  int samples() const { return k_; }
  int steps() const { return t_; }
  const AckermannModel& model() const { return model_; }
  // The nominal sequence after the last cycle, already shifted for the next one: [steps][2].
  const double* nominal() const { return nominal_.data(); }
  // The last cycle's rollout of sample k: positions [steps][2] (x, y).
  const double* rollout(int k) const {
    return path_.data() + static_cast<std::size_t>(k) * static_cast<std::size_t>(t_) * 2;
  }
  bool sample_feasible(int k) const { return feasible_[static_cast<std::size_t>(k)] != 0; }

 private:
  double normal();
  void sample_controls(double v_cap);
  double rollout_sample(int k, const VehicleState& s, const Goal& goal, const TerrainMap* map,
                        bool terrain, PlanResult& r);
  void apply_predictions(const float* out, int n, PlanResult& r);
  int score(const VehicleState& s, const Goal& goal, const TerrainMap* map,
            StepPredictor* predictor, PlanResult& r, double& s_min);
  void set_creep_speed(double creep);
  void update_nominal(double s_min);

  PlannerConfig cfg_;
  AckermannModel model_;
  Thresholds thr_;
  int k_, t_;
  std::mt19937 rng_;
  double spare_ = 0.0;
  bool has_spare_ = false;
  double prev_v_ = 0.0, prev_steer_ = 0.0;  // the last output (history of the first step)
  std::vector<double> nominal_;             // [T][2]
  std::vector<double> u_;                   // [K][T][2] sampled, clamped controls
  std::vector<double> path_;                // [K][T][2]
  std::vector<double> cost_;                // [K]
  std::vector<std::uint8_t> feasible_;      // [K]
  std::vector<models::Query> q_;            // [K·T]
  std::vector<std::int32_t> q_sample_;      // [K·T] the sample each query belongs to
  std::vector<float> out_;                  // [K·T][3]
  std::vector<double> weight_;              // [K]
  int nq_ = 0;
};

}  // namespace cahsor::daemon::planner
