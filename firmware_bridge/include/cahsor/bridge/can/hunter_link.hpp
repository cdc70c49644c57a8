#pragma once
// HunterLink: the Hunter SE protocol on top of a CanPort. It knows the protocol, not the policy:
// it sends exactly what its caller asks for, when asked, and reports what it sees:
//  - protocol-version detection (as the SDK's ProtocolDetector: 0x151 -> V1; 0x221/0x241 -> V2;
//    both or neither -> Unknown), from frames the caller feeds it;
//  - the enable sequence: the vehicle powers up in standby and accepts only 0x421; after
//    request_command_mode() sends 0x421 = 0x01, the state is Requested until a 0x211 received
//    after the request reports CAN mode (CommandMode), or enable_timeout passes (Failed). A later
//    0x211 with another mode (RC switch, vehicle watchdog) makes it Lost. Nothing is retried here;
//  - feedback timeouts per expected frame, judged on the injected Clock against each frame's
//    reception time;
//  - decoded faults (0x211 state and SE error bits, 0x261..0x263 driver states, 0x362 BMS alarms).
//
// Threading: on_frame() from the receiving thread, send_*() from the control thread, every getter
// from any thread (one internal mutex, no allocation on on_frame/send paths).

#include <array>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge::hunter {

enum class ProtocolVersion : std::uint8_t { kUnknown, kV1, kV2 };
const char* to_string(ProtocolVersion v);

// The SDK's detection rule as a pure accumulator.
class ProtocolDetector {
 public:
  void observe(const CanFrame& f);
  ProtocolVersion result() const;
  bool v1_seen() const { return v1_; }
  bool v2_seen() const { return v2_; }
  void reset() { v1_ = v2_ = false; }

 private:
  bool v1_ = false;
  bool v2_ = false;
};

// Feedback frames whose age the link tracks.
enum class Feedback : std::uint8_t {
  kSystemState,  // 0x211, 100 ms
  kMotionState,  // 0x221, 20 ms
  kRcState,      // 0x241, period not documented for Hunter
  kActuatorHs1,  // 0x251..0x253, 20 ms
  kActuatorHs2,
  kActuatorHs3,
  kActuatorLs1,  // 0x261..0x263, 100 ms
  kActuatorLs2,
  kActuatorLs3,
  kOdometry,   // 0x311, 20 ms
  kBmsBasic,   // 0x361, 500 ms
  kBmsStatus,  // 0x362, 500 ms
};
inline constexpr std::size_t kFeedbackCount = 12;
const char* to_string(Feedback f);
std::optional<Feedback> feedback_for_id(std::uint32_t id);

struct HunterLinkConfig {
  // Age beyond which a frame counts as missing; Duration::zero() = not expected, never stale.
  // Defaults: 5 nominal periods (SE-MAN frame list) for the frames the SE documents, so one or two
  // lost frames never trip it; RC and BMS status are not expected by default.
  std::array<Duration, kFeedbackCount> timeout = default_timeouts();
  // From request_command_mode() until a 0x211 in CAN mode must have arrived.
  Duration enable_timeout = std::chrono::milliseconds(1000);

  static std::array<Duration, kFeedbackCount> default_timeouts();
};

enum class EnableState : std::uint8_t { kIdle, kRequested, kCommandMode, kFailed, kLost };
const char* to_string(EnableState s);

template <class T>
struct Stamped {
  T value;
  MonoTime rx_time;
};

struct HunterFaults {
  VehicleState vehicle_state = VehicleState::kNormal;  // from the last 0x211
  std::uint16_t error_code = 0;                        // SE bits (kSeErr*)
  std::array<std::uint8_t, 3> driver_faults{};         // 0x261..0x263 B5 & kDriverFaultMask
  BmsStatus bms{};                                     // last 0x362
  std::uint32_t stale_mask = 0;                        // bit i: Feedback(i) missing
  bool any() const;
  // One line per fault: "vehicle_state=exception", "se_error=rc_comm_lost",
  // "driver2_fault=0x04", "bms_alarm1=0x04", "feedback_missing=motion_state", ...
  std::vector<std::string> describe() const;
  friend bool operator==(const HunterFaults&, const HunterFaults&) = default;
};

struct MotionSendResult {
  SendResult send;
  bool clamped = false;
  CanFrame frame;
};

class HunterLink {
 public:
  HunterLink(CanPort& port, const Clock& clock, HunterLinkConfig config = {});

  // ---- receive side: feed every frame the port returns ----
  DecodeResult on_frame(const ReceivedFrame& rx);

  // ---- send side: exactly what is asked, nothing else ----
  SendResult request_command_mode();  // 0x421 = 0x01; EnableState -> Requested
  SendResult request_standby();       // 0x421 = 0x00; EnableState -> Idle
  MotionSendResult send_motion(const MotionCommand& cmd);
  SendResult send_fault_clear(std::uint8_t code);
  SendResult send_light(const LightCommand& cmd);  // count is set by the link (rolling)
  SendResult send_version_request();

  // ---- what it sees ----
  ProtocolVersion protocol_version() const;
  void reset_detection();
  EnableState enable_state() const;  // evaluates the enable timeout on the clock
  // Bit i set when Feedback(i) is expected and its last frame is older than its timeout (or
  // none arrived within the timeout since construction).
  std::uint32_t stale_mask() const;
  bool is_stale(Feedback f) const;
  // Age of the last frame of that kind; nullopt when none has arrived.
  std::optional<Duration> age(Feedback f) const;
  HunterFaults faults() const;

  std::optional<Stamped<SystemState>> system_state() const;
  std::optional<Stamped<MotionState>> motion_state() const;
  std::optional<Stamped<RcState>> rc_state() const;
  std::optional<Stamped<ActuatorHs>> actuator_hs(std::uint8_t motor) const;  // motor 1..3
  std::optional<Stamped<ActuatorLs>> actuator_ls(std::uint8_t motor) const;
  std::optional<Stamped<Odometry>> odometry() const;
  std::optional<Stamped<BmsBasic>> bms_basic() const;
  std::optional<Stamped<BmsStatus>> bms_status() const;
  std::string version_text() const;  // concatenated printable 0x4A1 chunks

  CodecCounters codec_counters() const;
  const HunterLinkConfig& config() const { return config_; }

 private:
  std::uint32_t stale_mask_locked(MonoTime now) const;

  CanPort& port_;
  const Clock& clock_;
  HunterLinkConfig config_;
  MonoTime created_;

  mutable std::mutex mu_;
  HunterCodec codec_;
  ProtocolDetector detector_;
  mutable EnableState enable_ = EnableState::kIdle;  // Requested -> Failed on read
  MonoTime enable_requested_{};
  std::array<std::optional<MonoTime>, kFeedbackCount> last_rx_{};
  std::optional<Stamped<SystemState>> system_;
  std::optional<Stamped<MotionState>> motion_;
  std::optional<Stamped<RcState>> rc_;
  std::array<std::optional<Stamped<ActuatorHs>>, 3> hs_{};
  std::array<std::optional<Stamped<ActuatorLs>>, 3> ls_{};
  std::optional<Stamped<Odometry>> odom_;
  std::optional<Stamped<BmsBasic>> bms_basic_;
  std::optional<Stamped<BmsStatus>> bms_status_;
  std::array<char, 128> version_{};
  std::size_t version_len_ = 0;
  std::uint8_t light_count_ = 0;
};

}  // namespace cahsor::bridge::hunter
