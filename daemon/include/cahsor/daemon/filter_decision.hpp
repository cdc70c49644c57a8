#pragma once
// What the shared-control filter decided in one control tick (daemon/src/learned/
// shared_control_filter.hpp): carried in the tick record to telemetry, published as
// filter_decision_t on CAHSOR_FILTER. Trivially copyable, fixed size (crosses the SPSC ring).

#include <array>
#include <cstdint>
#include <type_traits>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/command_filter.hpp"
#include "cahsor/daemon/reasons.hpp"

namespace cahsor::daemon {

// filter_decision_t.OUTCOME_*
enum class FilterOutcome : std::int8_t {
  kNotRun = 0,      // the filter did not run this tick (not engaged, or no filter configured)
  kPassed = 1,      // the human's command is predicted feasible: passed unchanged
  kAdjusted = 2,    // the nearest feasible candidate replaced it
  kNoFeasible = 3,  // nothing feasible: the slowest safe command toward a stop
  kBypass = 4,      // no representation in force, or its data stale/absent: passed through
  kFault = 5,       // the model failed (error, non-finite value): passed through, envelope only
};
const char* to_string(FilterOutcome o);

// The constraint that decided (filter_decision_t.BINDING_*): the head whose prediction for the
// human's command exceeds its limit by the largest factor (kNone when the human's is feasible).
enum class Binding : std::int8_t { kNone = 0, kSliding = 1, kRoll = 2, kBumpiness = 3 };
const char* to_string(Binding b);

struct FilterDecision {
  MonoTime t{};  // the tick it was made for (FilterContext::now)
  FilterOutcome outcome = FilterOutcome::kNotRun;
  Representation representation = Representation::kNone;
  Binding binding = Binding::kNone;
  Command human{};   // the command the filter was given
  Command chosen{};  // what it returned (before the envelope)
  // Predicted (sliding m/s, roll rad/s², bumpiness m/s³), physical, for the human's command
  // (clamped to the cap and steering limit) and for the chosen one; NaN where not evaluated.
  std::array<float, 3> predicted_human{};
  std::array<float, 3> predicted_chosen{};
  std::array<float, 3> limits{};  // the thresholds on |sliding|, |roll|, |bumpiness|
  float novelty = 0.0f;           // of the representation in force (perception's score)
  float novelty_threshold = 0.0f;
  bool novelty_high = false;
  std::int32_t candidates = 0;  // evaluated this tick
  std::int32_t feasible = 0;    // of them, predicted under every limit
  std::int64_t compute_ns = 0;  // time filter() took
  std::uint64_t representation_seq = 0;
  MonoTime representation_stamp{};  // the older stamp of the data used
  Reason reason{};                  // what happened, in words (code None when passed)
};

static_assert(std::is_trivially_copyable_v<FilterDecision>);

// What the control core reads back from a learned filter after each tick: the decision for the
// tick record, and for the supervisor's next tick whether the filter could judge (fault, code
// None when healthy) and whether the ground is novel. Control thread only.
class FilterReport {
 public:
  virtual ~FilterReport() = default;
  virtual const FilterDecision& decision() const noexcept = 0;
  virtual const Reason& fault() const noexcept = 0;
  virtual bool novelty_high() const noexcept = 0;
};

}  // namespace cahsor::daemon
