#pragma once
// The supervisor: a pure state machine (no threads, no I/O, time passed in) that owns the safety
// envelope (daemon/README.md). The control thread calls tick() once per period, writes what the
// result asks for (0x421 enable, 0x441 fault clear, one 0x111) through the final transmit check
// (tx_check.hpp), and reports back with on_transmit() what really went out.
//
// Structure (PX4 failsafe framework): detection sets flags (detect()), each with a reason; a fixed
// policy table maps each flag to an action ordered by severity; the most severe active action
// drives the state machine.
//
//   BOOT -> WAITING_FOR_SENSORS -> READY -(release -> press seen in READY)-> ACTIVE <-> DEGRADED
//   ACTIVE/DEGRADED -(stop action | release | shutdown)-> CONTROLLED_STOP
//   CONTROLLED_STOP -(zero command, measured standstill)-> READY / WAITING_FOR_SENSORS
//   any -(fault action)-> FAULT -(flags clear for fault_clear_hold, zero command, measured
//   standstill)-> WAITING_FOR_SENSORS
//
// Engagement (panda's rising edge, made stricter): only a release followed by a press of the
// human's engage input, both observed in fresh samples while READY, engages; the latch is cleared
// on every state entry, so nothing pressed during FAULT, WAITING or a stop is remembered. The
// vehicle must report CAN command mode (0x211) for the press to count; otherwise the press is
// refused with a reason and the operator presses again.
//
// Commands (Autoware's command gate: one gate for every source): the human and the planner each
// hand in a CommandRequest with its stamp, judged stale against that source's own timeout; the
// one that drives this tick passes the same filters, the same envelope and the final tx check.
// Engaged, the human drives unless autonomy is engaged. Autonomy (a mode of ACTIVE/DEGRADED, not
// a state) engages only on a release -> press of the human's autonomy switch, both seen in fresh
// samples while engaged with the deadman held (the same latch rules as engagement), with
// `autonomy_enabled` and a fresh planner request; a stale planner refuses the press with a reason.
// It ends at once when the human moves a stick beyond the driver's deadband or releases the
// switch (the human's command drives from that tick; only a new edge engages again), and with
// every state change out of ACTIVE/DEGRADED. A planner that goes stale while autonomous raises
// PLANNER_STALE: a controlled stop. The deadman stays the human's: released, the vehicle stops.
//
// Ramps start from the vehicle: engaging continues from the measured speed and steering; a stop
// ramp (stop_decel, wheel held) drops to the measured speed when the vehicle is slower than the
// command. The envelope advances only on frames that went out (on_transmit()).
//
// Silent until healthy: nothing is sent before the first READY. From then on a 0x111 goes out
// every tick (zero unless ACTIVE/DEGRADED or ramping down), so the vehicle's own 500 ms command
// timeout stays the last line only if this daemon stops ticking. 0x421 is written only in READY
// with a zero command at measured standstill (enable_protocol.hpp); 0x441 only on an operator
// request under the conditions of fault_clear_protocol.hpp.

#include <array>
#include <cstdint>
#include <span>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/command_filter.hpp"
#include "cahsor/daemon/envelope.hpp"
#include "cahsor/daemon/inputs.hpp"
#include "cahsor/daemon/reasons.hpp"
#include "cahsor/daemon/vehicle_protocols.hpp"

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

// Detection flags: bit (code - 20) of ReasonCode HumanStale..PlannerStale (contiguous).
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
  kVehicleNotCanMode,  // READY, after the grace: the vehicle is not in CAN mode (no engagement)
  kRcOverride,         // engaged and the vehicle left CAN mode (RC takeover, vehicle timeout)
  kDriverFault,
  kBmsAlarm,
  kForeignCommander,
  kCanTxBlocked,
  kTxRefused,
  kFilterFault,  // SupervisorInputs::filter_fault: the learned filter is bypassed (envelope only)
  kUnknownTerrain,  // SupervisorInputs::novelty_high: the terrain is novel to the model
  kPlannerStale,    // autonomous and the planner's request is stale
  kCount
};
inline constexpr std::size_t kFlagCount = static_cast<std::size_t>(Flag::kCount);
constexpr std::uint64_t flag_bit(Flag f) {
  return std::uint64_t{1} << static_cast<unsigned>(f);
}
constexpr ReasonCode flag_reason(Flag f) {
  return static_cast<ReasonCode>(static_cast<int>(ReasonCode::kHumanStale) + static_cast<int>(f));
}

// Who produced a command (filtered_command_t.SOURCE_*, supervisor_state_t.command_source).
enum class CommandSource : std::int8_t { kNone = 0, kHuman = 1, kPlanner = 2 };
const char* to_string(CommandSource s);

// One command as every source hands it to the supervisor. Its staleness is judged against the
// source's own timeout (SupervisorConfig::human_timeout, planner_timeout).
struct CommandRequest {
  CommandSource source = CommandSource::kNone;
  MonoTime stamp{};  // reception (human) / end of the planning cycle (planner); {} = never
  Command command{};
  bool engage = false;  // human: the deadman held; planner: it has a course to drive
};

