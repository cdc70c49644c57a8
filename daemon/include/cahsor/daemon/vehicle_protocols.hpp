#pragma once
// The three small protocols the supervisor runs with the operator and the vehicle, each pure and
// unit-tested on its own (time passed in):
//  - EngageLatch: a release followed by a press of the engage input, both seen while READY;
//  - EnableProtocol: when to write 0x421 (CAN command mode);
//  - FaultClearProtocol: when an operator's fault-clear request may write one 0x441, and what
//    the vehicle answered.

#include <cstdint>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/inputs.hpp"
#include "cahsor/daemon/reasons.hpp"

namespace cahsor::daemon {

// Engagement: only a release followed by a press, both observed in fresh human samples while the
// supervisor is READY. clear() on every state entry, so an edge made during FAULT, WAITING or a
// stop is forgotten (the vehicle never engages without an operator action in READY).
class EngageLatch {
 public:
  void clear() { released_ = false; }
  // A fresh sample of the input (pressed or not, its stamp) seen in the latch's state. True on a
  // press that follows a release seen there. The supervisor keeps one for engagement (the
  // deadman, READY) and one for autonomy (the autonomy switch, engaged).
  bool observe(bool pressed, MonoTime stamp);
  bool armed() const { return released_; }
  MonoTime release_t() const { return release_t_; }

 private:
  bool released_ = false;
  MonoTime release_t_{};
};

// 0x421 (CAN command mode). The first one when the supervisor is first READY with a zero
// command at measured standstill ("quiet"); from then on the daemon talks (a 0x111 every tick).
// It is repeated every `retry` only while READY and quiet and the vehicle reports another mode
// (standby after a timeout, or RC): never while engaged or ramping, so it never shares a tick
// with a moving command.
struct EnableProtocolConfig {
  Duration retry{std::chrono::seconds{1}};
};

class EnableProtocol {
 public:
  explicit EnableProtocol(const EnableProtocolConfig& c) : cfg_(c) {}
  // True when a 0x421 is due this tick.
  bool due(MonoTime now, bool ready_and_quiet, bool vehicle_in_can_mode);
  void on_sent(MonoTime now);
  bool talking() const { return talking_; }
  MonoTime first_decided() const { return first_; }

 private:
  EnableProtocolConfig cfg_;
  bool talking_ = false;
  MonoTime first_{};
  MonoTime last_sent_{};
};

// Operator fault clear (0x441): a vehicle that latches its fault bits (the Hunter does; so does
// hunter-sim) keeps reporting them after the cause is gone, so FAULT would never clear. An
// explicit operator request makes the control thread write one 0x441, and only when it is safe:
// in FAULT or CONTROLLED_STOP, with a zero command at measured standstill, with fresh vehicle
// feedback, with no fault cause the daemon can see itself (lost feedback, bus-off, e-stop, CAN
// transmit down, stalled thread, a foreign commander) and with a fault reported by the vehicle to
// clear; one at a time (a retry waits `retry` or the vehicle's answer). Every request gets a
// reason (sent/refused), and the next 0x211 after a 0x441 says whether it worked (done/failed).
enum class FaultClearSource : std::uint8_t { kNone = 0, kLcm = 1, kRc = 2 };
const char* to_string(FaultClearSource s);

// The least spacing of two 0x441 frames. The final transmit check refuses a closer one
// (tx_check.cpp), so the protocol withholds it first: an operator's request that comes sooner is
// refused with its reason, never turned into a TX_REFUSED fault.
inline constexpr Duration kFaultClearMinInterval = std::chrono::milliseconds{100};

struct FaultClearConfig {
  Duration retry{std::chrono::seconds{1}};  // no second 0x441 sooner (no answer yet)
  std::uint8_t code = 0x00;                 // 0x441 B0: SE "all non-critical faults"
};

// What a request is judged on (the supervisor fills it in).
struct FaultClearView {
  MonoTime now{};
  const char* state = "";         // the supervisor's state, for the text
  bool state_allows = false;      // FAULT or CONTROLLED_STOP
  bool feedback_fresh = false;    // 0x211 and 0x221 within their timeouts
  bool stopped = false;           // zero command at measured standstill
  double measured_mps = 0.0;      // for the text
  double command_mps = 0.0;       // for the text
  const Reason* cause = nullptr;  // a cause the daemon sees itself, or nullptr
  bool vehicle_fault = false;     // the vehicle reports a fault now
  const VehicleFeedback* vehicle = nullptr;
};

class FaultClearProtocol {
 public:
  explicit FaultClearProtocol(const FaultClearConfig& c) : cfg_(c) {}
  // The vehicle's answer to the last 0x441 (the first 0x211 after it), then this tick's request.
  // `event` receives the tick's outcome (code None if nothing happened). True: write a 0x441.
  bool step(FaultClearSource request, const FaultClearView& view, Reason& event);
  void on_sent(MonoTime now);
  const FaultClearConfig& config() const { return cfg_; }

 private:
  Reason judge(const FaultClearView& view) const;

  FaultClearConfig cfg_;
  bool pending_ = false;  // a 0x441 went out and no 0x211 answered it yet
  MonoTime sent_{};
};

}  // namespace cahsor::daemon
