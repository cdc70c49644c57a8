#pragma once
// Copies an lcm-logger log without some channels (e.g. CAHSOR_SIM_TRUTH, so a simulator log is
// what a vehicle log is). Events are copied byte for byte, numbers and times kept.

#include <cstdint>
#include <string>
#include <vector>

#include "cahsor/dataset/lcm_log.hpp"

namespace cahsor::dataset {

struct StripResult {
  std::uint64_t kept = 0, dropped = 0;
  std::vector<LogError> errors;  // damage in the input (the damaged bytes are not copied)
};

// Throws std::runtime_error when a file cannot be read or written.
StripResult strip_channels(const std::string& in, const std::string& out,
                           const std::vector<std::string>& drop);

}  // namespace cahsor::dataset