// The human's sample as a request (the deadman is its engage input).
CommandRequest human_request(const HumanCommand& h);

struct SensorWatch {
  bool enabled = false;   // configured at all
  bool required = false;  // needed for READY (else its loss only degrades)
  Duration timeout{};
};

// A camera that keeps sending one image (a frozen driver or capture pipeline re-sending its last
// buffer) is stale although its frames are new. A vehicle standing still may legitimately see
// the same image, so it is frozen only when the image is older than `timeout` and the vehicle
// has driven min_distance_m since it changed (camera.freeze_timeout_ms, freeze_min_distance_m;
// timeout 0: not checked). The distance only grows until a new image: slowing down under a cap,
// or stopping, does not make a frozen camera look healthy again.
struct CameraFreezeWatch {
  Duration timeout{std::chrono::milliseconds{500}};
  double min_distance_m = 0.25;
};

struct SupervisorConfig {
  EnvelopeLimits limits;
  double control_period_s = 0.02;
  HumanSource human_source = HumanSource::kRc;
  Duration human_timeout{std::chrono::milliseconds{100}};
  bool autonomy_enabled = false;  // the planner may drive (autonomy.enabled)
  Duration planner_timeout{std::chrono::milliseconds{250}};          // autonomy.planner_timeout_ms
  Duration motion_feedback_timeout{std::chrono::milliseconds{100}};  // 0x221, 20 ms period
  Duration system_feedback_timeout{std::chrono::milliseconds{500}};  // 0x211, 100 ms period
  SensorWatch imu{true, true, std::chrono::milliseconds{50}};
  SensorWatch gps{true, false, std::chrono::milliseconds{500}};
  SensorWatch camera{false, false, std::chrono::milliseconds{300}};
  CameraFreezeWatch camera_freeze;
  double imu_stale_cap_mps = 1.0;     // VSI -> VS
  double camera_stale_cap_mps = 1.0;  // VSI -> I
  double gps_stale_cap_mps = 0.0;     // 0: GPS loss only warns (shared control does not use it)
  double no_representation_cap_mps = 0.5;  // also the cap while the learned filter is faulty
  double unknown_terrain_cap_mps = 0.5;    // novelty above the filter's threshold ...
  // ... and for this long after it was last above (hysteresis: a novelty that hovers at its
  // threshold holds the cap steady instead of toggling it tick by tick).
  Duration unknown_terrain_hold{std::chrono::seconds{1}};
  double vehicle_warning_cap_mps = 1.0;  // driver / BMS flags whose action is kSpeedLimit
  double standstill_mps = 0.05;
  std::uint16_t fault_mask = 0x07FB;  // 0x211 error bits that are a vehicle fault
  std::uint8_t driver_fault_mask = bridge::hunter::kDriverFaultMask;
  Action driver_fault_action = Action::kControlledStop;  // or kFault / kSpeedLimit
  Action bms_alarm_action = Action::kControlledStop;
  Duration foreign_command_hold{std::chrono::seconds{1}};  // flag held after a foreign frame
  std::uint32_t tx_block_limit = 5;  // consecutive frames lost to a full queue -> CAN_TX_BLOCKED
  Duration mode_grace{std::chrono::seconds{1}};  // time for the vehicle to enter CAN mode
  Duration fault_clear_hold{std::chrono::seconds{1}};
  EnableProtocolConfig enable;
  FaultClearConfig fault_clear;
};

// What the control core saw at the send boundary (previous tick).
struct TxHealth {
  bool down = false;                 // the last send failed: interface down / error
  std::uint32_t blocked_streak = 0;  // consecutive frames refused by a full transmit queue
  Reason refused{};                  // the final check refused a frame (code None: it did not)
};

struct SupervisorInputs {
  MonoTime now{};
  CommandRequest human{.source = CommandSource::kHuman};  // stamp == MonoTime{}: never received
  bool autonomy_switch = false;  // the human's autonomy switch, in the same sample as `human`
  CommandRequest planner{.source = CommandSource::kPlanner};
  VehicleFeedback vehicle{};
  SensorTimes sensors{};
  bridge::BusState bus_state = bridge::BusState::kErrorActive;  // the port, live
  TxHealth tx{};
  std::uint32_t stalled_threads = 0;  // bit per critical thread that stopped progressing
  bool shutdown = false;              // the daemon is stopping: stop under control, never engage
  FaultClearSource fault_clear_request = FaultClearSource::kNone;  // a new operator request
  const RepresentationTopic* representation_data = nullptr;        // for the filters (this tick)
  Reason filter_fault{};  // the learned filter failed this tick (code None: healthy)
  // The last tick the learned filter found the representation's novelty above its threshold
  // ({} = never).
  MonoTime novelty_high_t{};
  // Metres driven (measured speed over the control ticks, standstill left out) since the newest
  // frame whose image changed (kept by ControlCore; the camera-freeze check).
  double camera_moved_m = 0.0;
};

using FlagReasons = ReasonList<kFlagCount>;

