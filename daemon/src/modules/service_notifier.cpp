#include "cahsor/daemon/service_notifier.hpp"

#include <cstdio>

#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

using namespace std::chrono_literals;

ServiceNotifier::ServiceNotifier(const ServiceNotifierConfig& cfg, SdNotifier& sd, Channels& ch,
                                 MonoTime start)
    : cfg_(cfg),
      sd_(sd),
      ch_(ch),
      start_(start),
      gate_(ch.health),
      watchdog_(sd.watchdog_interval()),
      // A quarter of the interval, so a ping goes out well within half of it.
      check_period_(watchdog_ > Duration::zero() ? watchdog_ / 4 : Duration{250ms}),
      next_check_(start + check_period_) {}

void ServiceNotifier::step(MonoTime now) {
  const std::uint32_t stalled = ch_.health.stalled(now, cfg_.stall_timeout, start_);
  ch_.stalled.store(stalled, std::memory_order_release);
  if (stalled != last_stalled_) {
    log_new_stalls(stalled);
    last_stalled_ = stalled;
  }
  if (now >= next_check_) check(now, stalled);
  report_state();
}

void ServiceNotifier::log_new_stalls(std::uint32_t stalled) {
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(cfg_.stall_timeout);
  for (std::size_t i = 0; i < ch_.health.size(); ++i) {
    if ((stalled & ~last_stalled_) & (1U << i))
      log_error("thread '%s' stalled: no progress for > %lld ms", ch_.health[i].name.data(),
                static_cast<long long>(ms.count()));
  }
}

void ServiceNotifier::check(MonoTime now, std::uint32_t stalled) {
  next_check_ += check_period_;
  if (next_check_ < now) next_check_ = now + check_period_;
  const bool ok = gate_.check() && stalled == 0;
  watchdog_ok_.store(ok, std::memory_order_relaxed);
  if (ok && watchdog_ > Duration::zero() && sd_.watchdog())
    pings_.fetch_add(1, std::memory_order_relaxed);
  if (!ready_sent_ && ok) ready_sent_ = announce_start();
}

// True when READY=1 went out.
bool ServiceNotifier::announce_start() {
  const auto st = static_cast<State>(ch_.state.load(std::memory_order_relaxed));
  if (st == State::kBoot || st == State::kWaitingForSensors) {
    char msg[48];
    const auto us = std::chrono::duration_cast<std::chrono::microseconds>(4 * check_period_);
    std::snprintf(msg, sizeof msg, "EXTEND_TIMEOUT_USEC=%lld", static_cast<long long>(us.count()));
    sd_.send(msg);
    return false;
  }
  log_info("healthy (%s): READY=1", to_string(st));
  return sd_.ready();
}

void ServiceNotifier::report_state() {
  const std::int8_t st = ch_.state.load(std::memory_order_relaxed);
  if (st == last_state_) return;
  last_state_ = st;
  char text[96];
  std::snprintf(text, sizeof text, "%s, control %.0f Hz, CAN %s", to_string(static_cast<State>(st)),
                cfg_.control_rate_hz, cfg_.can_uri.c_str());
  sd_.status(text);
}

}  // namespace cahsor::daemon
