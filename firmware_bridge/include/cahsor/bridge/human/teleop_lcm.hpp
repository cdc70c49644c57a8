#pragma once
// A remote teleop stream over LCM (cahsor::teleop_cmd_t on CAHSOR_TELEOP) as a human source.
// LCM itself is unauthenticated (anything on the LAN can send to its multicast group), so every
// command must carry a valid HMAC-SHA256 under the operator key, the daemon's epoch and a rising
// counter within its session (auth/message_auth.hpp); anything else is refused and counted. The
// source is off unless configured. Commands are stamped at reception, not with the sender's
// time, so a delayed stream looks stale to the consumer.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "cahsor/bridge/auth/message_auth.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/human/human_command.hpp"

namespace cahsor::bridge::human {

struct TeleopConfig {
  bool enabled = false;  // off by default
  std::string lcm_url = "udpm://239.255.76.67:7667?ttl=0";
  std::string channel = "CAHSOR_TELEOP";
  double max_speed_mps = 1.5;                   // received values are clamped to these
  double max_steer_rad = hunter::kMaxSteerRad;  // Hunter SE inner-wheel limit
  auth::Key key;                                // the operator key
  std::int64_t epoch = 0;                       // this run of the daemon (auth_epoch_t)
};

struct TeleopCounters {
  std::uint64_t received = 0;  // authenticated commands
  std::uint64_t clamped = 0;   // non-finite or out-of-range values limited
};

// The receiving side without any I/O: one message exactly as it came off the socket is decoded,
// authenticated (auth::verify_lcm) and its values limited. TeleopLcmSource feeds it from LCM; a
// test or the fuzzer (test/fuzz/fuzz_teleop_lcm.cpp) feeds it bytes directly.
class TeleopReceiver {
 public:
  explicit TeleopReceiver(const TeleopConfig& config);
  // The command `data` carries, stamped `now`; nullopt when refused (counted in auth_counters()).
  std::optional<HumanCommand> handle(const void* data, unsigned size, MonoTime now);
  const TeleopCounters& counters() const { return counters_; }
  const auth::AuthCounters& auth_counters() const { return verifier_.counters(); }

 private:
  double max_speed_mps_;
  double max_steer_rad_;
  auth::Verifier verifier_;
  TeleopCounters counters_;
  std::uint64_t seq_ = 0;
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
  // Handles LCM traffic for up to timeout_ms; returns the newest authenticated command received,
  // if any. Without LCM it sleeps timeout_ms (a caller's loop never spins).
  std::optional<HumanCommand> poll(int timeout_ms);
  const TeleopCounters& counters() const;
  // Refused messages by kind (bad MAC, wrong epoch, replayed, ...).
  const auth::AuthCounters& auth_counters() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string error_;
};

// Publishes authenticated teleop commands (operator tools, tests): one session per publisher.
struct TeleopPublisher {
  TeleopPublisher(const std::string& lcm_url, const auth::Key& key,
                  const std::string& channel = "CAHSOR_TELEOP");
  ~TeleopPublisher();
  bool good() const;
  // Waits for the daemon's epoch (CAHSOR_AUTH); publish() needs it.
  bool wait_for_epoch(int timeout_ms);
  bool publish(const HumanCommand& cmd, const std::string& sender);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cahsor::bridge::human
