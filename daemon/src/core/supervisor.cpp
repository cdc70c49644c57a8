#include "cahsor/daemon/supervisor.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::daemon {

namespace {

double ms(Duration d) {
  return std::chrono::duration<double, std::milli>(d).count();
}
bool never(MonoTime t) {
  return t == MonoTime{};
}

// Stale when never received or older than the timeout; `why` says which, with the age.
bool stale(MonoTime now, MonoTime t, Duration timeout, ReasonCode code, const char* what,
           Reason& why) {
  if (never(t)) {
    why = Reason::make(code, "no %s received yet", what);
    return true;
  }
  const Duration age = now - t;
  if (age > timeout) {
    why = Reason::make(code, "%s stale: %.1f ms > %.1f ms", what, ms(age), ms(timeout));
    return true;
  }
  return false;
}

}  // namespace

const char* to_string(State s) {
  switch (s) {
    case State::kBoot:
      return "boot";
    case State::kWaitingForSensors:
      return "waiting_for_sensors";
    case State::kReady:
      return "ready";
    case State::kActive:
      return "active";
    case State::kDegraded:
      return "degraded";
    case State::kControlledStop:
      return "controlled_stop";
    case State::kFault:
      return "fault";
  }
  return "?";
}

const char* to_string(Action a) {
  switch (a) {
    case Action::kNone:
      return "none";
    case Action::kWarn:
      return "warn";
    case Action::kSpeedLimit:
      return "speed_limit";
    case Action::kControlledStop:
      return "controlled_stop";
    case Action::kFault:
      return "fault";
  }
  return "?";
}

const char* to_string(FaultClearSource s) {
  switch (s) {
    case FaultClearSource::kNone:
      return "none";
    case FaultClearSource::kLcm:
      return "LCM";
    case FaultClearSource::kRc:
      return "RC";
  }
  return "?";
}

Supervisor::Supervisor(const SupervisorConfig& config) : cfg_(config), envelope_(config.limits) {}

Action Supervisor::action_for(Flag f, const SupervisorConfig& cfg) {
  switch (f) {
    case Flag::kHumanStale:
      return Action::kControlledStop;
    case Flag::kImuStale:
      return Action::kSpeedLimit;
    case Flag::kCameraStale:
      return Action::kSpeedLimit;
    case Flag::kGpsStale:
      return cfg.gps_stale_cap_mps > 0.0 ? Action::kSpeedLimit : Action::kWarn;
    case Flag::kFeedbackLost:
      return Action::kFault;
    case Flag::kVehicleFault:
      return Action::kFault;
    case Flag::kVehicleEstop:
      return Action::kFault;
    case Flag::kBusOff:
      return Action::kFault;
    case Flag::kBusErrorPassive:
      return Action::kControlledStop;
    case Flag::kCanTxDown:
      return Action::kFault;
    case Flag::kThreadStall:
      return Action::kControlledStop;
    case Flag::kVehicleNotCanMode:
      return Action::kControlledStop;
    case Flag::kCount:
      break;
  }
  return Action::kFault;
}

