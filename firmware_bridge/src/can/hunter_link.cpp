#include "cahsor/bridge/can/hunter_link.hpp"

#include <cstdio>
#include <string>

namespace cahsor::bridge::hunter {

using std::chrono::milliseconds;

const char* to_string(ProtocolVersion v) {
  switch (v) {
    case ProtocolVersion::kUnknown:
      return "unknown";
    case ProtocolVersion::kV1:
      return "v1";
    case ProtocolVersion::kV2:
      return "v2";
  }
  return "unknown";
}

const char* to_string(EnableState s) {
  switch (s) {
    case EnableState::kIdle:
      return "idle";
    case EnableState::kRequested:
      return "requested";
    case EnableState::kCommandMode:
      return "command_mode";
    case EnableState::kFailed:
      return "failed";
    case EnableState::kLost:
      return "lost";
  }
  return "unknown";
}

const char* to_string(Feedback f) {
  switch (f) {
    case Feedback::kSystemState:
      return "system_state";
    case Feedback::kMotionState:
      return "motion_state";
    case Feedback::kRcState:
      return "rc_state";
    case Feedback::kActuatorHs1:
      return "actuator_hs1";
    case Feedback::kActuatorHs2:
      return "actuator_hs2";
    case Feedback::kActuatorHs3:
      return "actuator_hs3";
    case Feedback::kActuatorLs1:
      return "actuator_ls1";
    case Feedback::kActuatorLs2:
      return "actuator_ls2";
    case Feedback::kActuatorLs3:
      return "actuator_ls3";
    case Feedback::kOdometry:
      return "odometry";
    case Feedback::kBmsBasic:
      return "bms_basic";
    case Feedback::kBmsStatus:
      return "bms_status";
  }
  return "unknown";
}

std::optional<Feedback> feedback_for_id(std::uint32_t id) {
  switch (id) {
    case kIdSystemState:
      return Feedback::kSystemState;
    case kIdMotionState:
      return Feedback::kMotionState;
    case kIdRcState:
      return Feedback::kRcState;
    case kIdActuatorHs1:
      return Feedback::kActuatorHs1;
    case kIdActuatorHs1 + 1:
      return Feedback::kActuatorHs2;
    case kIdActuatorHs1 + 2:
      return Feedback::kActuatorHs3;
    case kIdActuatorLs1:
      return Feedback::kActuatorLs1;
    case kIdActuatorLs1 + 1:
      return Feedback::kActuatorLs2;
    case kIdActuatorLs1 + 2:
      return Feedback::kActuatorLs3;
    case kIdOdometry:
      return Feedback::kOdometry;
    case kIdBmsBasic:
      return Feedback::kBmsBasic;
    case kIdBmsStatus:
      return Feedback::kBmsStatus;
    default:
      return std::nullopt;
  }
}

std::array<Duration, kFeedbackCount> HunterLinkConfig::default_timeouts() {
  std::array<Duration, kFeedbackCount> t{};
  auto set = [&](Feedback f, Duration d) { t[static_cast<std::size_t>(f)] = d; };
  set(Feedback::kSystemState, milliseconds(500));  // 100 ms period
  set(Feedback::kMotionState, milliseconds(100));  // 20 ms
  set(Feedback::kRcState, Duration::zero());       // no documented period on a Hunter
  set(Feedback::kActuatorHs1, milliseconds(100));  // 20 ms
  set(Feedback::kActuatorHs2, milliseconds(100));
  set(Feedback::kActuatorHs3, milliseconds(100));
  set(Feedback::kActuatorLs1, milliseconds(500));  // 100 ms
  set(Feedback::kActuatorLs2, milliseconds(500));
  set(Feedback::kActuatorLs3, milliseconds(500));
  set(Feedback::kOdometry, milliseconds(100));   // 20 ms
  set(Feedback::kBmsBasic, milliseconds(2500));  // 500 ms
  set(Feedback::kBmsStatus, Duration::zero());   // DLC/period not confirmed on the SE
  return t;
}

void ProtocolDetector::observe(const CanFrame& f) {
  if (f.is_extended() || f.is_rtr() || f.is_error()) return;
  const std::uint32_t id = f.id();
  if (id == kIdV1SystemState) v1_ = true;
  if (id == kIdMotionState || id == kIdRcState) v2_ = true;
}

ProtocolVersion ProtocolDetector::result() const {
  if (v1_ == v2_) return ProtocolVersion::kUnknown;
  return v1_ ? ProtocolVersion::kV1 : ProtocolVersion::kV2;
}

bool HunterFaults::any() const {
  if (vehicle_state != VehicleState::kNormal || error_code != 0 || stale_mask != 0) return true;
  for (const auto d : driver_faults) {
    if (d != 0) return true;
  }
  return bms.alarm1 != 0 || bms.alarm2 != 0;
}

std::vector<std::string> HunterFaults::describe() const {
  std::vector<std::string> out;
  if (vehicle_state != VehicleState::kNormal) {
    out.push_back(std::string("vehicle_state=") + to_string(vehicle_state));
  }
  for (auto& n : se_error_names(error_code)) {
    out.push_back("se_error=" + n);
  }
  char buf[48];
  for (std::size_t i = 0; i < driver_faults.size(); ++i) {
    if (driver_faults[i] == 0) continue;
    std::snprintf(buf, sizeof buf, "driver%u_fault=0x%02X", static_cast<unsigned>(i + 1) & 3U,
                  driver_faults[i]);
    out.emplace_back(buf);
  }
  if (bms.alarm1 != 0) {
    std::snprintf(buf, sizeof buf, "bms_alarm1=0x%02X", bms.alarm1);
    out.emplace_back(buf);
  }
  if (bms.alarm2 != 0) {
    std::snprintf(buf, sizeof buf, "bms_alarm2=0x%02X", bms.alarm2);
    out.emplace_back(buf);
  }
  for (std::size_t i = 0; i < kFeedbackCount; ++i) {
    if ((stale_mask & (1U << i)) != 0) {
      out.push_back(std::string("feedback_missing=") + to_string(static_cast<Feedback>(i)));
    }
  }
  return out;
}

HunterLink::HunterLink(CanPort& port, const Clock& clock, HunterLinkConfig config)
    : port_(port), clock_(clock), config_(config), created_(clock.now()) {}

DecodeResult HunterLink::on_frame(const ReceivedFrame& rx) {
  std::lock_guard lock(mu_);
  detector_.observe(rx.frame);
  DecodeResult r = codec_.decode(rx.frame);
  if (!r.ok()) return r;
  if (const auto fb = feedback_for_id(r.id)) last_rx_[static_cast<std::size_t>(*fb)] = rx.rx_time;
  const MonoTime t = rx.rx_time;
  std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, SystemState>) {
          system_ = Stamped<SystemState>{m, t};
          const bool can_mode = m.control_mode == ControlMode::kCan;
          const bool waiting =
              enable_ == EnableState::kRequested || enable_ == EnableState::kFailed;
          if (waiting && can_mode && t >= enable_requested_) {
            // Only a report received after the request counts; a Failed request that is
            // answered late still reaches command mode (the caller reads the state).
            enable_ = EnableState::kCommandMode;
          } else if (enable_ == EnableState::kCommandMode && !can_mode) {
            enable_ = EnableState::kLost;
          }
        } else if constexpr (std::is_same_v<T, MotionState>) {
          motion_ = Stamped<MotionState>{m, t};
        } else if constexpr (std::is_same_v<T, RcState>) {
          rc_ = Stamped<RcState>{m, t};
        } else if constexpr (std::is_same_v<T, ActuatorHs>) {
          hs_[m.motor - 1U] = Stamped<ActuatorHs>{m, t};
        } else if constexpr (std::is_same_v<T, ActuatorLs>) {
          ls_[m.motor - 1U] = Stamped<ActuatorLs>{m, t};
        } else if constexpr (std::is_same_v<T, Odometry>) {
          odom_ = Stamped<Odometry>{m, t};
        } else if constexpr (std::is_same_v<T, BmsBasic>) {
          bms_basic_ = Stamped<BmsBasic>{m, t};
        } else if constexpr (std::is_same_v<T, BmsStatus>) {
          bms_status_ = Stamped<BmsStatus>{m, t};
        } else if constexpr (std::is_same_v<T, VersionChunk>) {
          const std::string s = m.printable();
          for (const char c : s) {
            if (version_len_ < version_.size()) version_[version_len_++] = c;
          }
        }
        // Host-direction frames (our own commands echoed by another host) change nothing.
      },
      *r.message);
  return r;
}

