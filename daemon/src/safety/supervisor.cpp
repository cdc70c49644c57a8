#include "cahsor/daemon/supervisor.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::daemon {

namespace hunter = bridge::hunter;

namespace {

// Stale when never received or older than the timeout; `why` says which, with the age.
bool stale(MonoTime now, MonoTime t, Duration timeout, ReasonCode code, const char* what,
           Reason& why) {
  if (never(t)) {
    why = Reason::make(code, "no %s received yet", what);
    return true;
  }
  const Duration age = now - t;
  if (age > timeout) {
    why = Reason::make(code, "%s stale: %.1f ms > %.1f ms", what, to_ms(age), to_ms(timeout));
    return true;
  }
  return false;
}

bool fresh(MonoTime now, MonoTime t, Duration timeout) {
  return !never(t) && now - t <= timeout;
}

// Every flag's reason carries the flag's own code (the policy and the telemetry rely on it).
void set(Detection& d, Flag f, Reason r) {
  r.code = flag_reason(f);
  d.flags |= flag_bit(f);
  d.reasons.push(r);
}

}  // namespace

const char* to_string(CountFault f) {
  switch (f) {
    case CountFault::kNone:
      return "ok";
    case CountFault::kRepeated:
      return "repeated";
    case CountFault::kJumped:
      return "jumped";
  }
  return "?";
}

const char* to_string(CommandSource s) {
  switch (s) {
    case CommandSource::kNone:
      return "none";
    case CommandSource::kHuman:
      return "human";
    case CommandSource::kPlanner:
      return "planner";
  }
  return "?";
}

CommandRequest human_request(const HumanCommand& h) {
  return CommandRequest{.source = CommandSource::kHuman,
                        .stamp = h.stamp,
                        .command = Command{h.speed_mps, h.steer_rad},
                        .engage = h.enabled};
}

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

// The most severe action of the tick, and the same without the human's staleness (READY and the
// stops do not need a human).
struct Supervisor::Policy {
  Action top = Action::kNone;
  Reason top_why;
  Action top_nohuman = Action::kNone;
  Reason top_nohuman_why;
};

// What the vehicle does, as measured.
struct Supervisor::Motion {
  double v_meas;
  bool fresh;    // 0x221 within its timeout
  bool at_rest;  // fresh and |v| under standstill_mps
  bool stopped;  // at rest with a zero command (the last one that went out)
};

Supervisor::Supervisor(const SupervisorConfig& config)
    : cfg_(config),
      envelope_(config.limits),
      enable_(config.enable),
      fault_clear_(config.fault_clear) {}

Action Supervisor::action_for(Flag f, const SupervisorConfig& cfg) {
  switch (f) {
    case Flag::kHumanStale:
    case Flag::kBusErrorPassive:
    case Flag::kThreadStall:
    case Flag::kRcOverride:
    case Flag::kPlannerStale:
      return Action::kControlledStop;
    case Flag::kImuStale:
    case Flag::kCameraStale:
    case Flag::kFilterFault:
    case Flag::kUnknownTerrain:
      return Action::kSpeedLimit;
    case Flag::kGpsStale:
      return cfg.gps_stale_cap_mps > 0.0 ? Action::kSpeedLimit : Action::kWarn;
    case Flag::kVehicleNotCanMode:
      return Action::kWarn;
    case Flag::kDriverFault:
      return cfg.driver_fault_action;
    case Flag::kBmsAlarm:
      return cfg.bms_alarm_action;
    case Flag::kFeedbackLost:
    case Flag::kVehicleFault:
    case Flag::kVehicleEstop:
    case Flag::kBusOff:
    case Flag::kCanTxDown:
    case Flag::kForeignCommander:
    case Flag::kCanTxBlocked:
    case Flag::kTxRefused:
    case Flag::kCount:
      break;
  }
  return Action::kFault;
}

// ------------------------------------------------------------------------------ detection

