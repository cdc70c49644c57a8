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

namespace {

// Absolute speed limits, then the supervisor's cap.
double speed_target(double v, const EnvelopeLimits& l, double cap_in, ClampReasons& reasons) {
  const double lim = std::clamp(v, -l.max_speed_rev_mps, l.max_speed_fwd_mps);
  if (lim != v) {
    reasons.push(Reason::make(ReasonCode::kClampSpeed, "speed %.3f m/s outside [-%.3f, %.3f]", v,
                              l.max_speed_rev_mps, l.max_speed_fwd_mps));
    v = lim;
  }
  const double cap = std::max(0.0, cap_in);
  const double capped = std::clamp(v, -cap, cap);
  if (capped != v) {
    reasons.push(Reason::make(ReasonCode::kClampSpeedCap, "speed %.3f m/s over cap %.3f", v, cap));
    v = capped;
  }
  return v;
}

// Steering: absolute limit, then rate against the last command.
double steer_target(double s_t, double s0, double dt, const EnvelopeLimits& l,
                    ClampReasons& reasons) {
  const double s_lim = std::clamp(s_t, -l.max_steer_rad, l.max_steer_rad);
  if (s_lim != s_t) {
    reasons.push(Reason::make(ReasonCode::kClampSteer, "steering %.3f rad outside +-%.3f", s_t,
                              l.max_steer_rad));
    s_t = s_lim;
  }
  const double ds = l.max_steer_rate_radps * dt;
  const double s = std::clamp(s_t, s0 - ds, s0 + ds);
  if (s != s_t) {
    reasons.push(Reason::make(ReasonCode::kClampSteerRate,
                              "steering step %.3f -> %.3f rad over rate %.3f rad/s", s0, s_t,
                              l.max_steer_rate_radps));
  }
  return s;
}

}  // namespace

Command Envelope::filter(const Command& desired, const FilterContext& ctx,
                         ClampReasons& reasons) noexcept {
  const double dt = ctx.dt_s;
  if (!(std::isfinite(dt) && dt > 0.0)) {
    reasons.push(Reason::make(ReasonCode::kClampBadPeriod,
                              "control period %g s is not positive: command held", dt));
    proposed_ = last_;
    proposed_accel_ = last_accel_;
    return proposed_;
  }
  double v_t = desired.speed_mps;
  double s_t = desired.steer_rad;
  if (!std::isfinite(v_t) || !std::isfinite(s_t)) {
    reasons.push(
        Reason::make(ReasonCode::kClampNotFinite, "non-finite command (%g m/s, %g rad)", v_t, s_t));
    if (!std::isfinite(v_t)) v_t = 0.0;
    if (!std::isfinite(s_t)) s_t = last_.steer_rad;
  }
  if (ctx.stopping) {
    v_t = 0.0;
    s_t = last_.steer_rad;  // hold the wheel while stopping
  } else {
    v_t = speed_target(v_t, limits_, ctx.speed_cap_mps, reasons);
  }

  // --- acceleration: |v| increasing is limited by max_accel, decreasing by max_decel (a
  // controlled stop by stop_decel) ---
  const double v0 = last_.speed_mps;
  const double decel = ctx.stopping ? limits_.stop_decel_mps2 : limits_.max_decel_mps2;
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
  // Arriving: the new speed lies between the last one and the target (float rounding of
  // v0 + a * dt may not overshoot it).
  const double v = std::clamp(v0 + a * dt, std::min(v0, v_t), std::max(v0, v_t));

  const double s = steer_target(s_t, last_.steer_rad, dt, limits_, reasons);
  proposed_accel_ = (v - v0) / dt;
  proposed_ = {v, s};
  return proposed_;
}

void Envelope::commit() noexcept {
  last_ = proposed_;
  last_accel_ = proposed_accel_;
}

bool Envelope::resync_stop(double measured_mps) noexcept {
  const double v0 = last_.speed_mps;
  if (!std::isfinite(measured_mps)) return false;
  // Between zero and the last command: never raised, and on the other side of zero (or at it)
  // there is nothing left to ramp down from (nor from a zero command).
  const double toward = std::clamp(measured_mps, std::min(0.0, v0), std::max(0.0, v0));
  if (std::fabs(v0) - std::fabs(toward) <= limits_.ramp_resync_mps) return false;
  last_.speed_mps = toward;
  proposed_ = last_;
  return true;
}

void Envelope::reset(const Command& current) noexcept {
  last_ = current;
  last_accel_ = 0.0;
  proposed_ = current;
  proposed_accel_ = 0.0;
}

}  // namespace cahsor::daemon
