#pragma once
// This run's authentication epoch (published on CAHSOR_AUTH by telemetry) and the operator key,
// if any: an LCM operator message (teleop, fault clear) is accepted only when authenticated under
// both (firmware_bridge/include/cahsor/bridge/auth/message_auth.hpp).

#include <cstdint>
#include <optional>

#include "cahsor/bridge/auth/message_auth.hpp"

namespace cahsor::daemon {

struct AuthContext {
  std::int64_t epoch = 0;
  std::optional<bridge::auth::Key> key;
};

}  // namespace cahsor::daemon