Detection Supervisor::detect(const SupervisorInputs& in) const {
  Detection d;
  Reason why;
  auto set = [&](Flag f, const Reason& r) {
    d.flags |= flag_bit(f);
    d.reasons.push(r);
  };
  const MonoTime now = in.now;

  if (stale(now, in.human.t, cfg_.human_timeout, ReasonCode::kHumanStale, "human input", why)) {
    set(Flag::kHumanStale, why);
  }
  bool sensors_ok = true;
  Reason sensor_why;
  auto watch = [&](const SensorWatch& w, MonoTime t, Flag f, const char* what) {
    if (!w.enabled) return;
    if (stale(now, t, w.timeout, flag_reason(f), what, why)) {
      set(f, why);
      if (w.required && sensors_ok) {
        sensors_ok = false;
        sensor_why = why;
      }
    }
  };
  watch(cfg_.imu, in.sensors.imu, Flag::kImuStale, "IMU sample");
  watch(cfg_.gps, in.sensors.gps, Flag::kGpsStale, "GPS fix");
  watch(cfg_.camera, in.sensors.camera, Flag::kCameraStale, "camera frame");

  // Vehicle feedback: lost only once it has been seen; before that we are just waiting.
  const VehicleFeedback& v = in.vehicle;
  d.feedback_seen = !never(v.motion_t) || !never(v.system_t);
  Reason fb_why;
  const bool motion_stale = stale(now, v.motion_t, cfg_.motion_feedback_timeout,
                                  ReasonCode::kFeedbackLost, "motion feedback 0x221", fb_why);
  Reason sys_why;
  const bool system_stale = stale(now, v.system_t, cfg_.system_feedback_timeout,
                                  ReasonCode::kFeedbackLost, "system feedback 0x211", sys_why);
  // A frame that never arrived keeps us waiting (not ready); one that stopped is lost.
  const bool motion_lost = !never(v.motion_t) && motion_stale;
  const bool system_lost = !never(v.system_t) && system_stale;
  if (motion_lost || system_lost) set(Flag::kFeedbackLost, motion_lost ? fb_why : sys_why);
  if (!system_stale) {
    const unsigned bits = v.error_code & cfg_.fault_mask;
    if (v.vehicle_state == 2 || bits != 0) {
      set(Flag::kVehicleFault,
          Reason::make(ReasonCode::kVehicleFault, "vehicle state %u, error code 0x%04x",
                       unsigned{v.vehicle_state}, unsigned{v.error_code}));
    }
    if (v.vehicle_state == 1) {
      set(Flag::kVehicleEstop, Reason::make(ReasonCode::kVehicleEstop, "vehicle reports e-stop"));
    }
  }
  if (in.bus_state >= 3) {
    set(Flag::kBusOff, Reason::make(ReasonCode::kBusOff, "CAN bus-off"));
  } else if (in.bus_state == 2) {
    set(Flag::kBusErrorPassive, Reason::make(ReasonCode::kBusErrorPassive, "CAN error-passive"));
  }
  if (in.tx_down) {
    set(Flag::kCanTxDown,
        Reason::make(ReasonCode::kCanTxDown, "CAN transmit failed (interface down)"));
  }
  if (in.stalled_threads != 0) {
    set(Flag::kThreadStall,
        Reason::make(ReasonCode::kThreadStall, "critical thread stalled (mask 0x%x)",
                     unsigned{in.stalled_threads}));
  }
  if (can_enabled_ && !system_stale && v.control_mode != 1 &&
      now - first_enable_ > cfg_.mode_grace) {
    set(Flag::kVehicleNotCanMode,
        Reason::make(ReasonCode::kVehicleNotCanMode, "vehicle in control mode %u, not CAN (1)",
                     unsigned{v.control_mode}));
  }

  const bool feedback_fresh = d.feedback_seen && !motion_stale && !system_stale;
  d.required_sensors_fresh = sensors_ok;
  if (!feedback_fresh) {
    d.not_ready = d.feedback_seen
                      ? (motion_stale ? fb_why : sys_why)
                      : Reason::make(ReasonCode::kFeedbackLost, "no vehicle feedback yet");
  } else if (!sensors_ok) {
    d.not_ready = sensor_why;
  }
  return d;
}

void Supervisor::go(State s, MonoTime now, const Reason& why, TickResult& r) {
  const bool was_engaged = engaged();
  state_ = s;
  state_since_ = now;
  ++transitions_;
  last_transition_ = why;
  r.state_changed = true;
  r.transition = why;
  if (was_engaged && !engaged()) engage_armed_ = false;
  if (s != State::kFault) fault_clearing_ = false;
}