void Supervisor::detect_human(const SupervisorInputs& in, Detection& d) const {
  const VehicleFeedback& v = in.vehicle;
  const bool rc = cfg_.human_source == HumanSource::kRc;
  Reason why;
  if (stale(in.now, in.human.stamp, cfg_.human_timeout, ReasonCode::kHumanStale, "human input",
            why)) {
    // A receiver repeating its frame keeps 0x241 arriving; only advancing counts refresh it.
    const CountHealth& c = v.rc_count;
    if (rc && fresh(in.now, c.last_bad_t, cfg_.human_timeout)) {
      why = Reason::make(ReasonCode::kHumanStale, "RC 0x241 rolling count %s at %u: %s",
                         to_string(c.last_fault), unsigned{c.last_count}, why.text.data());
    }
    set(d, Flag::kHumanStale, why);
  } else if (rc && fresh(in.now, v.system_t, cfg_.system_feedback_timeout) &&
             (v.error_code & hunter::kSeErrRcCommLost) != 0) {
    set(d, Flag::kHumanStale,
        Reason::make(ReasonCode::kHumanStale, "RC link lost (0x211 error code 0x%04x)",
                     unsigned{v.error_code}));
  }
}

// `why` names the first required sensor that is not fresh (code None when all are).
void Supervisor::detect_sensors(const SupervisorInputs& in, Detection& d, Reason& why) const {
  auto watch = [&](const SensorWatch& w, MonoTime t, Flag f, const char* what) {
    Reason r;
    if (!w.enabled || !stale(in.now, t, w.timeout, flag_reason(f), what, r)) return;
    set(d, f, r);
    if (w.required && why.code == ReasonCode::kNone) why = r;
  };
  watch(cfg_.imu, in.sensors.imu, Flag::kImuStale, "IMU sample");
  watch(cfg_.gps, in.sensors.gps, Flag::kGpsStale, "GPS fix");
  watch(cfg_.camera, in.sensors.camera, Flag::kCameraStale, "camera frame");
  // A frozen image needs a moving vehicle, so it never holds back READY (`why`).
  Reason frozen;
  if (!d.has(Flag::kCameraStale) && camera_frozen(in, frozen)) set(d, Flag::kCameraStale, frozen);
}

// Frames keep coming but their image is older than camera_freeze.timeout and the vehicle has
// driven camera_freeze.min_distance_m since it changed: a standstill of any length does not
// count. (Before its first frame the camera is stale by `watch`; that frame resets the distance.)
bool Supervisor::camera_frozen(const SupervisorInputs& in, Reason& why) const {
  const CameraFreezeWatch& w = cfg_.camera_freeze;
  if (!cfg_.camera.enabled || w.timeout <= Duration::zero()) return false;
  const Duration age = in.now - in.sensors.camera_changed;
  if (age <= w.timeout || in.camera_moved_m < w.min_distance_m) return false;
  why = Reason::make(ReasonCode::kCameraStale,
                     "camera image unchanged for %.1f ms > %.1f ms over %.2f m driven", to_ms(age),
                     to_ms(w.timeout), in.camera_moved_m);
  return true;
}

// Vehicle feedback: lost only once it has been seen; before that we are just waiting.
void Supervisor::detect_feedback(const SupervisorInputs& in, Detection& d) const {
  const VehicleFeedback& v = in.vehicle;
  d.feedback_seen = !never(v.motion_t) || !never(v.system_t);
  Reason motion_why, system_why;
  const bool motion_stale = stale(in.now, v.motion_t, cfg_.motion_feedback_timeout,
                                  ReasonCode::kFeedbackLost, "motion feedback 0x221", motion_why);
  const bool system_stale = stale(in.now, v.system_t, cfg_.system_feedback_timeout,
                                  ReasonCode::kFeedbackLost, "system feedback 0x211", system_why);
  if (system_stale && fresh(in.now, v.system_count.last_bad_t, cfg_.system_feedback_timeout)) {
    system_why = Reason::make(ReasonCode::kFeedbackLost, "0x211 rolling count %s at %u: %s",
                              to_string(v.system_count.last_fault),
                              unsigned{v.system_count.last_count}, system_why.text.data());
  }
  // A frame that never arrived keeps us waiting (not ready); one that stopped is lost.
  const bool motion_lost = !never(v.motion_t) && motion_stale;
  const bool system_lost = !never(v.system_t) && system_stale;
  if (motion_lost || system_lost)
    set(d, Flag::kFeedbackLost, motion_lost ? motion_why : system_why);
  if (!d.feedback_seen) {
    d.not_ready = Reason::make(ReasonCode::kFeedbackLost, "no vehicle feedback yet");
  } else if (motion_stale || system_stale) {
    d.not_ready = motion_stale ? motion_why : system_why;
  }
}

