#include "cahsor/daemon/control_core.hpp"

#include <cmath>

#include "cahsor/bridge/can/hunter_codec.hpp"

namespace cahsor::daemon {

namespace hunter = bridge::hunter;

namespace {

// The planner's command as a request: it asks to drive while it has a waypoint to go to.
CommandRequest plan_request(const PlanCommand& p) {
  return CommandRequest{.source = CommandSource::kPlanner,
                        .stamp = p.stamp,
                        .command = Command{p.speed_mps, p.steer_rad},
                        .engage = p.waypoint >= 0 && !p.course_done};
}

}  // namespace

ControlCore::ControlCore(const SupervisorConfig& cfg, bridge::CanPort& port, Channels& ch)
    : sup_(cfg), tx_check_(cfg), port_(port), ch_(ch) {}

bool ControlCore::transmit(const bridge::CanFrame& f, MonoTime now, const TxContext& ctx) {
  const Reason why = tx_check_.check(f, ctx);
  if (why.code != ReasonCode::kNone) {
    ++counters_.tx_refused;
    tx_.refused = why;
    refused_now_ = why;
    return false;
  }
  const bridge::SendResult r = port_.send(f);
  switch (r.status) {
    case bridge::SendStatus::kOk:
      tx_.down = false;
      tx_.blocked_streak = 0;
      tx_check_.sent(f, now);
      ch_.can_tx.try_push(StampedFrame{now, f});
      return true;
    case bridge::SendStatus::kWouldBlock:
      // Queue full: this frame is lost; the next period sends a fresh one (never a backlog), and
      // the supervisor escalates a streak (CAN_TX_BLOCKED).
      ++counters_.send_would_block;
      ++tx_.blocked_streak;
      return false;
    case bridge::SendStatus::kInterfaceDown:
    case bridge::SendStatus::kError:
      ++counters_.send_failed;
      tx_.down = true;
      return false;
  }
  return false;
}

// The camera-freeze check's distance (SupervisorInputs::camera_moved_m): the measured speed over
// the time since the last tick, from the newest frame whose image changed (`changed`, this
// tick's SensorTimes::camera_changed); a speed under standstill_mps (sensor noise at rest) or not
// fresh adds nothing.
double ControlCore::camera_moved_m(MonoTime now, MonoTime changed) {
  const SupervisorConfig& c = sup_.config();
  const double v = std::fabs(vehicle_.linear_velocity_mps);
  const bool fresh =
      !never(vehicle_.motion_t) && now - vehicle_.motion_t <= c.motion_feedback_timeout;
  if (changed != camera_changed_seen_) {
    camera_changed_seen_ = changed;
    moved_m_ = 0.0;
  } else if (fresh && v >= c.standstill_mps && !never(last_tick_)) {
    moved_m_ += v * std::chrono::duration<double>(now - last_tick_).count();
  }
  last_tick_ = now;
  return moved_m_;
}

SupervisorInputs ControlCore::read_inputs(MonoTime now) {
  SupervisorInputs in;
  in.now = now;
  if (ch_.human.read(human_) == ch_.human.kContended) ++counters_.mailbox_contended;
  if (ch_.vehicle.read(vehicle_) == ch_.vehicle.kContended) ++counters_.mailbox_contended;
  // For the filters, copied only when perception (its only writer) wrote a new one (4 KB);
  // nullptr until it first wrote.
  const std::uint64_t rv = ch_.representation.version();
  if (rv != representation_version_) {
    const std::uint64_t got = ch_.representation.read(representation_);
    if (got == ch_.representation.kContended)
      ++counters_.mailbox_contended;  // the last good copy stays; retried next tick
    else
      representation_version_ = got;
  }
  in.representation_data = representation_version_ == 0 ? nullptr : &representation_;
  if (ch_.plan.read(plan_) == ch_.plan.kContended) ++counters_.mailbox_contended;
  in.human = human_request(human_);
  in.autonomy_switch = human_.autonomy;
  in.planner = plan_request(plan_);
  // The learned filter's verdict on the previous tick (it runs inside the supervisor's tick).
  if (report_ != nullptr) {
    in.filter_fault = report_->fault();
    if (report_->novelty_high()) novelty_high_t_ = now;
    in.novelty_high_t = novelty_high_t_;
  }
  in.vehicle = vehicle_;
  auto t_of = [](const std::atomic<std::int64_t>& a) {
    const std::int64_t ns = a.load(std::memory_order_acquire);
    return ns == 0 ? MonoTime{} : from_ns(ns);
  };
  in.sensors.imu = t_of(ch_.imu_t_ns);
  in.sensors.gps = t_of(ch_.gps_t_ns);
  in.sensors.camera = t_of(ch_.camera_t_ns);
  in.sensors.camera_changed = t_of(ch_.camera_changed_t_ns);
  in.camera_moved_m = camera_moved_m(now, in.sensors.camera_changed);
  in.bus_state = port_.bus_state();
  in.tx = tx_;
  in.stalled_threads = ch_.stalled.load(std::memory_order_acquire);
  in.shutdown = ch_.shutdown.load(std::memory_order_acquire);
  // A new version of a request mailbox is a new operator request (one per tick is enough).
  const std::uint64_t lcm_v = ch_.fault_clear_lcm.version();
  const std::uint64_t rc_v = ch_.fault_clear_rc.version();
  if (lcm_v != fault_clear_lcm_seen_) {
    in.fault_clear_request = FaultClearSource::kLcm;
  } else if (rc_v != fault_clear_rc_seen_) {
    in.fault_clear_request = FaultClearSource::kRc;
  }
  fault_clear_lcm_seen_ = lcm_v;
  fault_clear_rc_seen_ = rc_v;
  return in;
}

MonoTime ControlCore::tick(MonoTime now, const Clock& clock) {
  const SupervisorInputs in = read_inputs(now);
  tx_.refused = Reason{};
  refused_now_ = Reason{};
  const State before = sup_.state();
  const TickResult r = sup_.tick(in);
  const TxContext ctx{now, r.state, &in.vehicle};
  TxReport sent;
  MonoTime written{};
  if (r.send_enable) {
    const auto e = hunter::HunterCodec::encode(hunter::ControlModeCommand{hunter::kControlModeCan});
    sent.enable = transmit(e.frame, now, ctx);
    if (sent.enable) ++counters_.enable_frames;
  }
  if (r.send_fault_clear) {
    const auto e =
        hunter::HunterCodec::encode(hunter::FaultClearCommand{sup_.config().fault_clear.code});
    sent.fault_clear = transmit(e.frame, now, ctx);
    if (sent.fault_clear) ++counters_.fault_clear_frames;
  }
  if (r.send_motion) {
    sent.motion = transmit(hunter::HunterCodec::encode(r.motion).frame, now, ctx);
    if (sent.motion) {
      written = clock.now();
      ++counters_.motion_frames;
      if (counters_.first_motion_tick == 0) counters_.first_motion_tick = tick_ + 1;
    }
  }
  sup_.on_transmit(now, sent);
  ++counters_.ticks;
  ++tick_;
  ch_.state.store(static_cast<std::int8_t>(r.state), std::memory_order_relaxed);
  ch_.ticks.store(tick_, std::memory_order_relaxed);
  if (r.safe_to_exit) ch_.safe_to_exit.store(true, std::memory_order_release);

  rec_.t = now;
  rec_.tick = tick_;
  rec_.result = r;
  rec_.human = human_;
  rec_.vehicle = in.vehicle;
  rec_.state_since = sup_.state_since();
  rec_.transitions = sup_.transitions();
  rec_.previous_state = before;
  rec_.can_enabled = sup_.can_enabled();
  rec_.motion_sent = sent.motion;
  rec_.tx_refused = refused_now_;
  rec_.filter =
      report_ != nullptr && report_->decision().t == now ? report_->decision() : FilterDecision{};
  if (!ch_.ticks_ring.try_push(rec_)) ++counters_.records_dropped;
  return written;
}

bool ControlCore::send_final_zero(MonoTime now) {
  if (!sup_.can_enabled()) return false;
  const Command zero{0.0, sup_.envelope().last().steer_rad};
  const TxContext ctx{now, sup_.state(), &vehicle_};
  const bool ok = transmit(hunter::HunterCodec::encode(zero).frame, now, ctx);
  if (ok) ++counters_.motion_frames;
  return ok;
}

}  // namespace cahsor::daemon