TickResult Supervisor::tick(const SupervisorInputs& in) {
  TickResult r;
  const MonoTime now = in.now;
  const Detection d = detect(in);
  r.flags = d.flags;
  r.active = d.reasons;

  // Policy: the most severe action wins; its first flag gives the reason.
  Action top = Action::kNone, top_nohuman = Action::kNone;
  Reason top_why, top_nohuman_why;
  std::size_t idx = 0;
  for (std::size_t f = 0; f < kFlagCount; ++f) {
    if ((d.flags & flag_bit(static_cast<Flag>(f))) == 0) continue;
    const Action a = action_for(static_cast<Flag>(f), cfg_);
    const Reason& why = d.reasons[idx++];
    if (a > top) top = a, top_why = why;
    if (static_cast<Flag>(f) != Flag::kHumanStale && a > top_nohuman) {
      top_nohuman = a, top_nohuman_why = why;
    }
  }
  r.action = top;

  // Degradation: representation and speed cap.
  const bool v_ok = cfg_.camera.enabled && (d.flags & flag_bit(Flag::kCameraStale)) == 0;
  const bool i_ok = cfg_.imu.enabled && (d.flags & flag_bit(Flag::kImuStale)) == 0;
  r.representation = v_ok && i_ok ? Representation::kVsi
                     : v_ok       ? Representation::kVs
                     : i_ok       ? Representation::kI
                                  : Representation::kNone;
  double cap = std::max(cfg_.limits.max_speed_fwd_mps, cfg_.limits.max_speed_rev_mps);
  if (d.flags & flag_bit(Flag::kImuStale)) cap = std::min(cap, cfg_.imu_stale_cap_mps);
  if (d.flags & flag_bit(Flag::kCameraStale)) cap = std::min(cap, cfg_.camera_stale_cap_mps);
  if ((d.flags & flag_bit(Flag::kGpsStale)) && cfg_.gps_stale_cap_mps > 0.0) {
    cap = std::min(cap, cfg_.gps_stale_cap_mps);
  }
  if ((d.flags & (flag_bit(Flag::kImuStale) | flag_bit(Flag::kCameraStale))) &&
      r.representation == Representation::kNone) {
    cap = std::min(cap, cfg_.no_representation_cap_mps);
  }
  r.speed_cap_mps = cap;

  // Rising edge of engage (panda): a release must be seen before a press counts again.
  const bool human_fresh = (d.flags & flag_bit(Flag::kHumanStale)) == 0;
  if (human_fresh && !in.human.engage) engage_armed_ = true;
  const bool edge = engage_armed_ && human_fresh && in.human.engage;
  const bool ready_ok =
      d.not_ready.code == ReasonCode::kNone && top_nohuman < Action::kControlledStop;
  const double v_meas = in.vehicle.linear_velocity_mps;
  const bool standstill =
      envelope_.last().speed_mps == 0.0 && std::fabs(v_meas) < cfg_.standstill_mps;

  switch (state_) {
    case State::kBoot:
      go(State::kWaitingForSensors, now, Reason::make(ReasonCode::kBooted, "started"), r);
      break;
    case State::kWaitingForSensors:
      if (top_nohuman == Action::kFault)
        go(State::kFault, now, top_nohuman_why, r);
      else if (ready_ok)
        go(State::kReady, now,
           Reason::make(ReasonCode::kSensorsOk, "vehicle feedback and sensors ok"), r);
      break;
    case State::kReady:
      if (top_nohuman == Action::kFault)
        go(State::kFault, now, top_nohuman_why, r);
      else if (!ready_ok)
        go(State::kWaitingForSensors, now,
           d.not_ready.code != ReasonCode::kNone ? d.not_ready : top_nohuman_why, r);
      else if (edge && top < Action::kControlledStop && !in.shutdown) {
        for (CommandFilter* f : filters_)
          f->reset(envelope_.last());
        engage_armed_ = false;
        go(top == Action::kSpeedLimit ? State::kDegraded : State::kActive, now,
           Reason::make(ReasonCode::kEngageEdge, "engaged (rising edge)"), r);
      }
      break;
    case State::kActive:
    case State::kDegraded:
      if (top == Action::kFault)
        go(State::kFault, now, top_why, r);
      else if (in.shutdown)
        go(State::kControlledStop, now, Reason::make(ReasonCode::kShutdown, "daemon stopping"), r);
      else if (top >= Action::kControlledStop)
        go(State::kControlledStop, now, top_why, r);
      else if (!in.human.engage)
        go(State::kControlledStop, now, Reason::make(ReasonCode::kDisengage, "engage released"), r);
      else if (top == Action::kSpeedLimit && state_ == State::kActive)
        go(State::kDegraded, now, top_why, r);
      else if (top < Action::kSpeedLimit && state_ == State::kDegraded)
        go(State::kActive, now, Reason::make(ReasonCode::kRecovered, "degradation cleared"), r);
      break;
    case State::kControlledStop:
      if (top_nohuman == Action::kFault)
        go(State::kFault, now, top_nohuman_why, r);
      else if (standstill) {
        const Reason why = Reason::make(ReasonCode::kStopComplete, "standstill (%.3f m/s)", v_meas);
        go(ready_ok ? State::kReady : State::kWaitingForSensors, now, why, r);
      }
      break;
    case State::kFault:
      if (top_nohuman == Action::kFault) {
        fault_clearing_ = false;
      } else if (!fault_clearing_) {
        fault_clearing_ = true;
        fault_clear_since_ = now;
      } else if (now - fault_clear_since_ >= cfg_.fault_clear_hold && standstill) {
        go(State::kWaitingForSensors, now,
           Reason::make(ReasonCode::kRecovered, "faults clear for %.0f ms",
                        ms(now - fault_clear_since_)),
           r);
      }
      break;
  }
  r.state = state_;
  operator_fault_clear(in, d, standstill, r);

  // --- CAN output ---
  // Re-enable CAN mode (the vehicle dropped to standby, e.g. after RC use) in every state but
  // FAULT: in standby the vehicle ignores 0x111, so this only lets our zero commands hold it.
  const bool healthy_state = state_ != State::kFault && state_ != State::kBoot;
  if (!can_enabled_ && state_ == State::kReady) {
    can_enabled_ = true;
    r.send_enable = true;
    enable_sent_ = first_enable_ = now;
  } else if (can_enabled_ && healthy_state && !never(in.vehicle.system_t) &&
             in.vehicle.control_mode != 1 && now - enable_sent_ >= cfg_.enable_retry) {
    r.send_enable = true;
    enable_sent_ = now;
  }
  if (!can_enabled_) return r;  // silent until configured and healthy

  FilterContext ctx;
  ctx.now = now;
  ctx.dt_s = cfg_.control_period_s;
  ctx.speed_cap_mps = cap;
  ctx.representation = r.representation;
  ctx.vehicle = &in.vehicle;
  Command cmd{};
  if (engaged()) {
    cmd = {in.human.speed_mps, in.human.steering_rad};
    for (CommandFilter* f : filters_)
      cmd = f->filter(cmd, ctx, r.clamps);
    cmd = envelope_.filter(cmd, ctx, r.clamps);
  } else if (state_ == State::kControlledStop || state_ == State::kFault) {
    ctx.stopping = true;
    cmd = envelope_.filter(Command{}, ctx, r.clamps);
  } else {
    // READY / WAITING after enable: hold still, centre the wheel at the rate limit.
    ctx.speed_cap_mps = 0.0;
    cmd = envelope_.filter(Command{}, ctx, r.clamps);
  }
  r.filtered = cmd;
  r.motion = cmd;
  r.send_motion = true;
  return r;
}

