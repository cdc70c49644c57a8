#pragma once
// CommandFilter: the stage between the human's command and the vehicle. The control thread runs
// the configured filters in order on the human's command; the safety envelope (Envelope, owned by
// the supervisor) is always the last one, and the final transmit check (TxCheck) re-validates the
// frame it becomes. Today the envelope is the only implementation; the CAHSOR filter
// (argmin ||u - u_H|| under predicted roll/slide/bump limits) plugs in here, outside the safety
// core.
//
// Real-time contract: filter() and reset() run in the control thread at 50 Hz; they must not
// allocate, lock or block.

#include <cstdint>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/inputs.hpp"
#include "cahsor/daemon/reasons.hpp"

namespace cahsor::daemon {

// A speed / inner-wheel steering pair: what one 0x111 carries. One type from filter to frame.
using Command = bridge::hunter::MotionCommand;

// Which terrain representation the learned filter may use (supervisor_state_t.REPR_*).
enum class Representation : std::int8_t { kVsi = 0, kVs = 1, kI = 2, kNone = 3 };
const char* to_string(Representation r);

using ClampReasons = ReasonList<8>;

struct RepresentationTopic;  // topics.hpp (the learned filter's input; not part of the safety core)

struct FilterContext {
  MonoTime now{};
  double dt_s = 0.02;          // nominal control period (limits are per frame)
  double speed_cap_mps = 0.0;  // cap in force (limits, degradations); always >= 0
  bool stopping = false;       // controlled stop: target is standstill, stop deceleration applies
  Representation representation = Representation::kVsi;
  const VehicleFeedback* vehicle = nullptr;
  // The terrain representation perception published, as read once this tick (nullptr: none).
  const RepresentationTopic* representation_data = nullptr;
};

class CommandFilter {
 public:
  virtual ~CommandFilter() = default;
  virtual const char* name() const noexcept = 0;
  // Returns the admissible command closest to `desired`; appends a reason for every change.
  virtual Command filter(const Command& desired, const FilterContext& ctx,
                         ClampReasons& reasons) noexcept = 0;
  // Forget history; `current` is what the vehicle is doing now (the output continues from it).
  virtual void reset(const Command& current) noexcept = 0;
  // The command a 0x111 carried to the vehicle this period (after every filter and the envelope):
  // the learned filter's command history. Default: not needed.
  virtual void sent(const Command& /*command*/) noexcept {}
};

}  // namespace cahsor::daemon