// What the vehicle reports about itself (0x211, 0x261..0x263, 0x362), while 0x211 is fresh.
void Supervisor::detect_vehicle(const SupervisorInputs& in, Detection& d) const {
  const VehicleFeedback& v = in.vehicle;
  if (!fresh(in.now, v.system_t, cfg_.system_feedback_timeout)) return;
  const unsigned bits = v.error_code & cfg_.fault_mask;
  const bool bad_state = v.vehicle_state == hunter::VehicleState::kException ||
                         v.vehicle_state == hunter::VehicleState::kUnknown;
  if (bad_state || bits != 0) {
    set(d, Flag::kVehicleFault,
        Reason::make(ReasonCode::kVehicleFault, "vehicle state %s (0x%02x), error code 0x%04x",
                     hunter::to_string(v.vehicle_state), unsigned{v.vehicle_state_raw},
                     unsigned{v.error_code}));
  }
  if (v.vehicle_state == hunter::VehicleState::kEStop) {
    set(d, Flag::kVehicleEstop, Reason::make(ReasonCode::kVehicleEstop, "vehicle reports e-stop"));
  }
  if (enable_.talking() && v.control_mode != hunter::ControlMode::kCan) {
    if (engaged()) {
      set(d, Flag::kRcOverride,
          Reason::make(ReasonCode::kRcOverride, "vehicle left CAN mode (%s, 0x%02x) while engaged",
                       hunter::to_string(v.control_mode), unsigned{v.control_mode_raw}));
    } else if (in.now - enable_.first_decided() > cfg_.mode_grace) {
      set(d, Flag::kVehicleNotCanMode,
          Reason::make(ReasonCode::kVehicleNotCanMode, "vehicle in %s mode (0x%02x), not CAN",
                       hunter::to_string(v.control_mode), unsigned{v.control_mode_raw}));
    }
  }
  const auto& drivers = v.driver_state;
  const auto faulty = std::find_if(drivers.begin(), drivers.end(), [&](std::uint8_t s) {
    return (s & cfg_.driver_fault_mask) != 0;
  });
  if (faulty != drivers.end()) {
    const unsigned bad = *faulty & cfg_.driver_fault_mask;
    set(d, Flag::kDriverFault,
        Reason::make(ReasonCode::kDriverFault, "motor driver %td state 0x%02x (fault bits 0x%02x)",
                     faulty - drivers.begin() + 1, unsigned{*faulty}, bad));
  }
  if (v.bms.alarm1 != 0 || v.bms.alarm2 != 0) {
    set(d, Flag::kBmsAlarm,
        Reason::make(ReasonCode::kBmsAlarm, "BMS alarm bits 0x%02x 0x%02x", unsigned{v.bms.alarm1},
                     unsigned{v.bms.alarm2}));
  }
}

// The bus and our own transmit side.
void Supervisor::detect_can(const SupervisorInputs& in, Detection& d) const {
  if (in.bus_state == bridge::BusState::kBusOff) {
    set(d, Flag::kBusOff, Reason::make(ReasonCode::kBusOff, "CAN bus-off"));
  } else if (in.bus_state == bridge::BusState::kErrorPassive) {
    set(d, Flag::kBusErrorPassive, Reason::make(ReasonCode::kBusErrorPassive, "CAN error-passive"));
  }
  if (in.tx.down) {
    set(d, Flag::kCanTxDown,
        Reason::make(ReasonCode::kCanTxDown, "CAN transmit failed (interface down)"));
  }
  if (in.stalled_threads != 0) {
    set(d, Flag::kThreadStall,
        Reason::make(ReasonCode::kThreadStall, "critical thread stalled (mask 0x%x)",
                     unsigned{in.stalled_threads}));
  }
  const VehicleFeedback& v = in.vehicle;
  if (fresh(in.now, v.foreign_command_t, cfg_.foreign_command_hold)) {
    set(d, Flag::kForeignCommander,
        Reason::make(
            ReasonCode::kForeignCommander, "0x%03x from another node on the bus (%llu such frames)",
            unsigned{v.foreign_command_id}, static_cast<unsigned long long>(v.foreign_commands)));
  }
  if (in.tx.blocked_streak >= cfg_.tx_block_limit) {
    set(d, Flag::kCanTxBlocked,
        Reason::make(ReasonCode::kCanTxBlocked, "%u frames in a row not sent (transmit queue full)",
                     unsigned{in.tx.blocked_streak}));
  }
  if (in.tx.refused.code != ReasonCode::kNone) set(d, Flag::kTxRefused, in.tx.refused);
}

