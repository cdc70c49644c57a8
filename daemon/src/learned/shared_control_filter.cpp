#include "shared_control_filter.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cahsor::daemon {
namespace {

constexpr const char* kHeadNames[3] = {"sliding", "roll", "bumpiness"};

double ms_of(Duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}

bool finite(const Command& c) {
  return std::isfinite(c.speed_mps) && std::isfinite(c.steer_rad);
}

models::HeadSet head_set_of(Representation r) {
  return r == Representation::kVs  ? models::HeadSet::kVs
         : r == Representation::kI ? models::HeadSet::kI
                                   : models::HeadSet::kVsi;
}

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("shared-control filter: " + what);
}

}  // namespace

SharedControlFilter::SharedControlFilter(const models::Model& model, const SharedControlConfig& cfg,
                                         const Clock& clock)
    : model_(model),
      engine_(model),
      cfg_(cfg),
      clock_(clock),
      nv_(cfg.speed_candidates),
      ns_(cfg.steer_candidates),
      n_(nv_ * ns_) {
  check(nv_ >= 2, "speed_candidates must be at least 2");
  check(ns_ >= 1 && ns_ % 2 == 1, "steer_candidates must be odd (the centre is the human's)");
  check(cfg.steer_span_rad >= 0.0 && std::isfinite(cfg.steer_span_rad), "steer_span_rad < 0");
  check(cfg.max_steer_rad >= 0.0 && std::isfinite(cfg.max_steer_rad), "max_steer_rad < 0");
  check(cfg.speed_scale_mps > 0.0 && cfg.steer_scale_rad > 0.0, "distance scales must be > 0");
  for (int h = 0; h < 3; ++h) {
    check(std::isfinite(cfg.limits[h]) && cfg.limits[h] > 0.0f,
          std::string("the ") + kHeadNames[h] + " limit must be > 0");
    check(std::isfinite(cfg.novelty_thresholds[h]) && cfg.novelty_thresholds[h] > 0.0f,
          "novelty thresholds must be > 0");
  }
  check(cfg.max_age > Duration::zero(), "max_age must be > 0");
  cand_.assign(static_cast<std::size_t>(n_) * 2, 0.0f);
  pred_.assign(static_cast<std::size_t>(n_) * 3, 0.0f);
}

void SharedControlFilter::reset(const Command& current) noexcept {
  const models::Command c{static_cast<float>(current.speed_mps),
                          static_cast<float>(current.steer_rad)};
  for (auto& h : history_.last)
    h = c;
  fault_ = Reason{};
  decision_ = FilterDecision{};
}

void SharedControlFilter::sent(const Command& command) noexcept {
  for (int i = models::kCmdHistory - 1; i > 0; --i)
    history_.last[i] = history_.last[i - 1];
  history_.last[0] =
      models::Command{static_cast<float>(command.speed_mps), static_cast<float>(command.steer_rad)};
}

void SharedControlFilter::fill_grid(float v_h, float d_h) noexcept {
  const float span = static_cast<float>(cfg_.steer_span_rad);
  const float lim = static_cast<float>(cfg_.max_steer_rad);
  const int c = ns_ / 2;
  float* p = cand_.data();
  for (int i = 0; i < nv_; ++i) {
    const float s = static_cast<float>(i) / static_cast<float>(nv_ - 1);
    const float v = i == 0 ? v_h : v_h * (1.0f - s * s);
    for (int j = 0; j < ns_; ++j) {
      const float t = c == 0 ? 0.0f : static_cast<float>(j - c) / static_cast<float>(c);
      const float d = j == c ? d_h : std::clamp(d_h + span * t * std::fabs(t), -lim, lim);
      *p++ = v;
      *p++ = d;
    }
  }
}

bool SharedControlFilter::feasible(int i) const noexcept {
  const float* y = pred_.data() + static_cast<std::size_t>(i) * 3;
  return std::fabs(y[0]) <= cfg_.limits[0] && std::fabs(y[1]) <= cfg_.limits[1] &&
         std::fabs(y[2]) <= cfg_.limits[2];
}

