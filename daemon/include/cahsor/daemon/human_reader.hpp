#pragma once
// The human thread's body: a human input (gamepad, or authenticated LCM teleop) polled for the
// newest command, which goes to the human mailbox (the control thread's input) and the human ring
// (telemetry). The RC source has no such thread: CAN rx decodes 0x241 into the same mailbox.
// Real-time contract after construction: the bridge sources do not allocate per poll.

#include <memory>
#include <optional>

#include "cahsor/bridge/auth/message_auth.hpp"
#include "cahsor/bridge/human/human_command.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"

namespace cahsor::daemon {

// One human source, as the reader polls it.
class HumanInput {
 public:
  virtual ~HumanInput() = default;
  // Waits up to timeout_ms; the newest command, if one came.
  virtual std::optional<HumanCommand> poll(int timeout_ms) = 0;
};

// The source human.source names (gamepad or lcm; nullptr for rc). The LCM source needs the
// operator key and this run's epoch; a source that cannot open LCM is logged and polled anyway
// (it then only sleeps, and the command goes stale).
std::unique_ptr<HumanInput> open_human_input(const DaemonConfig& cfg,
                                             const std::optional<bridge::auth::Key>& key,
                                             std::int64_t epoch, const Clock& clock);

class HumanReader {
 public:
  HumanReader(HumanInput& input, Channels& ch) : input_(input), ch_(ch) {}
  // One poll of at most timeout_ms; true when a command was published.
  bool step(int timeout_ms);
  std::uint64_t commands() const { return commands_; }

 private:
  HumanInput& input_;
  Channels& ch_;
  std::uint64_t commands_ = 0;
};

}  // namespace cahsor::daemon
