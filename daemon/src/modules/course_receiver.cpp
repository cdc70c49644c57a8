#include "cahsor/daemon/course_receiver.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cahsor/course_request_t.hpp>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/daemon/log.hpp"
#include "cahsor/daemon/planner/course_request.hpp"

namespace cahsor::daemon {

struct CourseReceiver::Lcm {
  lcm::LCM lcm;
  lcm_subscription_t* sub = nullptr;
  explicit Lcm(const std::string& url) : lcm(url) {}
  ~Lcm() {
    if (sub) lcm_unsubscribe(lcm.getUnderlyingLCM(), sub);
  }
};

CourseReceiver::CourseReceiver(const DaemonConfig& cfg, const AuthContext& auth, Channels& ch,
                               const Clock& clock, Pacer& pacer)
    : cfg_(cfg), ch_(ch), clock_(clock), pacer_(pacer) {
  const std::string& channel = cfg.planner.course_channel;
  if (channel.empty() || !auth.key) return;
  verifier_ = std::make_unique<bridge::auth::Verifier>(*auth.key, channel, auth.epoch);
  lcm_ = std::make_unique<Lcm>(cfg.telemetry.lcm_url);
  if (!lcm_->lcm.good()) {
    log_error("LCM %s could not be opened: %s is not accepted on LCM",
              cfg.telemetry.lcm_url.c_str(), channel.c_str());
    lcm_.reset();
    return;
  }
  // The C API directly, as FaultClearReceiver (lcm-cpp's member subscription trips UBSan).
  lcm_->sub = lcm_subscribe(
      lcm_->lcm.getUnderlyingLCM(), channel.c_str(),
      [](const lcm_recv_buf_t* rbuf, const char*, void* self) {
        static_cast<CourseReceiver*>(self)->on_message(rbuf->data, rbuf->data_size);
      },
      this);
  // No receive socket (LCM's self test failed): handleTimeout() would FD_SET(-1).
  if (lcm_->sub == nullptr || lcm_->lcm.getFileno() < 0) {
    log_error("LCM %s cannot receive (its self test failed): %s is not accepted on LCM",
              cfg.telemetry.lcm_url.c_str(), channel.c_str());
    lcm_.reset();
  }
}

CourseReceiver::~CourseReceiver() = default;

bool CourseReceiver::listening() const {
  return lcm_ != nullptr;
}

void CourseReceiver::step(int timeout_ms) {
  if (!lcm_) {
    pacer_.sleep_for(std::chrono::milliseconds{timeout_ms});
    return;
  }
  lcm_->lcm.handleTimeout(timeout_ms);
}

bool CourseReceiver::on_message(const void* data, unsigned size) {
  if (!verifier_) return false;
  const char* channel = cfg_.planner.course_channel.c_str();
  course_request_t req;
  const bridge::auth::Verdict v = bridge::auth::verify_lcm(*verifier_, data, size, req);
  if (v != bridge::auth::Verdict::kOk) {
    log_warn("%s: course refused: %s (%u bytes)", channel, bridge::auth::to_string(v), size);
    ++refused_;
    return false;
  }
  planner::CourseRequest out;
  if (const char* why = planner::course_from_lcm(req, clock_.now(), out)) {
    log_warn("%s: course from '%s' refused: %s", channel, req.requester.c_str(), why);
    ++refused_;
    return false;
  }
  log_info("%s: new course of %d waypoints%s from '%s' (session %lld, counter %lld)", channel,
           out.count, out.loop ? " (loop)" : "", req.requester.c_str(),
           static_cast<long long>(req.session), static_cast<long long>(req.counter));
  ch_.course_request.write(out);
  ++accepted_;
  return true;
}

}  // namespace cahsor::daemon
