#include "cahsor/daemon/fault_clear_receiver.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cahsor/fault_clear_request_t.hpp>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

struct FaultClearReceiver::Lcm {
  lcm::LCM lcm;
  lcm_subscription_t* sub = nullptr;
  explicit Lcm(const std::string& url) : lcm(url) {}
  ~Lcm() {
    if (sub) lcm_unsubscribe(lcm.getUnderlyingLCM(), sub);
  }
};

FaultClearReceiver::FaultClearReceiver(const DaemonConfig& cfg, const AuthContext& auth,
                                       Channels& ch, const Clock& clock, Pacer& pacer)
    : cfg_(cfg), ch_(ch), clock_(clock), pacer_(pacer) {
  const std::string& channel = cfg.fault_clear.lcm_channel;
  if (channel.empty() || !auth.key) return;
  verifier_ = std::make_unique<bridge::auth::Verifier>(*auth.key, channel, auth.epoch);
  lcm_ = std::make_unique<Lcm>(cfg.telemetry.lcm_url);
  if (!lcm_->lcm.good()) {
    log_error("LCM %s could not be opened: %s is not accepted on LCM",
              cfg.telemetry.lcm_url.c_str(), channel.c_str());
    lcm_.reset();
    return;
  }
  // The C API directly: lcm-cpp's member-function subscription trips UBSan's vptr check.
  lcm_->sub = lcm_subscribe(
      lcm_->lcm.getUnderlyingLCM(), channel.c_str(),
      [](const lcm_recv_buf_t* rbuf, const char*, void* self) {
        static_cast<FaultClearReceiver*>(self)->on_message(rbuf->data, rbuf->data_size);
      },
      this);
  // LCM sets up its receive socket here and runs its self test (a datagram to itself). When that
  // fails (no multicast route; a firewall or IPAddressAllow= dropping the looped-back datagram)
  // it has no socket, and handleTimeout() would FD_SET(-1): glibc aborts the daemon.
  if (lcm_->sub == nullptr || lcm_->lcm.getFileno() < 0) {
    log_error("LCM %s cannot receive (its self test failed): %s is not accepted on LCM",
              cfg.telemetry.lcm_url.c_str(), channel.c_str());
    lcm_.reset();
  }
}

FaultClearReceiver::~FaultClearReceiver() = default;

bool FaultClearReceiver::listening() const {
  return lcm_ != nullptr;
}

void FaultClearReceiver::step(int timeout_ms) {
  if (!lcm_) {
    pacer_.sleep_for(std::chrono::milliseconds{timeout_ms});
    return;
  }
  lcm_->lcm.handleTimeout(timeout_ms);
}

bool FaultClearReceiver::on_message(const void* data, unsigned size) {
  if (!verifier_) return false;
  const char* channel = cfg_.fault_clear.lcm_channel.c_str();
  fault_clear_request_t req;
  const bridge::auth::Verdict v = bridge::auth::verify_lcm(*verifier_, data, size, req);
  if (v != bridge::auth::Verdict::kOk) {
    log_warn("%s: fault clear request refused: %s (%u bytes)", channel, bridge::auth::to_string(v),
             size);
    return false;
  }
  log_info("%s: fault clear requested by '%s' (session %lld, counter %lld)", channel,
           req.requester.c_str(), static_cast<long long>(req.session),
           static_cast<long long>(req.counter));
  ch_.fault_clear_lcm.write(FaultClearRequest{clock_.now(), ++accepted_});
  return true;
}

}  // namespace cahsor::daemon
