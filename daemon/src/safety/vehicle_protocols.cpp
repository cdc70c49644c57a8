#include "cahsor/daemon/vehicle_protocols.hpp"

#include <chrono>

namespace cahsor::daemon {

const char* to_string(FaultClearSource s) {
  switch (s) {
    case FaultClearSource::kNone:
      return "none";
    case FaultClearSource::kLcm:
      return "LCM";
    case FaultClearSource::kRc:
      return "RC";
  }
  return "?";
}

bool EngageLatch::observe(bool pressed, MonoTime stamp) {
  if (!pressed) {
    if (!released_) release_t_ = stamp;
    released_ = true;
    return false;
  }
  return released_;
}

bool EnableProtocol::due(MonoTime now, bool ready_and_quiet, bool vehicle_in_can_mode) {
  if (!ready_and_quiet) return false;
  if (!talking_) {
    talking_ = true;
    first_ = now;
    return true;
  }
  if (vehicle_in_can_mode) return false;
  return never(last_sent_) || now - last_sent_ >= cfg_.retry;
}

void EnableProtocol::on_sent(MonoTime now) {
  last_sent_ = now;
}

bool FaultClearProtocol::step(FaultClearSource request, const FaultClearView& view, Reason& event) {
  event = Reason{};
  const VehicleFeedback& v = *view.vehicle;
  if (pending_ && v.system_t > sent_) {
    pending_ = false;
    event = Reason::make(
        view.vehicle_fault ? ReasonCode::kFaultClearFailed : ReasonCode::kFaultClearDone,
        "vehicle reports state %u, error code 0x%04x after the fault clear",
        unsigned{v.vehicle_state_raw}, unsigned{v.error_code});
  }
  if (request == FaultClearSource::kNone) return false;
  const Reason refusal = judge(view);
  if (refusal.code != ReasonCode::kNone) {
    event = Reason::make(ReasonCode::kFaultClearRefused, "fault clear (%s) refused: %s",
                         to_string(request), refusal.text.data());
    return false;
  }
  event = Reason::make(ReasonCode::kFaultClearSent,
                       "fault clear (%s): 0x441 code 0x%02x at standstill, vehicle state %u, "
                       "error code 0x%04x",
                       to_string(request), unsigned{cfg_.code}, unsigned{v.vehicle_state_raw},
                       unsigned{v.error_code});
  return true;
}

Reason FaultClearProtocol::judge(const FaultClearView& view) const {
  const VehicleFeedback& v = *view.vehicle;
  const ReasonCode c = ReasonCode::kFaultClearRefused;
  if (!view.state_allows)
    return Reason::make(c, "state %s (only in fault or controlled stop)", view.state);
  if (pending_ && view.now - sent_ < cfg_.retry)
    return Reason::make(c, "the previous fault clear (%.0f ms ago) has no answer yet",
                        to_ms(view.now - sent_));
  if (sent_ != MonoTime{} && view.now - sent_ < kFaultClearMinInterval)
    return Reason::make(c, "the previous fault clear was %.0f ms ago (%.0f ms apart at least)",
                        to_ms(view.now - sent_), to_ms(kFaultClearMinInterval));
  if (!view.feedback_fresh) return Reason::make(c, "vehicle feedback is not fresh");
  if (!view.stopped)
    return Reason::make(c, "vehicle moving (%.3f m/s, command %.3f m/s)", view.measured_mps,
                        view.command_mps);
  if (view.cause != nullptr)
    return Reason::make(c, "fault cause still present: %s", view.cause->text.data());
  if (!view.vehicle_fault && v.error_code == 0)
    return Reason::make(c, "vehicle reports no fault to clear");
  return Reason{};
}

void FaultClearProtocol::on_sent(MonoTime now) {
  pending_ = true;
  sent_ = now;
}

}  // namespace cahsor::daemon
