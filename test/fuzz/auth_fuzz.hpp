#pragma once
// Shared by the harnesses of the authenticated LCM decoders (fuzz_teleop_lcm, fuzz_fault_clear).
//
// An input is a sequence of received messages, each one record:
//   [flags: 1 byte][length: 2 bytes, little-endian][length bytes: the message as received]
// (a short last record takes what is left). flags bit 0: before delivery the message's last 32
// bytes are overwritten with the MAC it should carry under the harness key, so mutations of the
// fields reach the epoch, session and counter checks behind the MAC (which random bytes never
// pass). Every delivery is judged independently by ReferenceVerifier, a plain restatement of the
// rules in message_auth.hpp; a verdict that differs from the receiver's is a finding.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <span>
#include <string>
#include <vector>

#include "cahsor/bridge/auth/message_auth.hpp"

namespace cahsor::fuzz {

namespace auth = cahsor::bridge::auth;

inline void check(bool ok) {
  if (!ok) std::abort();
}

// Fixed key and epoch: the seed corpus is signed with them (make_auth_corpus.py).
inline auth::Key fuzz_key() {
  auth::Key k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i)
    k.bytes[i] = static_cast<std::uint8_t>(0xA0 + i);
  return k;
}
inline constexpr std::int64_t kFuzzEpoch = 0x0123456789ABCDEF;

struct Record {
  bool resign;
  std::vector<std::uint8_t> bytes;
};

inline std::vector<Record> split_records(const std::uint8_t* data, std::size_t size) {
  std::vector<Record> out;
  std::size_t p = 0;
  while (p + 3 <= size && out.size() < 64) {
    const bool resign = (data[p] & 1) != 0;
    const std::size_t len = std::min<std::size_t>(data[p + 1] | (data[p + 2] << 8), size - p - 3);
    out.push_back({resign, std::vector<std::uint8_t>(data + p + 3, data + p + 3 + len)});
    p += 3 + len;
  }
  return out;
}

inline void resign(std::vector<std::uint8_t>& b, const std::string& channel) {
  if (b.size() < auth::kMacBytes) return;
  const std::size_t n = b.size() - auth::kMacBytes;
  const auto mac = auth::compute_mac(fuzz_key(), channel, std::span(b).first(n));
  std::copy(mac.begin(), mac.end(), b.begin() + static_cast<std::ptrdiff_t>(n));
}

// The rules of message_auth.hpp, written out again without sharing the receiver's code: a message
// is malformed when it does not decode or has session 0; then the MAC over everything before its
// last 32 bytes; then the epoch; then the current session's counter must rise; a session that a
// newer one replaced (the receiver remembers the last 256) is refused.
class ReferenceVerifier {
 public:
  explicit ReferenceVerifier(std::string channel) : channel_(std::move(channel)) {}

  auth::Verdict judge(bool decoded, std::span<const std::uint8_t> payload, std::int64_t epoch,
                      std::int64_t session, std::int64_t counter) {
    if (!decoded || session == 0 || payload.size() < auth::kMacBytes)
      return auth::Verdict::kMalformed;
    const std::size_t n = payload.size() - auth::kMacBytes;
    const auto mac = auth::compute_mac(fuzz_key(), channel_, payload.first(n));
    if (!std::equal(mac.begin(), mac.end(), payload.begin() + static_cast<std::ptrdiff_t>(n)))
      return auth::Verdict::kBadMac;
    if (epoch != kFuzzEpoch) return auth::Verdict::kWrongEpoch;
    if (have_session_ && session == session_) {
      if (counter <= counter_) return auth::Verdict::kReplayed;
      counter_ = counter;
      return auth::Verdict::kOk;
    }
    if (std::find(retired_.begin(), retired_.end(), session) != retired_.end())
      return auth::Verdict::kRetiredSession;
    if (have_session_) {
      retired_.push_back(session_);
      if (retired_.size() > 256) retired_.pop_front();
    }
    have_session_ = true;
    session_ = session;
    counter_ = counter;
    return auth::Verdict::kOk;
  }

 private:
  std::string channel_;
  bool have_session_ = false;
  std::int64_t session_ = 0;
  std::int64_t counter_ = 0;
  std::deque<std::int64_t> retired_;
};

// Which counter moved between two snapshots; exactly one must have, by exactly one.
inline auth::Verdict counted(const auth::AuthCounters& before, const auth::AuthCounters& after) {
  const std::uint64_t d[] = {
      after.accepted - before.accepted, after.malformed - before.malformed,
      after.bad_mac - before.bad_mac,   after.wrong_epoch - before.wrong_epoch,
      after.replayed - before.replayed, after.retired_session - before.retired_session,
  };
  const auth::Verdict v[] = {auth::Verdict::kOk,       auth::Verdict::kMalformed,
                             auth::Verdict::kBadMac,   auth::Verdict::kWrongEpoch,
                             auth::Verdict::kReplayed, auth::Verdict::kRetiredSession};
  int moved = -1;
  for (int i = 0; i < 6; ++i) {
    check(d[i] <= 1);
    if (d[i] == 1) {
      check(moved < 0);
      moved = i;
    }
  }
  check(moved >= 0);
  return v[moved];
}

}  // namespace cahsor::fuzz
