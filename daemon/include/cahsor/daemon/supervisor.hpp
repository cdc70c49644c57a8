#pragma once
// The supervisor: a pure state machine (no threads, no I/O, time passed in) that owns the safety
// envelope (daemon/README.md). The control thread calls tick() once per period and does what the
// result says: send 0x421 (enable CAN command mode) and/or one 0x111 motion frame.
//
// Structure (PX4's failsafe framework): detection sets flags (detect()), each with a
// reason; a fixed policy table maps each flag to an action ordered by severity; the most severe
// active action drives the state machine. Engagement needs a rising edge of the human's engage
// input (panda): after any stop or fault, engage must be seen released before it counts again.
//
//   BOOT -> WAITING_FOR_SENSORS -> READY -(edge)-> ACTIVE <-> DEGRADED
//   ACTIVE/DEGRADED -(stop action | release)-> CONTROLLED_STOP -(standstill)-> READY/WAITING
//   any -(fault action)-> FAULT -(flags clear for fault_clear_hold, standstill)-> WAITING
//
// Operator fault clear (0x441): a vehicle that latches its fault bits (the Hunter does; so does
// hunter-sim) keeps reporting them after the cause is gone, so FAULT would never clear. An
// explicit operator request (LCM channel or RC gesture, SupervisorInputs::fault_clear_request)
// makes the control thread write one 0x441, and only when it is safe: in FAULT or
// CONTROLLED_STOP, at standstill, with fresh vehicle feedback, with no fault cause the daemon can
// see itself (lost feedback, bus-off, e-stop, CAN transmit down, stalled thread) and with a fault
// reported by the vehicle to clear; one at a time (a retry waits fault_clear_retry or the
// vehicle's answer). Every request gets a reason (sent/refused), and the next 0x211 after a
// 0x441 says whether it worked (done/failed). Leaving FAULT is the normal path afterwards.
//
// Silent until healthy: nothing is sent before the first READY. From then on a 0x111 goes out
// every tick (zero unless ACTIVE/DEGRADED or ramping down), so the vehicle's own 500 ms command
// timeout stays the last line only if this daemon stops ticking.

#include <array>
#include <cstdint>
#include <span>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/command_filter.hpp"
#include "cahsor/daemon/envelope.hpp"
#include "cahsor/daemon/inputs.hpp"
#include "cahsor/daemon/reasons.hpp"

