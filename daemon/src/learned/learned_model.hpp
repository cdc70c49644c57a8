#pragma once
// Start-up of the learned parts: the weight file named by model.weights, checked against the
// daemon's configuration, and the shared-control filter's settings resolved against it. Runs
// before any thread starts; every problem is a ConfigError naming the configuration file, the
// key and the weight file, so cahsord refuses to start with one clear line.

#include <memory>

#include "cahsor/daemon/config.hpp"
#include "cahsor/models/networks.hpp"
#include "shared_control_filter.hpp"

namespace cahsor::daemon {

// Loads and checks model.weights: a file the loader refuses (WeightFileError), a variant-"random"
// file without model.allow_random, a command_period_s that is not the control period, or a file
// without the head set its users need (filter.enabled: vsi; planner.mode cahsor: vs).
std::unique_ptr<const models::Model> load_model(
    const DaemonConfig& c, const models::Kernels& kernels = models::default_kernels());

// filter.* with the weight file's defaults where a limit or threshold is 0; distance scales and
// the steering limit from limits.*.
SharedControlConfig shared_control_config(const DaemonConfig& c, const models::Model& m);

}  // namespace cahsor::daemon
