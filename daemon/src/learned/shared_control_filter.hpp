#pragma once
// The CAHSOR shared-control filter (paper eq. 2/3): every control tick, candidates around the
// human's command u_H, the learned heads of the representation in force on each, and
//   u* = argmin ‖u − u_H‖  subject to |sliding(u)|, |roll(u)|, |bumpiness(u)| under their limits.
//
// Candidates: a grid of speed_candidates × steer_candidates commands around u_H' (u_H clamped to
// the speed cap in force and the steering limit, so that the filter judges what the envelope
// would let out). Speeds run from v_H' down to zero, v_i = v_H'·(1 − (i/(Nv−1))²): dense near
// the human's speed, the last row a standstill. Steering angles run over δ_H' ± steer_span,
// δ_j = δ_H' + span·sign(t)·t², t ∈ [−1, 1] (Ns odd: the centre column is δ_H' exactly), clamped
// to ±max_steer. The filter never commands a faster speed than the human.
//
// Distance: ‖u − u_H'‖² = ((v − v_H')/speed_scale)² + ((δ − δ_H')/steer_scale)², each axis
// normalised by its full range (limits.max_speed_fwd_mps, limits.max_steer_rad): a change of 10 %
// of the speed range costs as much as 10 % of the steering range. Ties go to the faster
// candidate (the lower index).
//
// Cost: u_H' is evaluated first; when it is feasible it is the argmin (distance 0) and the tick
// costs one candidate. Only otherwise is the grid evaluated (FilterDecision::candidates says
// which: 1, or the grid + 1).
//
// Outcomes (FilterDecision, with the reason pushed into the tick's clamp reasons where the
// command changes or the filter cannot judge it):
//  - u_H' feasible: u_H is returned unchanged;
//  - else the nearest feasible candidate (kFilterAdjusted, naming the binding constraint);
//  - none feasible: speed 0 (the envelope ramps down at its deceleration limit) with the
//    steering of the standstill-row candidate closest to its limits (kFilterNoFeasible);
//  - Representation::kNone: passed through (the supervisor caps, no reason: nothing changed);
//  - the data of the representation in force stale (older than max_age) or absent, or the file
//    has no trained heads for it: passed through (kFilterBypass), and fault() set so the
//    supervisor applies its envelope-only cap;
//  - a model error (QueryStatus) or a non-finite prediction or novelty: passed through
//    (kFilterModelFault), fault() set.
// Novelty of the representation in force above its threshold sets novelty_high() (the
// supervisor's unknown-terrain cap); the filter still filters.
//
// Command history (models/FORMAT.md §3.6): the last kCmdHistory commands sent, newest first,
// from sent() (the supervisor calls it with each 0x111 that went out); reset() fills it with
// the vehicle's current command. The heads' product over ψ is computed once per representation
// (head set, seq and stamps of the topic: perception writes a new seq with every new ψ), the
// history's terms every tick (models::QueryEngine::prepare_rep / set_history).
//
// Real time: everything is sized at construction; filter(), reset(), sent() do not allocate,
// lock or throw (the models library throws only in the constructor's Workspace sizing).

#include <array>
#include <vector>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/command_filter.hpp"
#include "cahsor/daemon/filter_decision.hpp"
#include "cahsor/daemon/topics.hpp"
#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"

namespace cahsor::daemon {

struct SharedControlConfig {
  int speed_candidates = 41;  // Nv ≥ 2
  int steer_candidates = 25;  // Ns odd ≥ 1
  double steer_span_rad = 0.2;
  double max_steer_rad = 0.4;    // limits.max_steer_rad
  double speed_scale_mps = 3.0;  // distance normalisation: limits.max_speed_fwd_mps
  double steer_scale_rad = 0.38;
  std::array<float, 3> limits{};              // |sliding| m/s, |roll| rad/s², |bumpiness| m/s³
  std::array<float, 3> novelty_thresholds{};  // by models::index_of(HeadSet): vs, i, vsi
  Duration max_age{std::chrono::milliseconds{500}};  // of the representation data in force
};

class SharedControlFilter final : public CommandFilter, public FilterReport {
 public:
  // `model` must outlive the filter; `clock` times filter() for the decision record. Throws
  // std::invalid_argument on a bad configuration.
  SharedControlFilter(const models::Model& model, const SharedControlConfig& cfg,
                      const Clock& clock);

  const char* name() const noexcept override { return "cahsor"; }
  Command filter(const Command& desired, const FilterContext& ctx,
                 ClampReasons& reasons) noexcept override;
  void reset(const Command& current) noexcept override;
  void sent(const Command& command) noexcept override;

  const FilterDecision& decision() const noexcept override { return decision_; }
  // For the supervisor's next tick: the filter cannot judge (code None when healthy) ...
  const Reason& fault() const noexcept override { return fault_; }
  // ... and the representation in force is novel ground.
  bool novelty_high() const noexcept override { return decision_.novelty_high; }

  int candidates() const noexcept { return n_; }
  const SharedControlConfig& config() const noexcept { return cfg_; }
  const models::CommandHistory& history() const noexcept { return history_; }
  // The candidate grid of the last tick, [candidates()][2] (v, δ), and its predictions [n][3]
  // (all of them only when the grid was evaluated; else the human's, at the centre of row 0).
  const float* candidate_grid() const noexcept { return cand_.data(); }
  const float* predictions() const noexcept { return pred_.data(); }

 private:
  // Which representation fixed_ holds the product of (valid: seq/stamps of a topic that was read).
  struct RepKey {
    models::HeadSet set = models::HeadSet::kVsi;
    std::uint64_t seq = 0;
    MonoTime vs{}, i{};
    bool valid = false;
    friend bool operator==(const RepKey&, const RepKey&) = default;
  };
  struct Choice {
    int index = -1;
    int feasible = 0;
  };
  void fill_grid(float v_h, float d_h) noexcept;
  void evaluate(int first, int n) noexcept;  // predictions of candidates [first, first + n)
  bool predictions_finite(int first, int n, const char* rname, const Command& desired,
                          ClampReasons& reasons) noexcept;
  Choice choose(float v_h, float d_h) const noexcept;
  bool feasible(int i) const noexcept;
  float violation(int i) const noexcept;  // max over heads of |pred| / limit
  Binding binding_of(int i) const noexcept;
  int slowest_safe() const noexcept;
  Command candidate(int i) const noexcept;
  Command pass(const Command& desired, FilterOutcome o, const Reason& why, bool fault,
               ClampReasons* reasons) noexcept;
  Command finish(const Command& out) noexcept;

  const models::Model& model_;
  models::QueryEngine engine_;
  SharedControlConfig cfg_;
  const Clock& clock_;
  int nv_, ns_, n_;
  models::QueryWorkspace ws_;
  models::FixedRep fixed_;
  RepKey prepared_{};
  std::vector<float> cand_, pred_;
  models::CommandHistory history_{};
  FilterDecision decision_{};
  Reason fault_{};
  MonoTime started_{};
};

}  // namespace cahsor::daemon
