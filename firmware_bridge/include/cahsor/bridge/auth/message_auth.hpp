#pragma once
// Authentication of operator messages on LCM (teleop commands, fault-clear requests). LCM itself
// is unauthenticated and joins its multicast group on every interface, so anything on the LAN
// could otherwise drive the vehicle or clear its faults.
//
// Every authenticated LCM type ends with `int64_t epoch; int64_t session; int64_t counter;
// byte mac[32];` (see the .lcm files). The MAC is HMAC-SHA256 (libsodium) with a 32-byte key
// shared by operator and vehicle, over "cahsor-auth-v1", a NUL, the channel name, a NUL and the
// message's LCM encoding up to (not including) the mac bytes, which are its last 32 bytes.
// Replays are refused three ways:
//  - epoch: a random number the receiving daemon draws at start and publishes (auth_epoch_t on
//    CAHSOR_AUTH); a message made for another run of the daemon is refused;
//  - session: a random number the sender draws at start; a new session retires the previous
//    one, and a retired session is refused for the rest of the run;
//  - counter: strictly rising within a session.
// A sender that restarts simply starts a new session: no operator is locked out, and no forged
// counter can be accepted without the key.

#include <array>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

namespace cahsor::bridge::auth {

inline constexpr std::size_t kKeyBytes = 32;
inline constexpr std::size_t kMacBytes = 32;
inline constexpr const char* kEpochChannel = "CAHSOR_AUTH";

class AuthError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Key {
  std::array<std::uint8_t, kKeyBytes> bytes{};
};

// A key file holds 64 hexadecimal digits (optionally followed by a newline). It must be a regular
// file owned by root or by the reading user and neither readable nor writable by group or others;
// otherwise AuthError names the path and what is wrong.
Key load_key(const std::string& path);
// Writes a new random key (mode 0600). Refuses to overwrite an existing file.
void write_key(const std::string& path);

// A random 63-bit number (never 0): epochs and sessions.
std::int64_t random_id();

std::array<std::uint8_t, kMacBytes> compute_mac(const Key& key, std::string_view channel,
                                                std::span<const std::uint8_t> signed_bytes);

enum class Verdict : std::uint8_t {
  kOk,
  kMalformed,       // shorter than a MAC, or the fields could not be decoded
  kBadMac,          // wrong key or altered bytes
  kWrongEpoch,      // made for another run of the receiver
  kReplayed,        // counter not above the session's last
  kRetiredSession,  // a session that a newer one replaced
};
const char* to_string(Verdict v);

struct AuthCounters {
  std::uint64_t accepted = 0;
  std::uint64_t malformed = 0;
  std::uint64_t bad_mac = 0;
  std::uint64_t wrong_epoch = 0;
  std::uint64_t replayed = 0;
  std::uint64_t retired_session = 0;
};

// The receiving side of one channel. Not thread-safe (one receiving thread per channel).
class Verifier {
 public:
  Verifier(const Key& key, std::string channel, std::int64_t epoch);
  // `payload`: the message exactly as received; epoch/session/counter: its decoded fields.
  // kOk commits the (session, counter) so the same message is never accepted twice.
  Verdict verify(std::span<const std::uint8_t> payload, std::int64_t epoch, std::int64_t session,
                 std::int64_t counter);
  const AuthCounters& counters() const { return counters_; }
  std::int64_t epoch() const { return epoch_; }

 private:
  Verdict judge(std::span<const std::uint8_t> payload, std::int64_t epoch, std::int64_t session,
                std::int64_t counter) const;

  Key key_;
  std::string channel_;
  std::int64_t epoch_;
  std::int64_t session_ = 0;  // 0: none yet
  std::int64_t counter_ = 0;
  static constexpr std::size_t kRetired = 256;
  std::array<std::int64_t, kRetired> retired_{};  // ring of replaced sessions
  std::size_t retired_next_ = 0;
  AuthCounters counters_;
};

// The sending side of one channel: a fresh session, a rising counter, the MAC.
class Signer {
 public:
  Signer(const Key& key, std::string channel);
  std::int64_t session() const { return session_; }
  std::int64_t next_counter() { return ++counter_; }
  // Writes the MAC into the last kMacBytes of an encoded message (whose mac field was zero).
  void sign(std::span<std::uint8_t> encoded) const;

 private:
  Key key_;
  std::string channel_;
  std::int64_t session_;
  std::int64_t counter_ = 0;
};

}  // namespace cahsor::bridge::auth