SendResult HunterLink::request_command_mode() {
  const EncodeResult e = HunterCodec::encode(ControlModeCommand{kControlModeCan});
  const MonoTime t0 = clock_.now();  // before sending, so a quick reply is not missed
  const SendResult s = port_.send(e.frame);
  std::lock_guard lock(mu_);
  if (s.ok()) {
    enable_ = EnableState::kRequested;
    enable_requested_ = t0;
  }
  return s;
}

SendResult HunterLink::request_standby() {
  const EncodeResult e = HunterCodec::encode(ControlModeCommand{kControlModeStandby});
  const SendResult s = port_.send(e.frame);
  std::lock_guard lock(mu_);
  if (s.ok()) enable_ = EnableState::kIdle;
  return s;
}

MotionSendResult HunterLink::send_motion(const MotionCommand& cmd) {
  const EncodeResult e = HunterCodec::encode(cmd);
  return MotionSendResult{port_.send(e.frame), e.clamped, e.frame};
}

SendResult HunterLink::send_fault_clear(std::uint8_t code) {
  return port_.send(HunterCodec::encode(FaultClearCommand{code}).frame);
}

SendResult HunterLink::send_light(const LightCommand& cmd) {
  LightCommand c = cmd;
  {
    std::lock_guard lock(mu_);
    c.count = light_count_++;
  }
  return port_.send(HunterCodec::encode(c).frame);
}

