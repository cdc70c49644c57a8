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
    case State::Boot:
      return "boot";
    case State::WaitingForSensors:
      return "waiting_for_sensors";
    case State::Ready:
      return "ready";
    case State::Active:
      return "active";
    case State::Degraded:
      return "degraded";
    case State::ControlledStop:
      return "controlled_stop";
    case State::Fault:
      return "fault";
  }
  return "?";
}

const char* to_string(Action a) {
  switch (a) {
    case Action::None:
      return "none";
    case Action::Warn:
      return "warn";
    case Action::SpeedLimit:
      return "speed_limit";
    case Action::ControlledStop:
      return "controlled_stop";
    case Action::Fault:
      return "fault";
  }
  return "?";
}

const char* to_string(FaultClearSource s) {
  switch (s) {
    case FaultClearSource::None:
      return "none";
    case FaultClearSource::Lcm:
      return "LCM";
    case FaultClearSource::Rc:
      return "RC";
  }
  return "?";
}

Supervisor::Supervisor(const SupervisorConfig& config) : cfg_(config), envelope_(config.limits) {}

Action Supervisor::action_for(Flag f, const SupervisorConfig& cfg) {
  switch (f) {
    case Flag::HumanStale:
      return Action::ControlledStop;
    case Flag::ImuStale:
      return Action::SpeedLimit;
    case Flag::CameraStale:
      return Action::SpeedLimit;
    case Flag::GpsStale:
      return cfg.gps_stale_cap_mps > 0.0 ? Action::SpeedLimit : Action::Warn;
    case Flag::FeedbackLost:
      return Action::Fault;
    case Flag::VehicleFault:
      return Action::Fault;
    case Flag::VehicleEstop:
      return Action::Fault;
    case Flag::BusOff:
      return Action::Fault;
    case Flag::BusErrorPassive:
      return Action::ControlledStop;
    case Flag::CanTxDown:
      return Action::Fault;
    case Flag::ThreadStall:
      return Action::ControlledStop;
    case Flag::VehicleNotCanMode:
      return Action::ControlledStop;
    case Flag::kCount:
      break;
  }
  return Action::Fault;
}

