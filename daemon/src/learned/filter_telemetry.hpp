#pragma once
// The shared-control filter's decision as LCM (filter_decision_t on CAHSOR_FILTER,
// daemon/lcmtypes/CHANNELS.md). Telemetry calls this for every tick record whose filter ran.

#include <cahsor/filter_decision_t.hpp>

#include <cstdint>
#include <string>

#include "cahsor/daemon/filter_decision.hpp"
#include "cahsor/models/metadata.hpp"

namespace cahsor::daemon {

inline constexpr const char* kFilterChannel = "CAHSOR_FILTER";

// "<variant>@<first 12 of training.git_commit>": which weights decided.
std::string model_id(const models::ModelMetadata& m);

// Fills `o` (its strings reuse their capacity: after the first message nothing allocates unless
// a reason's text is longer than any before).
void to_lcm(const FilterDecision& d, MonoTime t, std::uint64_t tick, const std::string& model,
            filter_decision_t& o);

}  // namespace cahsor::daemon
