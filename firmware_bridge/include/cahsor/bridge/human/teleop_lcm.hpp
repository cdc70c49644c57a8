#pragma once
// A remote teleop stream over LCM (cahsor::teleop_cmd_t on CAHSOR_TELEOP) as a human source.
// SECURITY: LCM is UNAUTHENTICATED and unencrypted. Anyone able to send to the multicast group
// can drive the vehicle. The source is therefore OFF by default (enabled = false); enable it only
// on an isolated network, keep ttl=0 (one host) unless a bridge is intended, and rely on the
// daemon's envelope and the hardware e-stop. Commands are stamped at reception, not with the
// sender's time, so a delayed stream looks stale to the consumer.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/human/human_command.hpp"

namespace cahsor::bridge::human {

struct TeleopConfig {
  bool enabled = false;  // off by default (unauthenticated)
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  std::string channel = "CAHSOR_TELEOP";
  double max_speed_mps = 1.5;                   // received values are clamped to these
  double max_steer_rad = hunter::kMaxSteerRad;  // Hunter SE inner-wheel limit
};

struct TeleopCounters {
  std::uint64_t received = 0;
  std::uint64_t decode_errors = 0;
  std::uint64_t seq_gaps = 0;       // messages missing according to the sender's seq
  std::uint64_t seq_reordered = 0;  // seq not above the previous one (dropped)
  std::uint64_t clamped = 0;        // non-finite or out-of-range values limited
};

class TeleopLcmSource {
 public:
  explicit TeleopLcmSource(TeleopConfig config, const Clock& clock = SteadyClock::instance());
  ~TeleopLcmSource();
  TeleopLcmSource(const TeleopLcmSource&) = delete;
  TeleopLcmSource& operator=(const TeleopLcmSource&) = delete;

  // false when disabled or LCM could not be opened (error()).
  bool good() const;
  const std::string& error() const { return error_; }
  // Handles LCM traffic for up to timeout_ms; returns the newest command received, if any.
  std::optional<HumanCommand> poll(int timeout_ms);
  const TeleopCounters& counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string error_;
};

// Publishes one teleop command (for operator tools, the simulator and tests).
struct TeleopPublisher {
  explicit TeleopPublisher(const std::string& lcm_url = "udpm://239.255.76.67:7667?ttl=0");
  ~TeleopPublisher();
  bool good() const;
  bool publish(const std::string& channel, const HumanCommand& cmd, const std::string& sender);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cahsor::bridge::human