struct Detection {
  std::uint64_t flags = 0;
  FlagReasons reasons;  // one per set flag, in Flag order
  bool feedback_seen = false;
  Reason not_ready;  // why WAITING_FOR_SENSORS cannot become READY (code None if it can)
  bool has(Flag f) const { return (flags & flag_bit(f)) != 0; }
};

struct TickResult {
  State state = State::kBoot;
  bool state_changed = false;
  Reason transition;      // reason of the change (code None when unchanged)
  Reason engage_refused;  // a release -> press in READY that could not engage, or None
  Reason autonomy;        // this tick's autonomy event (engaged, refused, takeover), or None
  CommandSource source = CommandSource::kNone;  // whose command the 0x111 carries (None: zero)
  bool autonomous = false;                      // autonomy engaged after this tick
  bool send_enable = false;                     // write 0x421 (CAN command mode) this tick
  bool send_motion = false;                     // write one 0x111 this tick
  bool send_fault_clear = false;  // write one 0x441 (code config.fault_clear.code) this tick
  Reason fault_clear;             // this tick's fault-clear event (request outcome or result)
  Command motion{};               // what the 0x111 carries
  Command filtered{};             // CommandFilter stage output, before the envelope (engaged)
  double speed_cap_mps = 0.0;
  Representation representation = Representation::kVsi;
  Action action = Action::kNone;
  std::uint64_t flags = 0;
  FlagReasons active;  // active flags with text
  ClampReasons clamps;
  // Shutdown may end: not engaged, and silent or commanding zero at measured standstill.
  bool safe_to_exit = false;
};

// Which of the tick's frames the port accepted.
struct TxReport {
  bool enable = false;
  bool motion = false;
  bool fault_clear = false;
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorConfig& config);

  // Filters run in order before the envelope (the last stage, always). Empty by default:
  // the classic envelope is the only CommandFilter today.
  void set_filters(std::span<CommandFilter* const> filters) { filters_ = filters; }

  TickResult tick(const SupervisorInputs& in);
  // After the tick's frames were handed to the port: what went out.
  void on_transmit(MonoTime now, const TxReport& sent);

  // Pure detection for the given inputs (no state change); exposed for tests and telemetry.
  Detection detect(const SupervisorInputs& in) const;
  // The policy table.
  static Action action_for(Flag f, const SupervisorConfig& cfg);

  State state() const { return state_; }
  MonoTime state_since() const { return state_since_; }
  std::uint64_t transitions() const { return transitions_; }
  bool can_enabled() const { return enable_.talking(); }
  bool engaged() const { return state_ == State::kActive || state_ == State::kDegraded; }
  bool autonomous() const { return autonomous_; }
  const Reason& last_transition() const { return last_transition_; }
  const SupervisorConfig& config() const { return cfg_; }
  const Envelope& envelope() const { return envelope_; }

 private:
  struct Policy;
  struct Motion;
  Policy policy(const Detection& d) const;
  Motion motion(const SupervisorInputs& in) const;
  void degrade(const Detection& d, TickResult& r) const;
  void step_state(const SupervisorInputs& in, const Detection& d, const Policy& p, const Motion& m,
                  TickResult& r);
  void step_ready(const SupervisorInputs& in, const Detection& d, const Policy& p, const Motion& m,
                  bool ready_ok, TickResult& r);
  void step_engaged(const SupervisorInputs& in, const Policy& p, TickResult& r);
  void step_autonomy(const SupervisorInputs& in, TickResult& r);
  Reason autonomy_refusal(const SupervisorInputs& in) const;
  void step_fault(const SupervisorInputs& in, const Policy& p, const Motion& m, TickResult& r);
  Reason engage_refusal(const SupervisorInputs& in) const;
  Command command(const SupervisorInputs& in, const Motion& m, bool filter_fault, TickResult& r);
  void go(State s, MonoTime now, const Reason& why, TickResult& r);

  // Detection, one source each.
  void detect_human(const SupervisorInputs& in, Detection& d) const;
  void detect_sensors(const SupervisorInputs& in, Detection& d, Reason& why) const;
  bool camera_frozen(const SupervisorInputs& in, Reason& why) const;
  void detect_feedback(const SupervisorInputs& in, Detection& d) const;
  void detect_vehicle(const SupervisorInputs& in, Detection& d) const;
  void detect_can(const SupervisorInputs& in, Detection& d) const;
  void detect_learned(const SupervisorInputs& in, Detection& d) const;

  SupervisorConfig cfg_;
  Envelope envelope_;
  std::span<CommandFilter* const> filters_{};
  State state_ = State::kBoot;
  MonoTime state_since_{};
  std::uint64_t transitions_ = 0;
  Reason last_transition_{};
  EngageLatch latch_;
  EngageLatch autonomy_latch_;
  bool autonomous_ = false;
  EnableProtocol enable_;
  FaultClearProtocol fault_clear_;
  MonoTime fault_clear_since_{};
  bool fault_clearing_ = false;
};

}  // namespace cahsor::daemon