Detection Supervisor::detect(const SupervisorInputs& in) const {
  Detection d;
  Reason why;
  auto set = [&](Flag f, const Reason& r) {
    d.flags |= flag_bit(f);
    d.reasons.push(r);
  };
  const MonoTime now = in.now;

  if (stale(now, in.human.t, cfg_.human_timeout, ReasonCode::HumanStale, "human input", why)) {
    set(Flag::HumanStale, why);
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
  watch(cfg_.imu, in.sensors.imu, Flag::ImuStale, "IMU sample");
  watch(cfg_.gps, in.sensors.gps, Flag::GpsStale, "GPS fix");
  watch(cfg_.camera, in.sensors.camera, Flag::CameraStale, "camera frame");

  // Vehicle feedback: lost only once it has been seen; before that we are just waiting.
  const VehicleFeedback& v = in.vehicle;
  d.feedback_seen = !never(v.motion_t) || !never(v.system_t);
  Reason fb_why;
  const bool motion_stale = stale(now, v.motion_t, cfg_.motion_feedback_timeout,
                                  ReasonCode::FeedbackLost, "motion feedback 0x221", fb_why);
  Reason sys_why;
  const bool system_stale = stale(now, v.system_t, cfg_.system_feedback_timeout,
                                  ReasonCode::FeedbackLost, "system feedback 0x211", sys_why);
  // A frame that never arrived keeps us waiting (not ready); one that stopped is lost.
  const bool motion_lost = !never(v.motion_t) && motion_stale;
  const bool system_lost = !never(v.system_t) && system_stale;
  if (motion_lost || system_lost) set(Flag::FeedbackLost, motion_lost ? fb_why : sys_why);
  if (!system_stale) {
    const unsigned bits = v.error_code & cfg_.fault_mask;
    if (v.vehicle_state == 2 || bits != 0) {
      set(Flag::VehicleFault,
          Reason::make(ReasonCode::VehicleFault, "vehicle state %u, error code 0x%04x",
                       unsigned{v.vehicle_state}, unsigned{v.error_code}));
    }
    if (v.vehicle_state == 1) {
      set(Flag::VehicleEstop, Reason::make(ReasonCode::VehicleEstop, "vehicle reports e-stop"));
    }
  }
  if (in.bus_state >= 3) {
    set(Flag::BusOff, Reason::make(ReasonCode::BusOff, "CAN bus-off"));
  } else if (in.bus_state == 2) {
    set(Flag::BusErrorPassive, Reason::make(ReasonCode::BusErrorPassive, "CAN error-passive"));
  }
  if (in.tx_down) {
    set(Flag::CanTxDown,
        Reason::make(ReasonCode::CanTxDown, "CAN transmit failed (interface down)"));
  }
  if (in.stalled_threads != 0) {
    set(Flag::ThreadStall,
        Reason::make(ReasonCode::ThreadStall, "critical thread stalled (mask 0x%x)",
                     unsigned{in.stalled_threads}));
  }
  if (can_enabled_ && !system_stale && v.control_mode != 1 &&
      now - first_enable_ > cfg_.mode_grace) {
    set(Flag::VehicleNotCanMode,
        Reason::make(ReasonCode::VehicleNotCanMode, "vehicle in control mode %u, not CAN (1)",
                     unsigned{v.control_mode}));
  }

  const bool feedback_fresh = d.feedback_seen && !motion_stale && !system_stale;
  d.required_sensors_fresh = sensors_ok;
  if (!feedback_fresh) {
    d.not_ready = d.feedback_seen
                      ? (motion_stale ? fb_why : sys_why)
                      : Reason::make(ReasonCode::FeedbackLost, "no vehicle feedback yet");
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
  if (s != State::Fault) fault_clearing_ = false;
}

TickResult Supervisor::tick(const SupervisorInputs& in) {
  TickResult r;
  const MonoTime now = in.now;
  const Detection d = detect(in);
  r.flags = d.flags;
  r.active = d.reasons;

  // Policy: the most severe action wins; its first flag gives the reason.
  Action top = Action::None, top_nohuman = Action::None;
  Reason top_why, top_nohuman_why;
  std::size_t idx = 0;
  for (std::size_t f = 0; f < kFlagCount; ++f) {
    if ((d.flags & flag_bit(static_cast<Flag>(f))) == 0) continue;
    const Action a = action_for(static_cast<Flag>(f), cfg_);
    const Reason& why = d.reasons[idx++];
    if (a > top) top = a, top_why = why;
    if (static_cast<Flag>(f) != Flag::HumanStale && a > top_nohuman) {
      top_nohuman = a, top_nohuman_why = why;
    }
  }
  r.action = top;

  // Degradation: representation and speed cap.
  const bool v_ok = cfg_.camera.enabled && (d.flags & flag_bit(Flag::CameraStale)) == 0;
  const bool i_ok = cfg_.imu.enabled && (d.flags & flag_bit(Flag::ImuStale)) == 0;
  r.representation = v_ok && i_ok ? Representation::Vsi
                     : v_ok       ? Representation::Vs
                     : i_ok       ? Representation::I
                                  : Representation::None;
  double cap = std::max(cfg_.limits.max_speed_fwd_mps, cfg_.limits.max_speed_rev_mps);
  if (d.flags & flag_bit(Flag::ImuStale)) cap = std::min(cap, cfg_.imu_stale_cap_mps);
  if (d.flags & flag_bit(Flag::CameraStale)) cap = std::min(cap, cfg_.camera_stale_cap_mps);
  if ((d.flags & flag_bit(Flag::GpsStale)) && cfg_.gps_stale_cap_mps > 0.0) {
    cap = std::min(cap, cfg_.gps_stale_cap_mps);
  }
  if ((d.flags & (flag_bit(Flag::ImuStale) | flag_bit(Flag::CameraStale))) &&
      r.representation == Representation::None) {
    cap = std::min(cap, cfg_.no_representation_cap_mps);
  }
  r.speed_cap_mps = cap;

  // Rising edge of engage (panda): a release must be seen before a press counts again.
  const bool human_fresh = (d.flags & flag_bit(Flag::HumanStale)) == 0;
  if (human_fresh && !in.human.engage) engage_armed_ = true;
  const bool edge = engage_armed_ && human_fresh && in.human.engage;
  const bool ready_ok =
      d.not_ready.code == ReasonCode::None && top_nohuman < Action::ControlledStop;
  const double v_meas = in.vehicle.linear_velocity_mps;
  const bool standstill =
      envelope_.last().speed_mps == 0.0 && std::fabs(v_meas) < cfg_.standstill_mps;

  switch (state_) {
    case State::Boot:
      go(State::WaitingForSensors, now, Reason::make(ReasonCode::Booted, "started"), r);
      break;
    case State::WaitingForSensors:
      if (top_nohuman == Action::Fault)
        go(State::Fault, now, top_nohuman_why, r);
      else if (ready_ok)
        go(State::Ready, now,
           Reason::make(ReasonCode::SensorsOk, "vehicle feedback and sensors ok"), r);
      break;
    case State::Ready:
      if (top_nohuman == Action::Fault)
        go(State::Fault, now, top_nohuman_why, r);
      else if (!ready_ok)
        go(State::WaitingForSensors, now,
           d.not_ready.code != ReasonCode::None ? d.not_ready : top_nohuman_why, r);
      else if (edge && top < Action::ControlledStop && !in.shutdown) {
        for (CommandFilter* f : filters_)
          f->reset(envelope_.last());
        engage_armed_ = false;
        go(top == Action::SpeedLimit ? State::Degraded : State::Active, now,
           Reason::make(ReasonCode::EngageEdge, "engaged (rising edge)"), r);
      }
      break;
    case State::Active:
    case State::Degraded:
      if (top == Action::Fault)
        go(State::Fault, now, top_why, r);
      else if (in.shutdown)
        go(State::ControlledStop, now, Reason::make(ReasonCode::Shutdown, "daemon stopping"), r);
      else if (top >= Action::ControlledStop)
        go(State::ControlledStop, now, top_why, r);
      else if (!in.human.engage)
        go(State::ControlledStop, now, Reason::make(ReasonCode::Disengage, "engage released"), r);
      else if (top == Action::SpeedLimit && state_ == State::Active)
        go(State::Degraded, now, top_why, r);
      else if (top < Action::SpeedLimit && state_ == State::Degraded)
        go(State::Active, now, Reason::make(ReasonCode::Recovered, "degradation cleared"), r);
      break;
    case State::ControlledStop:
      if (top_nohuman == Action::Fault)
        go(State::Fault, now, top_nohuman_why, r);
      else if (standstill) {
        const Reason why = Reason::make(ReasonCode::StopComplete, "standstill (%.3f m/s)", v_meas);
        go(ready_ok ? State::Ready : State::WaitingForSensors, now, why, r);
      }
      break;
    case State::Fault:
      if (top_nohuman == Action::Fault) {
        fault_clearing_ = false;
      } else if (!fault_clearing_) {
        fault_clearing_ = true;
        fault_clear_since_ = now;
      } else if (now - fault_clear_since_ >= cfg_.fault_clear_hold && standstill) {
        go(State::WaitingForSensors, now,
           Reason::make(ReasonCode::Recovered, "faults clear for %.0f ms",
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
  const bool healthy_state = state_ != State::Fault && state_ != State::Boot;
  if (!can_enabled_ && state_ == State::Ready) {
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
  } else if (state_ == State::ControlledStop || state_ == State::Fault) {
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
  const bool vehicle_fault = (d.flags & flag_bit(Flag::VehicleFault)) != 0;
  // The answer to a 0x441: the first 0x211 received after it.
  if (clear_pending_ && v.system_t > clear_sent_) {
    clear_pending_ = false;
    r.fault_clear = vehicle_fault ? Reason::make(ReasonCode::FaultClearFailed,
                                                 "vehicle still reports state %u, error code "
                                                 "0x%04x after the fault clear",
                                                 unsigned{v.vehicle_state}, unsigned{v.error_code})
                                  : Reason::make(ReasonCode::FaultClearDone,
                                                 "vehicle reports state %u, error code 0x%04x "
                                                 "after the fault clear",
                                                 unsigned{v.vehicle_state}, unsigned{v.error_code});
  }
  if (in.fault_clear_request == FaultClearSource::None) return;
  const char* src = to_string(in.fault_clear_request);
  auto refuse = [&](const Reason& why) {
    r.fault_clear = Reason::make(ReasonCode::FaultClearRefused, "fault clear (%s) refused: %s", src,
                                 why.text.data());
  };
  // Causes the daemon sees itself: a 0x441 cannot help, and the vehicle's answer could not be
  // trusted (or not be heard).
  constexpr std::uint64_t kBlocking = flag_bit(Flag::FeedbackLost) | flag_bit(Flag::VehicleEstop) |
                                      flag_bit(Flag::BusOff) | flag_bit(Flag::BusErrorPassive) |
                                      flag_bit(Flag::CanTxDown) | flag_bit(Flag::ThreadStall);
  const bool feedback_fresh =
      !never(v.system_t) && now - v.system_t <= cfg_.system_feedback_timeout &&
      !never(v.motion_t) && now - v.motion_t <= cfg_.motion_feedback_timeout;
  if (state_ != State::Fault && state_ != State::ControlledStop) {
    refuse(Reason::make(ReasonCode::FaultClearRefused,
                        "state %s (only in fault or controlled stop)", to_string(state_)));
  } else if (clear_pending_ && now - clear_sent_ < cfg_.fault_clear_retry) {
    refuse(Reason::make(ReasonCode::FaultClearRefused,
                        "the previous fault clear (%.0f ms ago) has no answer yet",
                        ms(now - clear_sent_)));
  } else if (!feedback_fresh) {
    refuse(Reason::make(ReasonCode::FaultClearRefused, "vehicle feedback is not fresh"));
  } else if (!standstill) {
    refuse(Reason::make(ReasonCode::FaultClearRefused,
                        "vehicle moving (%.3f m/s, command %.3f m/s)", v.linear_velocity_mps,
                        envelope_.last().speed_mps));
  } else if (d.flags & kBlocking) {
    Reason cause;
    std::size_t idx = 0;
    for (std::size_t f = 0; f < kFlagCount; ++f) {
      if ((d.flags & flag_bit(static_cast<Flag>(f))) == 0) continue;
      if ((kBlocking & flag_bit(static_cast<Flag>(f))) != 0 && cause.code == ReasonCode::None)
        cause = d.reasons[idx];
      ++idx;
    }
    refuse(Reason::make(ReasonCode::FaultClearRefused, "fault cause still present: %s",
                        cause.text.data()));
  } else if (v.error_code == 0 && v.vehicle_state == 0) {
    refuse(Reason::make(ReasonCode::FaultClearRefused, "vehicle reports no fault to clear"));
  } else {
    r.send_fault_clear = true;
    r.fault_clear_code = cfg_.fault_clear_code;
    clear_pending_ = true;
    clear_sent_ = now;
    r.fault_clear = Reason::make(ReasonCode::FaultClearSent,
                                 "fault clear (%s): 0x441 code 0x%02x at standstill, vehicle state "
                                 "%u, error code 0x%04x",
                                 src, unsigned{cfg_.fault_clear_code}, unsigned{v.vehicle_state},
                                 unsigned{v.error_code});
  }
}

}  // namespace cahsor::daemon