float SharedControlFilter::violation(int i) const noexcept {
  const float* y = pred_.data() + static_cast<std::size_t>(i) * 3;
  float worst = 0.0f;
  for (int h = 0; h < 3; ++h)
    worst = std::max(worst, std::fabs(y[h]) / cfg_.limits[h]);
  return worst;
}

Binding SharedControlFilter::binding_of(int i) const noexcept {
  const float* y = pred_.data() + static_cast<std::size_t>(i) * 3;
  int best = -1;
  float worst = 1.0f;
  for (int h = 0; h < 3; ++h) {
    const float r = std::fabs(y[h]) / cfg_.limits[h];
    if (r > worst) worst = r, best = h;
  }
  return best < 0 ? Binding::kNone : static_cast<Binding>(best + 1);
}

SharedControlFilter::Choice SharedControlFilter::choose(float v_h, float d_h) const noexcept {
  const double sv = 1.0 / cfg_.speed_scale_mps, sd = 1.0 / cfg_.steer_scale_rad;
  Choice c;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n_; ++i) {
    if (!feasible(i)) continue;
    ++c.feasible;
    const std::size_t k = 2 * static_cast<std::size_t>(i);
    const double dv = static_cast<double>(cand_[k] - v_h) * sv;
    const double dd = static_cast<double>(cand_[k + 1] - d_h) * sd;
    const double cost = dv * dv + dd * dd;
    if (cost < best) best = cost, c.index = i;
  }
  return c;
}

// The standstill row's candidate with the smallest worst ratio to its limit; from the centre
// (the human's steering) outwards, so ties keep the steering nearest the human's.
int SharedControlFilter::slowest_safe() const noexcept {
  const int row = (nv_ - 1) * ns_, c = ns_ / 2;
  int best = row + c;
  float least = violation(best);
  for (int k = 1; k <= c; ++k) {
    for (const int j : {c - k, c + k}) {
      const float v = violation(row + j);
      if (v < least) least = v, best = row + j;
    }
  }
  return best;
}

// The grid holds floats (the networks' input); a Command is in doubles.
Command SharedControlFilter::candidate(int i) const noexcept {
  const std::size_t k = 2 * static_cast<std::size_t>(i);
  return {static_cast<double>(cand_[k]), static_cast<double>(cand_[k + 1])};
}

Command SharedControlFilter::finish(const Command& out) noexcept {
  decision_.chosen = out;
  decision_.compute_ns = std::chrono::duration_cast<Duration>(clock_.now() - started_).count();
  return out;
}

Command SharedControlFilter::pass(const Command& desired, FilterOutcome o, const Reason& why,
                                  bool fault, ClampReasons* reasons) noexcept {
  decision_.outcome = o;
  decision_.reason = why;
  fault_ = fault ? why : Reason{};
  if (reasons != nullptr) reasons->push(why);
  return finish(desired);
}

void SharedControlFilter::evaluate(int first, int n) noexcept {
  const int chunk = ws_.chunk();
  for (int i = first; i < first + n; i += chunk) {
    const auto k = static_cast<std::size_t>(i);
    engine_.fixed_chunk(fixed_, cand_.data() + 2 * k, std::min(chunk, first + n - i),
                        pred_.data() + 3 * k, ws_);
  }
}

bool SharedControlFilter::predictions_finite(int first, int n, const char* rname,
                                             const Command& desired,
                                             ClampReasons& reasons) noexcept {
  for (int i = 3 * first; i < 3 * (first + n); ++i) {
    if (!std::isfinite(pred_[static_cast<std::size_t>(i)])) {
      pass(desired, FilterOutcome::kFault,
           Reason::make(ReasonCode::kFilterModelFault, "%s heads: non-finite %s, candidate %d",
                        rname, kHeadNames[i % 3], i / 3),
           true, &reasons);
      return false;
    }
  }
  return true;
}

