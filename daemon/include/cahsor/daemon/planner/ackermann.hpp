#pragma once
// The planner's vehicle model: kinematic Ackermann (bicycle about the rear-axle centre) with
// the Hunter's steering geometry and limits and a first-order speed lag. Pure and inline: MPPI
// runs it 550 x 8 times a cycle, the tests compare it with a closed form.
//
// Steering is the inner wheel's angle (the 0x111 convention); the rear-axle centre turns on
// radius R = L / tan|δ| + T / 2 (cot δo − cot δi = T / L: both front axes meet on the rear-axle
// line), so the curvature is κ = sign(δ) / R. The same geometry as hunter-sim's vehicle
// (tools/sim/src/world.cpp).
//
// One step of dt with command (v_cmd, δ_cmd):
//   δ  moves toward δ_cmd at most max_steer_rate·dt (clamped to ±max_steer),
//   v  follows v_cmd with time constant τ: v += (v_cmd − v)·(1 − e^(−dt/τ)) (τ = 0: at once),
//   the pose moves along the arc of curvature κ(δ) at the mean speed of the step (exact arc,
//   not Euler: the closed form the tests check).

#include <algorithm>
#include <cmath>

namespace cahsor::daemon::planner {

struct AckermannParams {
  double wheelbase_m = 0.55;
  double track_m = 0.48;
  double max_steer_rad = 0.4;
  double max_steer_rate_radps = 1.2;
  double speed_tau_s = 0.35;
};

struct VehicleState {
  double x = 0.0, y = 0.0, yaw = 0.0;  // rear-axle centre, ENU, heading (0 = east, CCW +)
  double v = 0.0;                      // forward speed, m/s
  double steer = 0.0;                  // inner-wheel angle, + left
  double vy = 0.0;  // measured lateral speed, + left: the model does not slide, it carries it
};

inline double ackermann_curvature(const AckermannParams& p, double steer_inner) {
  const double d = std::abs(steer_inner);
  if (d < 1e-9) return 0.0;
  const double k = 1.0 / (p.wheelbase_m / std::tan(d) + p.track_m / 2.0);
  return steer_inner > 0 ? k : -k;
}

// The largest inner-wheel angle whose turn at speed v stays within lateral acceleration a
// (v²·κ ≤ a), capped at the steering limit. The kinematic model has no tyre: without this bound
// it turns as tightly at 4.8 m/s as at walking pace, and the vehicle it plans for spins out.
inline double steer_limit_at(const AckermannParams& p, double v, double a_lat) {
  const double v2 = v * v;
  if (a_lat <= 0.0 || v2 < 1e-9) return p.max_steer_rad;
  const double r = v2 / a_lat - p.track_m / 2.0;  // the rear-axle radius, less half the track
  if (r <= 0.0) return p.max_steer_rad;
  return std::min(p.max_steer_rad, std::atan(p.wheelbase_m / r));
}

class AckermannModel {
 public:
  AckermannModel(const AckermannParams& p, double dt)
      : p_(p),
        dt_(dt),
        alpha_(p.speed_tau_s > 0 ? 1.0 - std::exp(-dt / p.speed_tau_s) : 1.0),
        max_dsteer_(p.max_steer_rate_radps * dt) {}

  const AckermannParams& params() const { return p_; }
  double dt() const { return dt_; }

  VehicleState step(const VehicleState& s, double v_cmd, double steer_cmd) const {
    VehicleState n = s;
    const double target = std::clamp(steer_cmd, -p_.max_steer_rad, p_.max_steer_rad);
    n.steer = s.steer + std::clamp(target - s.steer, -max_dsteer_, max_dsteer_);
    n.v = s.v + (v_cmd - s.v) * alpha_;
    const double dist = 0.5 * (s.v + n.v) * dt_;
    const double k = ackermann_curvature(p_, 0.5 * (s.steer + n.steer));
    const double dyaw = k * dist;
    if (std::abs(dyaw) < 1e-9) {
      n.x = s.x + dist * std::cos(s.yaw);
      n.y = s.y + dist * std::sin(s.yaw);
    } else {
      const double r = 1.0 / k;
      n.x = s.x + r * (std::sin(s.yaw + dyaw) - std::sin(s.yaw));
      n.y = s.y - r * (std::cos(s.yaw + dyaw) - std::cos(s.yaw));
    }
    n.yaw = s.yaw + dyaw;
    return n;
  }

 private:
  AckermannParams p_;
  double dt_, alpha_, max_dsteer_;
};

}  // namespace cahsor::daemon::planner
