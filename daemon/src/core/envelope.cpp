#include "cahsor/daemon/envelope.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::daemon {

const char* to_string(Representation r) {
  switch (r) {
    case Representation::kVsi:
      return "VSI";
    case Representation::kVs:
      return "VS";
    case Representation::kI:
      return "I";
    case Representation::kNone:
      return "none";
  }
  return "?";
}

Command Envelope::filter(const Command& desired, const FilterContext& ctx,
                         ClampReasons& reasons) noexcept {
  const double dt = ctx.dt_s;
  double v_t = desired.speed_mps;
  double s_t = desired.steering_rad;
  if (!std::isfinite(v_t) || !std::isfinite(s_t)) {
    reasons.push(
        Reason::make(ReasonCode::kClampNotFinite, "non-finite command (%g m/s, %g rad)", v_t, s_t));
    if (!std::isfinite(v_t)) v_t = 0.0;
    if (!std::isfinite(s_t)) s_t = last_.steering_rad;
  }

  // --- speed target: absolute limits, then the supervisor's cap ---
  if (ctx.stopping) {
    v_t = 0.0;
    s_t = last_.steering_rad;  // hold the wheel while stopping
  } else {
    const double lim = std::clamp(v_t, -limits_.max_speed_rev_mps, limits_.max_speed_fwd_mps);
    if (lim != v_t) {
      reasons.push(Reason::make(ReasonCode::kClampSpeed, "speed %.3f m/s outside [-%.3f, %.3f]",
                                v_t, limits_.max_speed_rev_mps, limits_.max_speed_fwd_mps));
      v_t = lim;
    }
    const double cap = std::max(0.0, ctx.speed_cap_mps);
    const double capped = std::clamp(v_t, -cap, cap);
    if (capped != v_t) {
      reasons.push(
          Reason::make(ReasonCode::kClampSpeedCap, "speed %.3f m/s over cap %.3f", v_t, cap));
      v_t = capped;
    }
  }

  // --- acceleration: |v| increasing is limited by max_accel, decreasing by max_decel ---
  const double v0 = last_.speed_mps;
  const double decel = ctx.stopping ? std::max(limits_.stop_decel_mps2, limits_.max_decel_mps2)
                                    : limits_.max_decel_mps2;
  double a_lo = -limits_.max_accel_mps2;
  double a_hi = limits_.max_accel_mps2;
  if (v0 > 0.0) a_lo = -decel;
  if (v0 < 0.0) a_hi = decel;
  const double a_des = (v_t - v0) / dt;
  double a = std::clamp(a_des, a_lo, a_hi);
  if (a != a_des) {
    reasons.push(Reason::make(ReasonCode::kClampAccel, "accel %.3f m/s2 outside [%.3f, %.3f]",
                              a_des, a_lo, a_hi));
  }
  // --- jerk: the onset of acceleration is limited; releasing it never is ---
  const double dj = limits_.max_jerk_mps3 * dt;
  const double j_lo = std::min(last_accel_, 0.0) - dj;
  const double j_hi = std::max(last_accel_, 0.0) + dj;
  const double a_j = std::clamp(a, j_lo, j_hi);
  if (a_j != a) {
    reasons.push(Reason::make(ReasonCode::kClampJerk, "accel step %.3f -> %.3f m/s2 over jerk %.3f",
                              last_accel_, a, limits_.max_jerk_mps3));
    a = a_j;
  }
  double v = v0 + a * dt;
  // Arriving: do not overshoot the target because of float rounding.
  if ((v0 <= v_t && v > v_t) || (v0 >= v_t && v < v_t)) v = v_t;

  // --- steering: absolute limit, then rate ---
  const double s_lim = std::clamp(s_t, -limits_.max_steer_rad, limits_.max_steer_rad);
  if (s_lim != s_t) {
    reasons.push(Reason::make(ReasonCode::kClampSteer, "steering %.3f rad outside ±%.3f", s_t,
                              limits_.max_steer_rad));
    s_t = s_lim;
  }
  const double ds = limits_.max_steer_rate_radps * dt;
  const double s = std::clamp(s_t, last_.steering_rad - ds, last_.steering_rad + ds);
  if (s != s_t) {
    reasons.push(Reason::make(ReasonCode::kClampSteerRate,
                              "steering step %.3f -> %.3f rad over rate %.3f rad/s",
                              last_.steering_rad, s_t, limits_.max_steer_rate_radps));
  }

  last_accel_ = (v - v0) / dt;
  last_ = {v, s};
  return last_;
}

void Envelope::reset(const Command& current) noexcept {
  last_ = current;
  last_accel_ = 0.0;
}

}  // namespace cahsor::daemon