// The learned parts: the filter's health and the terrain's novelty (both reported by the filter),
// and the planner while it drives.
void Supervisor::detect_learned(const SupervisorInputs& in, Detection& d) const {
  if (in.filter_fault.code != ReasonCode::kNone) set(d, Flag::kFilterFault, in.filter_fault);
  if (fresh(in.now, in.novelty_high_t, cfg_.unknown_terrain_hold)) {
    set(d, Flag::kUnknownTerrain,
        Reason::make(ReasonCode::kUnknownTerrain, "terrain novelty high: cap %.2f m/s",
                     cfg_.unknown_terrain_cap_mps));
  }
  Reason why;
  if (autonomous_ && stale(in.now, in.planner.stamp, cfg_.planner_timeout,
                           ReasonCode::kPlannerStale, "planner command", why)) {
    set(d, Flag::kPlannerStale, why);
  }
}

Detection Supervisor::detect(const SupervisorInputs& in) const {
  Detection d;
  detect_human(in, d);
  Reason sensor_why;
  detect_sensors(in, d, sensor_why);
  detect_feedback(in, d);
  detect_vehicle(in, d);
  detect_can(in, d);
  detect_learned(in, d);
  if (d.not_ready.code == ReasonCode::kNone) d.not_ready = sensor_why;
  // Flag order in `reasons` must follow Flag order: the detectors ran in sections, so sort.
  FlagReasons sorted;
  for (std::size_t f = 0; f != kFlagCount; ++f) {
    for (const Reason& r : d.reasons) {
      if (r.code == flag_reason(static_cast<Flag>(f))) {
        sorted.push(r);
        break;
      }
    }
  }
  d.reasons = sorted;
  return d;
}

// ------------------------------------------------------------------------------ policy

Supervisor::Policy Supervisor::policy(const Detection& d) const {
  Policy p;
  std::size_t idx = 0;
  for (std::size_t i = 0; i != kFlagCount; ++i) {
    const Flag f = static_cast<Flag>(i);
    if (!d.has(f)) continue;
    const Action a = action_for(f, cfg_);
    const Reason& why = d.reasons[idx++];
    if (a > p.top) p.top = a, p.top_why = why;
    if (f != Flag::kHumanStale && a > p.top_nohuman) p.top_nohuman = a, p.top_nohuman_why = why;
  }
  return p;
}

// Degradation: the representation the learned filter may use, and the speed cap.
void Supervisor::degrade(const Detection& d, TickResult& r) const {
  const bool v_ok = cfg_.camera.enabled && !d.has(Flag::kCameraStale);
  const bool i_ok = cfg_.imu.enabled && !d.has(Flag::kImuStale);
  r.representation = v_ok && i_ok ? Representation::kVsi
                     : v_ok       ? Representation::kVs
                     : i_ok       ? Representation::kI
                                  : Representation::kNone;
  double cap = std::max(cfg_.limits.max_speed_fwd_mps, cfg_.limits.max_speed_rev_mps);
  if (d.has(Flag::kImuStale)) cap = std::min(cap, cfg_.imu_stale_cap_mps);
  if (d.has(Flag::kCameraStale)) cap = std::min(cap, cfg_.camera_stale_cap_mps);
  if (d.has(Flag::kGpsStale) && cfg_.gps_stale_cap_mps > 0.0)
    cap = std::min(cap, cfg_.gps_stale_cap_mps);
  if ((d.has(Flag::kImuStale) || d.has(Flag::kCameraStale)) &&
      r.representation == Representation::kNone) {
    cap = std::min(cap, cfg_.no_representation_cap_mps);
  }
  const bool driver_limits =
      d.has(Flag::kDriverFault) && cfg_.driver_fault_action == Action::kSpeedLimit;
  const bool bms_limits = d.has(Flag::kBmsAlarm) && cfg_.bms_alarm_action == Action::kSpeedLimit;
  if (driver_limits || bms_limits) cap = std::min(cap, cfg_.vehicle_warning_cap_mps);
  if (d.has(Flag::kFilterFault)) cap = std::min(cap, cfg_.no_representation_cap_mps);
  if (d.has(Flag::kUnknownTerrain)) cap = std::min(cap, cfg_.unknown_terrain_cap_mps);
  r.speed_cap_mps = cap;
}

