#pragma once
// The LCM fault-clear receiver, the writer of ch.fault_clear_lcm: operator requests on
// fault_clear.lcm_channel (fault_clear_request_t), each authenticated under the operator key and
// this run's epoch (replays and forgeries are refused and logged), become one FaultClearRequest
// each. Whether a request is acted on is the safety core's decision (FaultClearProtocol), not
// this module's. Runs in its own light thread; not a hot path (LCM decoding allocates).

#include <cstdint>
#include <memory>

#include "cahsor/daemon/auth_context.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/thread_runner.hpp"

namespace cahsor::daemon {

class FaultClearReceiver {
 public:
  // Subscribes when fault_clear.lcm_channel is set and the key is loaded; a failure (LCM cannot
  // be opened or cannot receive) is logged with the URL and the channel, and nothing is accepted.
  FaultClearReceiver(const DaemonConfig& cfg, const AuthContext& auth, Channels& ch,
                     const Clock& clock, Pacer& pacer);
  ~FaultClearReceiver();
  FaultClearReceiver(const FaultClearReceiver&) = delete;
  FaultClearReceiver& operator=(const FaultClearReceiver&) = delete;

  bool listening() const;
  // Handles the requests arriving within timeout_ms (waits that long when not listening).
  void step(int timeout_ms);
  // One message as received on the channel: true when it was authentic and became a request.
  bool on_message(const void* data, unsigned size);
  std::int64_t accepted() const { return accepted_; }

 private:
  struct Lcm;
  const DaemonConfig& cfg_;
  Channels& ch_;
  const Clock& clock_;
  Pacer& pacer_;
  std::unique_ptr<bridge::auth::Verifier> verifier_;
  std::unique_ptr<Lcm> lcm_;
  std::int64_t accepted_ = 0;
};

}  // namespace cahsor::daemon
