#pragma once
// The fault matrix (issue 16, section 3): one row per fault hunter-sim injects into a HIL run of
// cahsord, with the reaction the daemon's documented configuration (daemon/README.md "Safety:
// the safety core", config/sim.yaml) says it must have, and what a recording of the run shows.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cahsor::fault_matrix {

// What the daemon must do once it sees the fault.
enum class Reaction : std::uint8_t {
  kStop,          // CONTROLLED_STOP or FAULT: the command ramps to zero, the vehicle stops
  kDegrade,       // DEGRADED with a speed cap
  kWarn,          // the flag is raised, nothing else changes (state, cap)
  kIgnore,        // no flag, no state change
  kIgnoreCount,   // no flag, no state change, and a published counter rises
  kStopOrIgnore,  // either: the fault may or may not look like one the daemon detects
  kNotApplicable  // the world cannot produce it against this daemon (the row says why)
};
const char* to_string(Reaction r);

struct Row {
  std::string name;
  std::vector<std::string> faults;       // hunter-sim --fault specs; the first is the row's
  std::vector<std::string> daemon_sets;  // cahsord --set KEY=VALUE
  Reaction reaction;
  std::int16_t reason = 0;         // the reason_t code the reaction must carry
  std::vector<std::int16_t> also;  // other codes the same fault raises as well
  std::int8_t state = -1;          // supervisor_state_t.STATE_* of the reaction
  double cap_mps = 0;              // kDegrade: the cap
  std::string why;                 // the configuration behind the expectation
  // hunter-sim's driver and its options (empty: --driver line:kDriveSpeed, shared control)
  std::vector<std::string> sim_args = {};
  // A fault inside the daemon, through its test hook (a build with CAHSOR_TEST_HOOKS=ON): this
  // thread stops making progress (CAHSOR_TEST_STALL=<thread>:@<file>) kStallAfterEngageS after
  // the daemon logs that autonomy engaged; the injection time is the hook's own log line.
  std::string stall_thread = {};
};
inline constexpr double kStallAfterEngageS = 3.0;

// Every row, in the order of the list; the times of a row's faults are simulation
// seconds of a run of kRunSeconds that engages at about 1.5 s and drives at kDriveSpeed.
const std::vector<Row>& rows();
const Row* find_row(const std::string& name);
inline constexpr double kRunSeconds = 11.0;
inline constexpr double kDriveSpeed = 2.0;  // m/s: above every degradation cap (1.5)

// What one recording shows for one row.
struct Result {
  std::string row;
  bool recorded = false;  // the recording exists and has the row's injection event
  bool engaged_at_injection = false;
  double inject_s = 0;                                 // monotonic seconds of the injection
  std::optional<double> detect_ms, react_ms, safe_ms;  // from the injection
  std::int16_t reason = 0;                             // the reason published with the reaction
  std::string reason_text;
  std::string counter;              // kIgnoreCount: the counter and its rise
  bool recovered = false;           // back to ACTIVE or READY after the fault ended
  bool complete = false;            // no message lost in the recording
  std::string completeness;         // what was checked, or what was missing
  bool loss_after_publish = false;  // lost between the daemon's publish and the log file
  bool pass = false;                // reaction, reason, safe state and completeness as expected
  bool on_time = false;             // detection -> reaction within kTargetMs
  std::string verdict;              // PASS / FAIL / N/A
  std::string notes;                // why it failed, what was seen
};
inline constexpr double kTargetMs = 100.0;

Result analyze(const Row& row, const std::string& log_path);
const char* reason_name(std::int16_t code);

}  // namespace cahsor::fault_matrix