namespace cahsor::daemon {

enum class State : std::int8_t {
  kBoot = 0,
  kWaitingForSensors = 1,
  kReady = 2,
  kActive = 3,
  kDegraded = 4,
  kControlledStop = 5,
  kFault = 6,
};
const char* to_string(State s);

// Ordered by severity (supervisor_state_t.ACTION_*).
enum class Action : std::int8_t {
  kNone = 0,
  kWarn = 1,
  kSpeedLimit = 2,
  kControlledStop = 3,
  kFault = 4
};
const char* to_string(Action a);

// Detection flags: bit (code - 20) of ReasonCode HumanStale..RcOverride.
enum class Flag : std::uint8_t {
  kHumanStale = 0,
  kImuStale,
  kGpsStale,
  kCameraStale,
  kFeedbackLost,
  kVehicleFault,
  kVehicleEstop,
  kBusOff,
  kBusErrorPassive,
  kCanTxDown,
  kThreadStall,
  kVehicleNotCanMode,
  kCount
};
inline constexpr std::size_t kFlagCount = static_cast<std::size_t>(Flag::kCount);
constexpr std::uint64_t flag_bit(Flag f) {
  return std::uint64_t{1} << static_cast<unsigned>(f);
}
constexpr ReasonCode flag_reason(Flag f) {
  return static_cast<ReasonCode>(static_cast<int>(ReasonCode::kHumanStale) + static_cast<int>(f));
}

struct SensorWatch {
  bool enabled = false;   // configured at all
  bool required = false;  // needed for READY (else its loss only degrades)
  Duration timeout{};
};

struct SupervisorConfig {
  EnvelopeLimits limits;
  double control_period_s = 0.02;
  Duration human_timeout{std::chrono::milliseconds{100}};
  Duration motion_feedback_timeout{std::chrono::milliseconds{100}};  // 0x221, 20 ms period
  Duration system_feedback_timeout{std::chrono::milliseconds{500}};  // 0x211, 100 ms period
  SensorWatch imu{true, true, std::chrono::milliseconds{50}};
  SensorWatch gps{true, false, std::chrono::milliseconds{500}};
  SensorWatch camera{false, false, std::chrono::milliseconds{300}};
  double imu_stale_cap_mps = 1.0;     // VSI -> VS
  double camera_stale_cap_mps = 1.0;  // VSI -> I
  double gps_stale_cap_mps = 0.0;     // 0: GPS loss only warns (shared control does not use it)
  double no_representation_cap_mps = 0.5;
  double standstill_mps = 0.05;
  std::uint16_t fault_mask = 0x07FB;  // 0x211 error bits that are a vehicle fault
  Duration enable_retry{
      std::chrono::seconds{1}};  // 0x421 resend while not in CAN mode (not in FAULT)
  Duration mode_grace{std::chrono::seconds{1}};  // time for the vehicle to enter CAN mode
  Duration fault_clear_hold{std::chrono::seconds{1}};
  Duration fault_clear_retry{std::chrono::seconds{1}};  // no second 0x441 sooner (no answer yet)
  std::uint8_t fault_clear_code = 0x00;                 // 0x441 B0: SE "all non-critical faults"
};

// Who asked for a fault clear this tick.
enum class FaultClearSource : std::uint8_t { kNone = 0, kLcm = 1, kRc = 2 };
const char* to_string(FaultClearSource s);

struct SupervisorInputs {
  MonoTime now{};
  HumanInput human{};  // t == MonoTime{}: never received
  VehicleFeedback vehicle{};
  SensorTimes sensors{};
  std::uint8_t bus_state = 0;         // live port state: 0 active, 1 warning, 2 passive, 3 off
  bool tx_down = false;               // the last send failed with InterfaceDown/Error
  std::uint32_t stalled_threads = 0;  // bit per critical thread that stopped progressing
  bool shutdown = false;              // the daemon is stopping: stop under control, never engage
  FaultClearSource fault_clear_request = FaultClearSource::kNone;  // a new operator request
};

using FlagReasons = ReasonList<kFlagCount>;

struct Detection {
  std::uint64_t flags = 0;
  FlagReasons reasons;  // one per set flag, in Flag order
  bool feedback_seen = false;
  bool required_sensors_fresh = false;
  Reason not_ready;  // why WAITING_FOR_SENSORS cannot become READY (code None if it can)
};

struct TickResult {
  State state = State::kBoot;
  bool state_changed = false;
  Reason transition;              // reason of the change (code None when unchanged)
  bool send_enable = false;       // write 0x421 (CAN command mode) this tick
  bool send_motion = false;       // write one 0x111 this tick
  bool send_fault_clear = false;  // write one 0x441 (code fault_clear_code) this tick
  std::uint8_t fault_clear_code = 0;
  Reason fault_clear;  // this tick's fault-clear event (request outcome or result), or None
  Command motion{};    // what the 0x111 carries
  Command filtered{};  // CommandFilter stage output (before state overrides)
  double speed_cap_mps = 0.0;
  Representation representation = Representation::kVsi;
  Action action = Action::kNone;
  std::uint64_t flags = 0;
  FlagReasons active;  // active flags with text
  ClampReasons clamps;
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorConfig& config);

  // Filters run in order before the envelope (the last stage, always). Empty by default:
  // the classic envelope is the only CommandFilter today.
  void set_filters(std::span<CommandFilter* const> filters) { filters_ = filters; }

  TickResult tick(const SupervisorInputs& in);

  // Pure detection for the given inputs (no state change); exposed for tests and telemetry.
  Detection detect(const SupervisorInputs& in) const;
  // The policy table.
  static Action action_for(Flag f, const SupervisorConfig& cfg);

  State state() const { return state_; }
  MonoTime state_since() const { return state_since_; }
  std::uint64_t transitions() const { return transitions_; }
  bool can_enabled() const { return can_enabled_; }
  bool engaged() const { return state_ == State::kActive || state_ == State::kDegraded; }
  const Reason& last_transition() const { return last_transition_; }
  const SupervisorConfig& config() const { return cfg_; }
  const Envelope& envelope() const { return envelope_; }

 private:
  void go(State s, MonoTime now, const Reason& why, TickResult& r);

  SupervisorConfig cfg_;
  Envelope envelope_;
  std::span<CommandFilter* const> filters_{};
  State state_ = State::kBoot;
  MonoTime state_since_{};
  std::uint64_t transitions_ = 0;
  Reason last_transition_{};
  bool can_enabled_ = false;
  MonoTime enable_sent_{};
  MonoTime first_enable_{};
  bool engage_armed_ = false;  // engage seen released since the last disengagement
  MonoTime fault_clear_since_{};
  bool fault_clearing_ = false;
  // Operator fault clear (0x441).
  void operator_fault_clear(const SupervisorInputs& in, const Detection& d, bool standstill,
                            TickResult& r);
  bool clear_pending_ = false;
  MonoTime clear_sent_{};
};

}  // namespace cahsor::daemon