SendResult HunterLink::send_version_request() {
  {
    std::lock_guard lock(mu_);
    version_len_ = 0;
  }
  return port_.send(HunterCodec::encode(VersionRequest{}).frame);
}

ProtocolVersion HunterLink::protocol_version() const {
  std::lock_guard lock(mu_);
  return detector_.result();
}

void HunterLink::reset_detection() {
  std::lock_guard lock(mu_);
  detector_.reset();
}

EnableState HunterLink::enable_state() const {
  const MonoTime now = clock_.now();
  std::lock_guard lock(mu_);
  if (enable_ == EnableState::kRequested && now - enable_requested_ > config_.enable_timeout) {
    enable_ = EnableState::kFailed;  // the deadline passing is a fact, not a decision
  }
  return enable_;
}

std::uint32_t HunterLink::stale_mask_locked(MonoTime now) const {
  std::uint32_t mask = 0;
  for (std::size_t i = 0; i < kFeedbackCount; ++i) {
    const Duration limit = config_.timeout[i];
    if (limit <= Duration::zero()) continue;
    const MonoTime since = last_rx_[i].value_or(created_);
    if (now - since > limit) mask |= 1U << i;
  }
  return mask;
}

std::uint32_t HunterLink::stale_mask() const {
  const MonoTime now = clock_.now();
  std::lock_guard lock(mu_);
  return stale_mask_locked(now);
}

bool HunterLink::is_stale(Feedback f) const {
  return (stale_mask() & (1U << static_cast<unsigned>(f))) != 0;
}

std::optional<Duration> HunterLink::age(Feedback f) const {
  const MonoTime now = clock_.now();
  std::lock_guard lock(mu_);
  const auto& t = last_rx_[static_cast<std::size_t>(f)];
  if (!t) return std::nullopt;
  return now - *t;
}

HunterFaults HunterLink::faults() const {
  const MonoTime now = clock_.now();
  std::lock_guard lock(mu_);
  HunterFaults f;
  if (system_) {
    f.vehicle_state = system_->value.vehicle_state;
    f.error_code = system_->value.error_code;
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (ls_[i]) f.driver_faults[i] = ls_[i]->value.driver_state & kDriverFaultMask;
  }
  if (bms_status_) f.bms = bms_status_->value;
  f.stale_mask = stale_mask_locked(now);
  return f;
}

std::optional<Stamped<SystemState>> HunterLink::system_state() const {
  std::lock_guard lock(mu_);
  return system_;
}
std::optional<Stamped<MotionState>> HunterLink::motion_state() const {
  std::lock_guard lock(mu_);
  return motion_;
}
std::optional<Stamped<RcState>> HunterLink::rc_state() const {
  std::lock_guard lock(mu_);
  return rc_;
}
std::optional<Stamped<ActuatorHs>> HunterLink::actuator_hs(std::uint8_t motor) const {
  if (motor < 1 || motor > 3) return std::nullopt;
  std::lock_guard lock(mu_);
  return hs_[motor - 1U];
}
std::optional<Stamped<ActuatorLs>> HunterLink::actuator_ls(std::uint8_t motor) const {
  if (motor < 1 || motor > 3) return std::nullopt;
  std::lock_guard lock(mu_);
  return ls_[motor - 1U];
}
std::optional<Stamped<Odometry>> HunterLink::odometry() const {
  std::lock_guard lock(mu_);
  return odom_;
}
std::optional<Stamped<BmsBasic>> HunterLink::bms_basic() const {
  std::lock_guard lock(mu_);
  return bms_basic_;
}
std::optional<Stamped<BmsStatus>> HunterLink::bms_status() const {
  std::lock_guard lock(mu_);
  return bms_status_;
}
std::string HunterLink::version_text() const {
  std::lock_guard lock(mu_);
  return std::string(version_.data(), version_len_);
}
CodecCounters HunterLink::codec_counters() const {
  std::lock_guard lock(mu_);
  return codec_.counters();
}

}  // namespace cahsor::bridge::hunter
