#pragma once
// Authenticated operator messages over LCM (message_auth.hpp for the scheme): the sending side
// learns the daemon's epoch from CAHSOR_AUTH, fills the auth fields, signs and publishes; the
// receiving side decodes and verifies. Header-only over the generated LCM types, which all end
// with `int64_t epoch; int64_t session; int64_t counter; byte mac[32];`.

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cahsor/auth_epoch_t.hpp"
#include "cahsor/bridge/auth/message_auth.hpp"

namespace cahsor::bridge::auth {

// Decodes an authenticated message and verifies it; `out` is valid only on kOk.
template <class Msg>
Verdict verify_lcm(Verifier& v, const void* data, unsigned size, Msg& out) {
  if (out.decode(data, 0, static_cast<int>(size)) < 0) {
    // Counted by the verifier as malformed (an empty span never verifies).
    return v.verify({}, 0, 0, 0);
  }
  return v.verify(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(data), size),
                  out.epoch, out.session, out.counter);
}

class AuthLcmPublisher {
 public:
  AuthLcmPublisher(const std::string& lcm_url, const Key& key, std::string channel)
      : lcm_(lcm_url), signer_(key, channel), channel_(std::move(channel)) {
    if (lcm_.good()) {
      sub_ =
          lcm_subscribe(lcm_.getUnderlyingLCM(), kEpochChannel, &AuthLcmPublisher::on_epoch, this);
    }
  }
  ~AuthLcmPublisher() {
    if (sub_) lcm_unsubscribe(lcm_.getUnderlyingLCM(), sub_);
  }
  AuthLcmPublisher(const AuthLcmPublisher&) = delete;
  AuthLcmPublisher& operator=(const AuthLcmPublisher&) = delete;

  bool good() const { return lcm_.good(); }
  // Handles LCM traffic for up to timeout_ms, until the daemon's epoch is known.
  bool wait_for_epoch(int timeout_ms) {
    for (int waited = 0; !epoch_ && waited < timeout_ms && lcm_.good(); waited += 50)
      lcm_.handleTimeout(50);
    return epoch_.has_value();
  }
  std::optional<std::int64_t> epoch() const { return epoch_; }
  std::int64_t session() const { return signer_.session(); }

  // Fills the auth fields (the known epoch, this publisher's session, the next counter), signs
  // and publishes. False without an epoch or when LCM refuses.
  template <class Msg>
  bool publish(Msg& msg) {
    while (lcm_.handleTimeout(0) > 0) {
    }
    if (!epoch_) return false;
    msg.epoch = *epoch_;
    msg.session = signer_.session();
    msg.counter = signer_.next_counter();
    std::fill(std::begin(msg.mac), std::end(msg.mac), 0);
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
    if (msg.encode(buf.data(), 0, static_cast<int>(buf.size())) < 0) return false;
    signer_.sign(buf);
    return lcm_.publish(channel_, buf.data(), static_cast<unsigned>(buf.size())) == 0;
  }

 private:
  static void on_epoch(const lcm_recv_buf_t* rbuf, const char*, void* self) {
    cahsor::auth_epoch_t m;
    if (m.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size)) >= 0 && m.epoch != 0)
      static_cast<AuthLcmPublisher*>(self)->epoch_ = m.epoch;
  }

  lcm::LCM lcm_;
  Signer signer_;
  std::string channel_;
  lcm_subscription_t* sub_ = nullptr;
  std::optional<std::int64_t> epoch_;
};

}  // namespace cahsor::bridge::auth
