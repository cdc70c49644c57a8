#include "cahsor/daemon/tx_check.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <variant>

#include "cahsor/bridge/can/hunter_codec.hpp"

namespace cahsor::daemon {

namespace hunter = bridge::hunter;

namespace {

constexpr double kQuantum = 0.001;  // one count of 0x111's speed (m/s) and steering (rad)

bool all_zero(std::span<const std::uint8_t> bytes) {
  return std::all_of(bytes.begin(), bytes.end(), [](std::uint8_t b) { return b == 0; });
}

}  // namespace

// What the vehicle reports, judged with the check's own freshness rules.
struct TxCheck::Facts {
  bool motion_fresh;
  double v_meas;
  double steer_meas;
  bool at_rest;
  bool can_mode;
};

TxCheck::Facts TxCheck::facts(const TxContext& ctx) const {
  const VehicleFeedback& v = *ctx.vehicle;
  const bool motion_fresh =
      !never(v.motion_t) && ctx.now - v.motion_t <= cfg_.motion_feedback_timeout;
  return Facts{.motion_fresh = motion_fresh,
               .v_meas = v.linear_velocity_mps,
               .steer_meas = v.steering_angle_rad,
               .at_rest = motion_fresh && std::fabs(v.linear_velocity_mps) < cfg_.standstill_mps,
               .can_mode = !never(v.system_t) &&
                           ctx.now - v.system_t <= cfg_.system_feedback_timeout &&
                           v.control_mode == hunter::ControlMode::kCan};
}

Reason TxCheck::check(const bridge::CanFrame& f, const TxContext& ctx) const {
  const std::uint32_t id = f.id();
  const bool whitelisted =
      id == hunter::kIdMotionCommand || id == hunter::kIdControlMode || id == hunter::kIdFaultClear;
  if (f.is_extended() || f.is_rtr() || f.is_error() || !whitelisted) {
    return Reason::make(ReasonCode::kTxRefused, "frame 0x%x is not in the transmit whitelist",
                        unsigned{f.can_id});
  }
  if (f.dlc != 8) {
    return Reason::make(ReasonCode::kTxRefused, "0x%03x with DLC %u (only 8)", unsigned{id},
                        unsigned{f.dlc});
  }
  const hunter::DecodeResult d = hunter::HunterCodec::decode_frame(f);
  if (const auto* m = std::get_if<hunter::MotionCommand>(&*d.message)) {
    if (!all_zero(std::span{f.data}.subspan(2, 4)))  // B2..B5
      return Reason::make(ReasonCode::kTxRefused, "0x111 with non-zero reserved bytes");
    return check_motion(*m, ctx);
  }
  if (!all_zero(std::span{f.data}.subspan(1))) {  // B1..B7
    return Reason::make(ReasonCode::kTxRefused, "0x%03x with non-zero padding", unsigned{id});
  }
  if (const auto* e = std::get_if<hunter::ControlModeCommand>(&*d.message))
    return check_enable(e->mode, ctx);
  return check_fault_clear(std::get<hunter::FaultClearCommand>(*d.message).code, ctx);
}

Reason TxCheck::check_motion(const Command& c, const TxContext& ctx) const {
  const EnvelopeLimits& l = cfg_.limits;
  const double dt = cfg_.control_period_s;
  const double v = c.speed_mps, s = c.steer_rad;
  const Facts fx = facts(ctx);
  if (v > l.max_speed_fwd_mps + kQuantum || v < -l.max_speed_rev_mps - kQuantum)
    return Reason::make(ReasonCode::kTxRefused, "0x111 speed %.3f m/s outside [-%.3f, %.3f]", v,
                        l.max_speed_rev_mps, l.max_speed_fwd_mps);
  if (std::fabs(s) > l.max_steer_rad + kQuantum)
    return Reason::make(ReasonCode::kTxRefused, "0x111 steering %.3f rad outside +-%.3f", s,
                        l.max_steer_rad);
  const double v0 = motion_sent_ ? last_.speed_mps : 0.0;
  const double s0 = motion_sent_ ? last_.steer_rad : fx.steer_meas;
  // The wheel moves at most the rate per frame from the last frame, or from where it measurably
  // is (a ramp may start from the vehicle).
  const double s_meas = fx.motion_fresh ? fx.steer_meas : s0;
  const double ds = l.max_steer_rate_radps * dt + kQuantum;
  if (s < std::min(s0, s_meas) - ds || s > std::max(s0, s_meas) + ds)
    return Reason::make(ReasonCode::kTxRefused,
                        "0x111 steering step %.3f -> %.3f rad over the rate (measured %.3f)", s0, s,
                        s_meas);
  const State st = ctx.state;
  const bool engaged = st == State::kActive || st == State::kDegraded;
  const bool stopping = st == State::kControlledStop || st == State::kFault;
  if (!engaged && !stopping) {
    if (v != 0.0)
      return Reason::make(ReasonCode::kTxRefused, "0x111 speed %.3f m/s in state %s", v,
                          to_string(st));
    return Reason{};
  }
  if (engaged && v != 0.0 && !fx.can_mode)
    return Reason::make(ReasonCode::kTxRefused,
                        "0x111 speed %.3f m/s while the vehicle is not in CAN mode", v);
  if (v * v0 < 0.0) {  // through zero in one frame
    if (stopping)
      return Reason::make(ReasonCode::kTxRefused, "0x111 reverses %.3f -> %.3f m/s during a stop",
                          v0, v);
    if (std::fabs(v - v0) > std::max(l.max_accel_mps2, l.max_decel_mps2) * dt + 2 * kQuantum)
      return Reason::make(ReasonCode::kTxRefused,
                          "0x111 reversal %.3f -> %.3f m/s over the acceleration limit", v0, v);
    return Reason{};
  }
  // The measured speed along the direction of travel (v and v0 share a sign here, or one of them
  // is zero); zero when stale or when the vehicle rolls the other way.
  const double along = std::copysign(1.0, v + v0) * fx.v_meas;
  const double meas = fx.motion_fresh ? std::max(0.0, along) : 0.0;
  const double mag = std::fabs(v), mag0 = std::fabs(v0);
  const double a_up = engaged ? l.max_accel_mps2 : 0.0;
  const double a_down = engaged ? l.max_decel_mps2 : l.stop_decel_mps2;
  const double hi = std::max(mag0, engaged ? meas : 0.0) + a_up * dt + (engaged ? 2 : 1) * kQuantum;
  const double lo = std::min(mag0, fx.motion_fresh ? meas : mag0) - a_down * dt - 2 * kQuantum;
  if (mag > hi)
    return Reason::make(ReasonCode::kTxRefused,
                        "0x111 speed %.3f m/s rises over the limit (last %.3f, measured %.3f)", v,
                        v0, fx.v_meas);
  if (mag < lo)
    return Reason::make(ReasonCode::kTxRefused,
                        "0x111 speed %.3f m/s falls over the limit (last %.3f, measured %.3f)", v,
                        v0, fx.v_meas);
  if (stopping && std::fabs(s - s0) > kQuantum)
    return Reason::make(ReasonCode::kTxRefused,
                        "0x111 steering moves %.3f -> %.3f rad during a stop", s0, s);
  return Reason{};
}

Reason TxCheck::check_enable(std::uint8_t mode, const TxContext& ctx) const {
  if (mode != hunter::kControlModeCan)
    return Reason::make(ReasonCode::kTxRefused, "0x421 mode 0x%02x (only CAN 0x01)",
                        unsigned{mode});
  if (ctx.state != State::kReady)
    return Reason::make(ReasonCode::kTxRefused, "0x421 in state %s (only ready)",
                        to_string(ctx.state));
  if (motion_sent_ && last_.speed_mps != 0.0)
    return Reason::make(ReasonCode::kTxRefused, "0x421 after a moving 0x111 (%.3f m/s)",
                        last_.speed_mps);
  if (!facts(ctx).at_rest)
    return Reason::make(ReasonCode::kTxRefused,
                        "0x421 while the vehicle is not at measured standstill");
  if (!never(last_enable_) && ctx.now - last_enable_ < cfg_.enable.retry)
    return Reason::make(ReasonCode::kTxRefused, "0x421 again after %.0f ms (retry period %.0f ms)",
                        std::chrono::duration<double, std::milli>(ctx.now - last_enable_).count(),
                        std::chrono::duration<double, std::milli>(cfg_.enable.retry).count());
  return Reason{};
}

Reason TxCheck::check_fault_clear(std::uint8_t code, const TxContext& ctx) const {
  if (code != cfg_.fault_clear.code)
    return Reason::make(ReasonCode::kTxRefused, "0x441 code 0x%02x (configured 0x%02x)",
                        unsigned{code}, unsigned{cfg_.fault_clear.code});
  if (ctx.state != State::kFault && ctx.state != State::kControlledStop)
    return Reason::make(ReasonCode::kTxRefused, "0x441 in state %s", to_string(ctx.state));
  if (!motion_sent_ || last_.speed_mps != 0.0)
    return Reason::make(ReasonCode::kTxRefused, "0x441 without a zero 0x111 before it");
  if (!facts(ctx).at_rest)
    return Reason::make(ReasonCode::kTxRefused,
                        "0x441 while the vehicle is not at measured standstill");
  if (!never(last_fault_clear_) && ctx.now - last_fault_clear_ < kFaultClearMinInterval)
    return Reason::make(
        ReasonCode::kTxRefused, "0x441 again after %.0f ms",
        std::chrono::duration<double, std::milli>(ctx.now - last_fault_clear_).count());
  return Reason{};
}

void TxCheck::sent(const bridge::CanFrame& f, MonoTime now) {
  const hunter::DecodeResult d = hunter::HunterCodec::decode_frame(f);
  if (!d.ok()) return;
  if (const auto* m = std::get_if<hunter::MotionCommand>(&*d.message)) {
    motion_sent_ = true;
    last_ = *m;
  } else if (std::holds_alternative<hunter::ControlModeCommand>(*d.message)) {
    last_enable_ = now;
  } else if (std::holds_alternative<hunter::FaultClearCommand>(*d.message)) {
    last_fault_clear_ = now;
  }
}

}  // namespace cahsor::daemon