Supervisor::Motion Supervisor::motion(const SupervisorInputs& in) const {
  const double v = in.vehicle.linear_velocity_mps;
  const bool is_fresh = fresh(in.now, in.vehicle.motion_t, cfg_.motion_feedback_timeout);
  const bool at_rest = is_fresh && std::fabs(v) < cfg_.standstill_mps;
  return Motion{.v_meas = v,
                .fresh = is_fresh,
                .at_rest = at_rest,
                .stopped = at_rest && envelope_.last().speed_mps == 0.0};
}

// ------------------------------------------------------------------------------ state machine

void Supervisor::go(State s, MonoTime now, const Reason& why, TickResult& r) {
  state_ = s;
  state_since_ = now;
  ++transitions_;
  last_transition_ = why;
  r.state_changed = true;
  r.transition = why;
  latch_.clear();  // an edge never survives a state change
  autonomy_latch_.clear();
  if (!engaged()) autonomous_ = false;  // autonomy lives only in ACTIVE / DEGRADED
}

Reason Supervisor::engage_refusal(const SupervisorInputs& in) const {
  const ReasonCode c = ReasonCode::kEngageRefused;
  if (in.shutdown) return Reason::make(c, "engage refused: the daemon is stopping");
  const VehicleFeedback& v = in.vehicle;
  if (v.control_mode != hunter::ControlMode::kCan) {
    return Reason::make(c, "engage refused: vehicle in %s mode (0x%02x), not CAN",
                        hunter::to_string(v.control_mode), unsigned{v.control_mode_raw});
  }
  return Reason{};
}

void Supervisor::step_ready(const SupervisorInputs& in, const Detection& d, const Policy& p,
                            const Motion& m, bool ready_ok, TickResult& r) {
  if (p.top_nohuman == Action::kFault) {
    go(State::kFault, in.now, p.top_nohuman_why, r);
  } else if (!ready_ok) {
    go(State::kWaitingForSensors, in.now,
       d.not_ready.code != ReasonCode::kNone ? d.not_ready : p.top_nohuman_why, r);
  } else if (!d.has(Flag::kHumanStale) && latch_.observe(in.human.engage, in.human.stamp)) {
    const Reason refused = engage_refusal(in);
    if (refused.code != ReasonCode::kNone) {
      latch_.clear();
      r.engage_refused = refused;
      return;
    }
    // The ramp starts from what the vehicle does, not from the last command.
    const Command now_doing{m.v_meas, in.vehicle.steering_angle_rad};
    for (CommandFilter* f : filters_)
      f->reset(now_doing);
    envelope_.reset(now_doing);
    go(p.top == Action::kSpeedLimit ? State::kDegraded : State::kActive, in.now,
       Reason::make(ReasonCode::kEngageEdge,
                    "engaged: engage released then pressed in ready (%.0f ms apart)",
                    to_ms(in.human.stamp - latch_.release_t())),
       r);
  }
}

void Supervisor::step_engaged(const SupervisorInputs& in, const Policy& p, TickResult& r) {
  if (p.top == Action::kFault)
    go(State::kFault, in.now, p.top_why, r);
  else if (in.shutdown)
    go(State::kControlledStop, in.now, Reason::make(ReasonCode::kShutdown, "daemon stopping"), r);
  else if (p.top >= Action::kControlledStop)
    go(State::kControlledStop, in.now, p.top_why, r);
  else if (!in.human.engage)
    go(State::kControlledStop, in.now, Reason::make(ReasonCode::kDisengage, "engage released"), r);
  else if (p.top == Action::kSpeedLimit && state_ == State::kActive)
    go(State::kDegraded, in.now, p.top_why, r);
  else if (p.top < Action::kSpeedLimit && state_ == State::kDegraded)
    go(State::kActive, in.now, Reason::make(ReasonCode::kRecovered, "degradation cleared"), r);
}

namespace {
bool deflected(const Command& c) {
  return c.speed_mps != 0.0 || c.steer_rad != 0.0;  // the drivers remove their deadband
}
}  // namespace

