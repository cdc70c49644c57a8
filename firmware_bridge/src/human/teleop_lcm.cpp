#include "cahsor/bridge/human/teleop_lcm.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <lcm/lcm-cpp.hpp>
#include <thread>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/teleop_cmd_t.hpp"

namespace cahsor::bridge::human {

TeleopReceiver::TeleopReceiver(const TeleopConfig& config)
    : max_speed_mps_(config.max_speed_mps),
      max_steer_rad_(config.max_steer_rad),
      verifier_(config.key, config.channel, config.epoch) {}

std::optional<HumanCommand> TeleopReceiver::handle(const void* data, unsigned size, MonoTime now) {
  cahsor::teleop_cmd_t m;
  if (auth::verify_lcm(verifier_, data, size, m) != auth::Verdict::kOk) return std::nullopt;
  ++counters_.received;
  HumanCommand c;
  c.stamp = now;
  c.seq = ++seq_;
  c.source = HumanSource::kLcm;
  auto limit = [&](double v, double lim) {
    if (!std::isfinite(v)) {
      ++counters_.clamped;
      return 0.0;
    }
    const double r = std::clamp(v, -lim, lim);
    if (r != v) ++counters_.clamped;
    return r;
  };
  c.speed_mps = limit(m.speed_mps, max_speed_mps_);
  c.steer_rad = limit(m.steering_rad, max_steer_rad_);
  c.enabled = m.enabled;
  return c;
}

struct TeleopLcmSource::Impl {
  TeleopConfig config;
  const Clock* clock;
  lcm::LCM lcm;
  lcm_subscription_t* sub = nullptr;
  TeleopReceiver receiver;
  std::optional<HumanCommand> latest;

  Impl(TeleopConfig c, const Clock& clk)
      : config(std::move(c)), clock(&clk), lcm(config.lcm_url), receiver(config) {}

  // The C API directly: lcm-cpp's member-function subscription trips UBSan's vptr check
  // (a false positive in LCM 1.3.1's header), and this is all it would do.
  static void on_message(const lcm_recv_buf_t* rbuf, const char*, void* self) {
    auto* m = static_cast<Impl*>(self);
    if (auto c = m->receiver.handle(rbuf->data, rbuf->data_size, m->clock->now())) m->latest = c;
  }
};

TeleopLcmSource::TeleopLcmSource(TeleopConfig config, const Clock& clock) {
  if (!config.enabled) {
    error_ = "teleop over LCM is disabled (enable it explicitly, with an operator key)";
    return;
  }
  impl_ = std::make_unique<Impl>(std::move(config), clock);
  if (!impl_->lcm.good()) {
    error_ = "cannot open LCM at " + impl_->config.lcm_url;
    impl_.reset();
    return;
  }
  impl_->sub = lcm_subscribe(impl_->lcm.getUnderlyingLCM(), impl_->config.channel.c_str(),
                             &Impl::on_message, impl_.get());
  // LCM opens its receive socket on the first subscription and runs a self test; when that
  // fails it has no socket (and handleTimeout() would FD_SET(-1)): no source then.
  if (impl_->sub == nullptr || impl_->lcm.getFileno() < 0) {
    error_ = "LCM at " + impl_->config.lcm_url + " cannot receive (its self test failed)";
    if (impl_->sub) lcm_unsubscribe(impl_->lcm.getUnderlyingLCM(), impl_->sub);
    impl_.reset();
    return;
  }
  lcm_subscription_set_queue_capacity(impl_->sub, 100);
}

TeleopLcmSource::~TeleopLcmSource() {
  if (impl_ && impl_->sub) lcm_unsubscribe(impl_->lcm.getUnderlyingLCM(), impl_->sub);
}

bool TeleopLcmSource::good() const {
  return impl_ != nullptr;
}

std::optional<HumanCommand> TeleopLcmSource::poll(int timeout_ms) {
  if (!impl_) {
    std::this_thread::sleep_for(std::chrono::milliseconds{timeout_ms});
    return std::nullopt;
  }
  impl_->latest.reset();
  if (impl_->lcm.handleTimeout(timeout_ms) > 0) {
    while (impl_->lcm.handleTimeout(0) > 0) {
    }
  }
  return impl_->latest;
}

const TeleopCounters& TeleopLcmSource::counters() const {
  static const TeleopCounters kNone{};
  return impl_ ? impl_->receiver.counters() : kNone;
}

const auth::AuthCounters& TeleopLcmSource::auth_counters() const {
  static const auth::AuthCounters kNone{};
  return impl_ ? impl_->receiver.auth_counters() : kNone;
}

struct TeleopPublisher::Impl {
  Impl(const std::string& url, const auth::Key& key, const std::string& channel)
      : pub(url, key, channel) {}
  auth::AuthLcmPublisher pub;
};

TeleopPublisher::TeleopPublisher(const std::string& lcm_url, const auth::Key& key,
                                 const std::string& channel)
    : impl_(std::make_unique<Impl>(lcm_url, key, channel)) {}
TeleopPublisher::~TeleopPublisher() = default;
bool TeleopPublisher::good() const {
  return impl_->pub.good();
}
bool TeleopPublisher::wait_for_epoch(int timeout_ms) {
  return impl_->pub.wait_for_epoch(timeout_ms);
}

bool TeleopPublisher::publish(const HumanCommand& cmd, const std::string& sender) {
  cahsor::teleop_cmd_t m;
  m.t_ns = to_ns(cmd.stamp);
  m.sender = sender;
  m.speed_mps = cmd.speed_mps;
  m.steering_rad = cmd.steer_rad;
  m.enabled = cmd.enabled;
  return impl_->pub.publish(m);
}

}  // namespace cahsor::bridge::human