void Supervisor::operator_fault_clear(const SupervisorInputs& in, const Detection& d,
                                      bool standstill, TickResult& r) {
  const MonoTime now = in.now;
  const VehicleFeedback& v = in.vehicle;
  const bool vehicle_fault = (d.flags & flag_bit(Flag::kVehicleFault)) != 0;
  // The answer to a 0x441: the first 0x211 received after it.
  if (clear_pending_ && v.system_t > clear_sent_) {
    clear_pending_ = false;
    r.fault_clear = vehicle_fault ? Reason::make(ReasonCode::kFaultClearFailed,
                                                 "vehicle still reports state %u, error code "
                                                 "0x%04x after the fault clear",
                                                 unsigned{v.vehicle_state}, unsigned{v.error_code})
                                  : Reason::make(ReasonCode::kFaultClearDone,
                                                 "vehicle reports state %u, error code 0x%04x "
                                                 "after the fault clear",
                                                 unsigned{v.vehicle_state}, unsigned{v.error_code});
  }
  if (in.fault_clear_request == FaultClearSource::kNone) return;
  const char* src = to_string(in.fault_clear_request);
  auto refuse = [&](const Reason& why) {
    r.fault_clear = Reason::make(ReasonCode::kFaultClearRefused, "fault clear (%s) refused: %s",
                                 src, why.text.data());
  };
  // Causes the daemon sees itself: a 0x441 cannot help, and the vehicle's answer could not be
  // trusted (or not be heard).
  constexpr std::uint64_t kBlocking =
      flag_bit(Flag::kFeedbackLost) | flag_bit(Flag::kVehicleEstop) | flag_bit(Flag::kBusOff) |
      flag_bit(Flag::kBusErrorPassive) | flag_bit(Flag::kCanTxDown) | flag_bit(Flag::kThreadStall);
  const bool feedback_fresh =
      !never(v.system_t) && now - v.system_t <= cfg_.system_feedback_timeout &&
      !never(v.motion_t) && now - v.motion_t <= cfg_.motion_feedback_timeout;
  if (state_ != State::kFault && state_ != State::kControlledStop) {
    refuse(Reason::make(ReasonCode::kFaultClearRefused,
                        "state %s (only in fault or controlled stop)", to_string(state_)));
  } else if (clear_pending_ && now - clear_sent_ < cfg_.fault_clear_retry) {
    refuse(Reason::make(ReasonCode::kFaultClearRefused,
                        "the previous fault clear (%.0f ms ago) has no answer yet",
                        ms(now - clear_sent_)));
  } else if (!feedback_fresh) {
    refuse(Reason::make(ReasonCode::kFaultClearRefused, "vehicle feedback is not fresh"));
  } else if (!standstill) {
    refuse(Reason::make(ReasonCode::kFaultClearRefused,
                        "vehicle moving (%.3f m/s, command %.3f m/s)", v.linear_velocity_mps,
                        envelope_.last().speed_mps));
  } else if (d.flags & kBlocking) {
    Reason cause;
    std::size_t idx = 0;
    for (std::size_t f = 0; f < kFlagCount; ++f) {
      if ((d.flags & flag_bit(static_cast<Flag>(f))) == 0) continue;
      if ((kBlocking & flag_bit(static_cast<Flag>(f))) != 0 && cause.code == ReasonCode::kNone)
        cause = d.reasons[idx];
      ++idx;
    }
    refuse(Reason::make(ReasonCode::kFaultClearRefused, "fault cause still present: %s",
                        cause.text.data()));
  } else if (v.error_code == 0 && v.vehicle_state == 0) {
    refuse(Reason::make(ReasonCode::kFaultClearRefused, "vehicle reports no fault to clear"));
  } else {
    r.send_fault_clear = true;
    r.fault_clear_code = cfg_.fault_clear_code;
    clear_pending_ = true;
    clear_sent_ = now;
    r.fault_clear = Reason::make(ReasonCode::kFaultClearSent,
                                 "fault clear (%s): 0x441 code 0x%02x at standstill, vehicle state "
                                 "%u, error code 0x%04x",
                                 src, unsigned{cfg_.fault_clear_code}, unsigned{v.vehicle_state},
                                 unsigned{v.error_code});
  }
}

}  // namespace cahsor::daemon