Command SharedControlFilter::filter(const Command& desired, const FilterContext& ctx,
                                    ClampReasons& reasons) noexcept {
  started_ = clock_.now();
  constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
  decision_ = FilterDecision{};
  decision_.t = ctx.now;
  decision_.human = desired;
  decision_.representation = ctx.representation;
  decision_.limits = cfg_.limits;
  decision_.predicted_human = decision_.predicted_chosen = {kNan, kNan, kNan};

  if (!finite(desired)) {
    return pass(desired, FilterOutcome::kBypass,
                Reason::make(ReasonCode::kFilterBypass, "human command not finite (envelope)"),
                false, nullptr);
  }
  if (ctx.representation == Representation::kNone) {
    return pass(desired, FilterOutcome::kBypass,
                Reason::make(ReasonCode::kFilterBypass, "no representation in force (cap)"), false,
                nullptr);
  }
  const models::HeadSet set = head_set_of(ctx.representation);
  const char* rname = to_string(ctx.representation);
  if (!model_.metadata().has_head_set(set)) {
    return pass(
        desired, FilterOutcome::kBypass,
        Reason::make(ReasonCode::kFilterBypass, "no trained %s heads in the weight file", rname),
        true, &reasons);
  }
  const RepresentationTopic* rd = ctx.representation_data;
  if (rd == nullptr) {
    return pass(desired, FilterOutcome::kBypass,
                Reason::make(ReasonCode::kFilterBypass, "no representation data (%s)", rname), true,
                &reasons);
  }
  // ψVS is as old as the pose it was predicted from (vs_t), not as its frame: the footprint at
  // t + Δ is legitimately cut from a frame up to a few seconds older (representation.hpp).
  const bool need_vs = set != models::HeadSet::kI, need_i = set != models::HeadSet::kVs;
  const MonoTime stamp = need_vs && need_i ? std::min(rd->vs_t, rd->i_stamp)
                         : need_vs         ? rd->vs_t
                                           : rd->i_stamp;
  decision_.representation_seq = rd->seq;
  decision_.representation_stamp = stamp;
  if (stamp == MonoTime{}) {
    return pass(
        desired, FilterOutcome::kBypass,
        Reason::make(ReasonCode::kFilterBypass, "%s representation not computed yet", rname), true,
        &reasons);
  }
  if (ctx.now - stamp > cfg_.max_age) {
    return pass(desired, FilterOutcome::kBypass,
                Reason::make(ReasonCode::kFilterBypass, "%s representation stale: %.0f ms > %.0f",
                             rname, ms_of(ctx.now - stamp), ms_of(cfg_.max_age)),
                true, &reasons);
  }

  const float novelty = set == models::HeadSet::kVs  ? rd->novelty_vs
                        : set == models::HeadSet::kI ? rd->novelty_i
                                                     : rd->novelty_vsi;
  decision_.novelty = novelty;
  decision_.novelty_threshold = cfg_.novelty_thresholds[models::index_of(set)];
  if (!std::isfinite(novelty)) {
    return pass(desired, FilterOutcome::kFault,
                Reason::make(ReasonCode::kFilterModelFault, "%s novelty not finite", rname), true,
                &reasons);
  }
  decision_.novelty_high = novelty > decision_.novelty_threshold;

  const double cap = std::max(0.0, ctx.speed_cap_mps);
  const float v_h = static_cast<float>(std::clamp(desired.speed_mps, -cap, cap));
  const float d_h =
      static_cast<float>(std::clamp(desired.steer_rad, -cfg_.max_steer_rad, cfg_.max_steer_rad));
  fill_grid(v_h, d_h);
  const float* rep = set == models::HeadSet::kI ? rd->psi + models::kRep : rd->psi;
  // The product over ψ once per representation (it changes at camera rate), the history's
  // terms every tick.
  const RepKey key{set, rd->seq, rd->vs_stamp, rd->i_stamp, true};
  models::QueryStatus st;
  if (!(key == prepared_)) {
    prepared_ = RepKey{};
    st = engine_.prepare_rep(set, rep, fixed_);
    if (st.ok()) prepared_ = key;
  }
  if (st.ok()) st = engine_.set_history(history_, fixed_);
  if (!st.ok()) {
    return pass(desired, FilterOutcome::kFault,
                Reason::make(ReasonCode::kFilterModelFault, "%s heads: %s (index %d)", rname,
                             st.what(), st.index),
                true, &reasons);
  }
  // The human's command first: when it is feasible it is the argmin (distance 0), and the tick
  // costs one candidate instead of the grid.
  const int human = ns_ / 2;  // row 0, centre column: (v_H', δ_H')
  evaluate(human, 1);
  decision_.candidates = 1;
  if (!predictions_finite(human, 1, rname, desired, reasons)) return desired;
  std::copy_n(pred_.data() + 3 * human, 3, decision_.predicted_human.begin());
  if (feasible(human)) {
    fault_ = Reason{};
    decision_.outcome = FilterOutcome::kPassed;
    decision_.feasible = 1;
    decision_.predicted_chosen = decision_.predicted_human;
    return finish(desired);
  }
  evaluate(0, n_);
  decision_.candidates = n_ + 1;
  if (!predictions_finite(0, n_, rname, desired, reasons)) return desired;
  fault_ = Reason{};

  const Choice c = choose(v_h, d_h);
  decision_.feasible = c.feasible;
  if (c.index == human) {  // feasible in the grid's evaluation after all (rounding at a limit)
    decision_.outcome = FilterOutcome::kPassed;
    decision_.predicted_chosen = decision_.predicted_human;
    return finish(desired);
  }
  const Binding b = binding_of(human);
  decision_.binding = b;
  const int h = b == Binding::kNone ? 0 : static_cast<int>(b) - 1;
  const float* yh = pred_.data() + 3 * human;
  if (c.index >= 0) {
    const Command out = candidate(c.index);
    std::copy_n(pred_.data() + 3 * static_cast<std::size_t>(c.index), 3,
                decision_.predicted_chosen.begin());
    decision_.outcome = FilterOutcome::kAdjusted;
    decision_.reason =
        Reason::make(ReasonCode::kFilterAdjusted, "%s %.3g>%.3g at %.2f/%.3f: %.2f/%.3f (%d/%d ok)",
                     kHeadNames[h], static_cast<double>(std::fabs(yh[h])),
                     static_cast<double>(cfg_.limits[h]), static_cast<double>(v_h),
                     static_cast<double>(d_h), out.speed_mps, out.steer_rad, c.feasible, n_);
    reasons.push(decision_.reason);
    return finish(out);
  }
  const int j = slowest_safe();
  const Command out{0.0, candidate(j).steer_rad};
  std::copy_n(pred_.data() + 3 * static_cast<std::size_t>(j), 3,
              decision_.predicted_chosen.begin());
  decision_.outcome = FilterOutcome::kNoFeasible;
  decision_.reason = Reason::make(ReasonCode::kFilterNoFeasible,
                                  "none of %d feasible (%s %.3g>%.3g): stop, steer %.3f", n_,
                                  kHeadNames[h], static_cast<double>(std::fabs(yh[h])),
                                  static_cast<double>(cfg_.limits[h]), out.steer_rad);
  reasons.push(decision_.reason);
  return finish(out);
}

const char* to_string(FilterOutcome o) {
  switch (o) {
    case FilterOutcome::kNotRun:
      return "not_run";
    case FilterOutcome::kPassed:
      return "passed";
    case FilterOutcome::kAdjusted:
      return "adjusted";
    case FilterOutcome::kNoFeasible:
      return "no_feasible";
    case FilterOutcome::kBypass:
      return "bypass";
    case FilterOutcome::kFault:
      return "fault";
  }
  return "?";
}

const char* to_string(Binding b) {
  switch (b) {
    case Binding::kNone:
      return "none";
    case Binding::kSliding:
      return "sliding";
    case Binding::kRoll:
      return "roll";
    case Binding::kBumpiness:
      return "bumpiness";
  }
  return "?";
}

}  // namespace cahsor::daemon