Reason Supervisor::autonomy_refusal(const SupervisorInputs& in) const {
  const ReasonCode c = ReasonCode::kAutonomyRefused;
  if (!cfg_.autonomy_enabled) return Reason::make(c, "autonomy refused: autonomy.enabled is off");
  Reason why;
  if (stale(in.now, in.planner.stamp, cfg_.planner_timeout, c, "planner command", why)) {
    return Reason::make(c, "autonomy refused: %s", why.text.data());
  }
  if (!in.planner.engage) return Reason::make(c, "autonomy refused: the planner has no course");
  if (deflected(in.human.command)) {
    return Reason::make(c, "autonomy refused: sticks not centred (%.2f m/s, %.3f rad)",
                        in.human.command.speed_mps, in.human.command.steer_rad);
  }
  return Reason{};
}

// Engaged, after this tick's transitions: the human is fresh with the deadman held (otherwise
// step_engaged stopped), so every sample here counts for the autonomy latch.
void Supervisor::step_autonomy(const SupervisorInputs& in, TickResult& r) {
  if (autonomous_) {
    const bool stick = deflected(in.human.command);
    if (!stick && in.autonomy_switch) return;
    // The latch was cleared when autonomy engaged: engaging again needs a new release -> press,
    // and a switch released here is that release.
    autonomous_ = false;
    r.autonomy = stick ? Reason::make(ReasonCode::kHumanTakeover,
                                      "human takeover: stick at %.2f m/s, %.3f rad",
                                      in.human.command.speed_mps, in.human.command.steer_rad)
                       : Reason::make(ReasonCode::kHumanTakeover,
                                      "human takeover: autonomy switch released");
  }
  if (!autonomy_latch_.observe(in.autonomy_switch, in.human.stamp)) return;
  const Reason refused = autonomy_refusal(in);
  const double apart_ms = to_ms(in.human.stamp - autonomy_latch_.release_t());
  autonomy_latch_.clear();
  if (refused.code != ReasonCode::kNone) {
    r.autonomy = refused;
    return;
  }
  autonomous_ = true;
  r.autonomy =
      Reason::make(ReasonCode::kAutonomyEngaged,
                   "autonomy engaged: switch released then pressed (%.0f ms apart)", apart_ms);
}

void Supervisor::step_fault(const SupervisorInputs& in, const Policy& p, const Motion& m,
                            TickResult& r) {
  if (p.top_nohuman == Action::kFault) {
    fault_clearing_ = false;
  } else if (!fault_clearing_) {
    fault_clearing_ = true;
    fault_clear_since_ = in.now;
  } else if (in.now - fault_clear_since_ >= cfg_.fault_clear_hold && m.stopped) {
    fault_clearing_ = false;  // the next FAULT starts its hold afresh
    go(State::kWaitingForSensors, in.now,
       Reason::make(ReasonCode::kRecovered, "faults clear for %.0f ms",
                    to_ms(in.now - fault_clear_since_)),
       r);
  }
}

void Supervisor::step_state(const SupervisorInputs& in, const Detection& d, const Policy& p,
                            const Motion& m, TickResult& r) {
  const bool ready_ok =
      d.not_ready.code == ReasonCode::kNone && p.top_nohuman < Action::kControlledStop;
  switch (state_) {
    case State::kBoot:
      go(State::kWaitingForSensors, in.now, Reason::make(ReasonCode::kBooted, "started"), r);
      break;
    case State::kWaitingForSensors:
      if (p.top_nohuman == Action::kFault)
        go(State::kFault, in.now, p.top_nohuman_why, r);
      else if (ready_ok)
        go(State::kReady, in.now,
           Reason::make(ReasonCode::kSensorsOk, "vehicle feedback and sensors ok"), r);
      break;
    case State::kReady:
      step_ready(in, d, p, m, ready_ok, r);
      break;
    case State::kActive:
    case State::kDegraded:
      step_engaged(in, p, r);
      break;
    case State::kControlledStop:
      if (p.top_nohuman == Action::kFault) {
        go(State::kFault, in.now, p.top_nohuman_why, r);
      } else if (m.stopped) {
        const Reason why =
            Reason::make(ReasonCode::kStopComplete, "standstill (%.3f m/s)", m.v_meas);
        go(ready_ok ? State::kReady : State::kWaitingForSensors, in.now, why, r);
      }
      break;
    case State::kFault:
      step_fault(in, p, m, r);
      break;
  }
}

// ------------------------------------------------------------------------------ the command

Command Supervisor::command(const SupervisorInputs& in, const Motion& m, bool filter_fault,
                            TickResult& r) {
  FilterContext ctx;
  ctx.now = in.now;
  ctx.dt_s = cfg_.control_period_s;
  ctx.speed_cap_mps = r.speed_cap_mps;
  ctx.representation = r.representation;
  ctx.vehicle = &in.vehicle;
  ctx.representation_data = in.representation_data;
  if (engaged()) {
    r.source = autonomous_ ? CommandSource::kPlanner : CommandSource::kHuman;
    const Command asked = autonomous_ ? in.planner.command : in.human.command;
    Command cmd = asked;
    for (CommandFilter* f : filters_)
      cmd = f->filter(cmd, ctx, r.clamps);
    // A faulty learned filter keeps running (it reports its own recovery), but the envelope
    // alone judges the command until it does.
    r.filtered = filter_fault ? asked : cmd;
    return envelope_.filter(r.filtered, ctx, r.clamps);
  }
  if (state_ == State::kControlledStop || state_ == State::kFault) {
    if (m.fresh) envelope_.resync_stop(m.v_meas);
    ctx.stopping = true;
    return envelope_.filter(Command{}, ctx, r.clamps);
  }
  // READY / WAITING after enable: hold still (the target is zero whatever the cap), centre the
  // wheel at the rate limit.
  return envelope_.filter(Command{}, ctx, r.clamps);
}

TickResult Supervisor::tick(const SupervisorInputs& in) {
  TickResult r;
  const Detection d = detect(in);
  r.flags = d.flags;
  r.active = d.reasons;
  const Policy p = policy(d);
  r.action = p.top;
  degrade(d, r);
  const Motion m = motion(in);
  step_state(in, d, p, m, r);
  if (engaged()) step_autonomy(in, r);
  r.state = state_;
  r.autonomous = autonomous_;

  // Operator fault clear (0x441).
  constexpr std::uint64_t kBlocking =
      flag_bit(Flag::kFeedbackLost) | flag_bit(Flag::kVehicleEstop) | flag_bit(Flag::kBusOff) |
      flag_bit(Flag::kBusErrorPassive) | flag_bit(Flag::kCanTxDown) | flag_bit(Flag::kThreadStall) |
      flag_bit(Flag::kForeignCommander) | flag_bit(Flag::kCanTxBlocked) |
      flag_bit(Flag::kTxRefused);
  const Reason* cause = nullptr;
  for (const Reason& why : d.reasons) {
    const auto f =
        static_cast<Flag>(static_cast<int>(why.code) - static_cast<int>(ReasonCode::kHumanStale));
    if ((kBlocking & flag_bit(f)) != 0) {
      cause = &why;
      break;
    }
  }
  FaultClearView view;
  view.now = in.now;
  view.state = to_string(state_);
  view.state_allows = state_ == State::kFault || state_ == State::kControlledStop;
  view.feedback_fresh = m.fresh && fresh(in.now, in.vehicle.system_t, cfg_.system_feedback_timeout);
  view.stopped = m.stopped;
  view.measured_mps = m.v_meas;
  view.command_mps = envelope_.last().speed_mps;
  view.cause = cause;
  view.vehicle_fault = d.has(Flag::kVehicleFault);
  view.vehicle = &in.vehicle;
  r.send_fault_clear = fault_clear_.step(in.fault_clear_request, view, r.fault_clear);

  // 0x421: first READY, and while READY if the vehicle fell out of CAN mode; quiet only.
  if (!enable_.talking()) envelope_.reset(Command{0.0, in.vehicle.steering_angle_rad});
  const bool quiet = state_ == State::kReady && m.stopped;
  r.send_enable = enable_.due(in.now, quiet, in.vehicle.control_mode == hunter::ControlMode::kCan);
  if (!enable_.talking()) {  // silent until configured and healthy
    r.safe_to_exit = in.shutdown;
    return r;
  }
  r.motion = command(in, m, d.has(Flag::kFilterFault), r);
  r.send_motion = true;
  // Never engaged here with shutdown set: step_state left ACTIVE/DEGRADED in this tick.
  r.safe_to_exit = in.shutdown && m.at_rest && r.motion.speed_mps == 0.0;
  return r;
}

void Supervisor::on_transmit(MonoTime now, const TxReport& sent) {
  if (sent.motion) {
    envelope_.commit();
    for (CommandFilter* f : filters_)
      f->sent(envelope_.last());
  }
  if (sent.enable) enable_.on_sent(now);
  if (sent.fault_clear) fault_clear_.on_sent(now);
}

}  // namespace cahsor::daemon
