// The supervisor's three small protocols on their own (vehicle_protocols.hpp).
#include <catch2/catch.hpp>

#include <chrono>
#include <string>

#include "cahsor/daemon/vehicle_protocols.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

TEST_CASE("EngageLatch: a press counts only after a release; clear() forgets") {
  EngageLatch l;
  const MonoTime t0{1s};
  CHECK_FALSE(l.observe(true, t0));  // held: no release seen
  CHECK_FALSE(l.armed());
  CHECK_FALSE(l.observe(false, t0 + 20ms));
  CHECK(l.armed());
  CHECK(l.release_t() == t0 + 20ms);
  CHECK_FALSE(l.observe(false, t0 + 40ms));
  CHECK(l.release_t() == t0 + 20ms);  // the first release of the run is kept
  CHECK(l.observe(true, t0 + 60ms));
  l.clear();
  CHECK_FALSE(l.armed());
  CHECK_FALSE(l.observe(true, t0 + 80ms));
}

TEST_CASE("EnableProtocol: first 0x421 when ready and quiet, retries only out of CAN mode") {
  EnableProtocol p(EnableProtocolConfig{1s});
  const MonoTime t0{5s};
  CHECK_FALSE(p.due(t0, false, false));  // not ready/quiet: nothing, not talking
  CHECK_FALSE(p.talking());
  CHECK(p.due(t0, true, true));  // the first one even if the vehicle says CAN already
  CHECK(p.talking());
  CHECK(p.first_decided() == t0);
  p.on_sent(t0);
  CHECK_FALSE(p.due(t0 + 500ms, true, false));
  CHECK(p.due(t0 + 1s, true, false));
  CHECK_FALSE(p.due(t0 + 1s, true, true));    // in CAN mode: nothing to do
  CHECK_FALSE(p.due(t0 + 2s, false, false));  // engaged/moving: never
}

TEST_CASE("EnableProtocol: a first 0x421 that did not go out is retried on the next tick") {
  EnableProtocol p(EnableProtocolConfig{1s});
  const MonoTime t0{5s};
  CHECK(p.due(t0, true, false));
  CHECK(p.due(t0 + 20ms, true, false));  // never sent: due again
  // Within the first retry period of the clock too (nothing was ever sent, not "sent at 0").
  EnableProtocol early(EnableProtocolConfig{1s});
  CHECK(early.due(MonoTime{500ms}, true, false));
  CHECK(early.due(MonoTime{520ms}, true, false));
}

namespace {
struct ClearBench {
  FaultClearProtocol p{FaultClearConfig{1s, 0x00}};
  VehicleFeedback v;
  FaultClearView view;
  Reason event;
  ClearBench() {
    v.error_code = 0x0008;
    v.system_t = MonoTime{10s};
    view.now = MonoTime{10s};
    view.state = "fault";
    view.state_allows = true;
    view.feedback_fresh = true;
    view.stopped = true;
    view.vehicle_fault = true;
    view.vehicle = &v;
  }
  bool ask(FaultClearSource s = FaultClearSource::kLcm) { return p.step(s, view, event); }
};
}  // namespace

TEST_CASE("FaultClearProtocol: each refusal reason, in order") {
  ClearBench b;
  CHECK_FALSE(b.ask(FaultClearSource::kNone));
  CHECK(b.event.code == ReasonCode::kNone);
  b.view.state_allows = false;
  b.view.state = "active";
  CHECK_FALSE(b.ask());
  CHECK(b.event.view() ==
        "fault clear (LCM) refused: state active (only in fault or controlled stop)");
  b.view.state_allows = true;
  b.view.feedback_fresh = false;
  CHECK_FALSE(b.ask(FaultClearSource::kRc));
  CHECK(b.event.view() == "fault clear (RC) refused: vehicle feedback is not fresh");
  b.view.feedback_fresh = true;
  b.view.stopped = false;
  b.view.measured_mps = 0.4;
  b.view.command_mps = 0.3;
  CHECK_FALSE(b.ask());
  CHECK(b.event.view() ==
        "fault clear (LCM) refused: vehicle moving (0.400 m/s, command 0.300 m/s)");
  b.view.stopped = true;
  const Reason cause = Reason::make(ReasonCode::kBusOff, "CAN bus-off");
  b.view.cause = &cause;
  CHECK_FALSE(b.ask());
  CHECK(b.event.view() == "fault clear (LCM) refused: fault cause still present: CAN bus-off");
  b.view.cause = nullptr;
  b.view.vehicle_fault = false;
  b.v.error_code = 0;
  CHECK_FALSE(b.ask());
  CHECK(b.event.view() == "fault clear (LCM) refused: vehicle reports no fault to clear");
  b.v.error_code = 0x0004;  // a latched bit outside the fault mask is still something to clear
  CHECK(b.ask());
  CHECK(b.event.code == ReasonCode::kFaultClearSent);
}

TEST_CASE("FaultClearProtocol: one at a time until answered or the retry passed") {
  ClearBench b;
  REQUIRE(b.ask());
  b.p.on_sent(b.view.now);
  b.view.now += 500ms;
  CHECK_FALSE(b.ask());
  CHECK(b.event.view() ==
        "fault clear (LCM) refused: the previous fault clear (500 ms ago) has no answer yet");
  b.view.now += 500ms;
  CHECK(b.ask());  // the retry period passed
  b.p.on_sent(b.view.now);
  b.v.system_t = b.view.now;  // a 0x211 stamped with the 0x441 itself is no answer to it
  CHECK_FALSE(b.ask(FaultClearSource::kNone));
  CHECK(b.event.code == ReasonCode::kNone);
  b.v.system_t = b.view.now + 100ms;  // the answer: the next 0x211
  b.view.now += 100ms;
  b.view.vehicle_fault = false;
  b.v.error_code = 0;
  CHECK_FALSE(b.ask(FaultClearSource::kNone));
  CHECK(b.event.code == ReasonCode::kFaultClearDone);
  CHECK(b.event.view() == "vehicle reports state 0, error code 0x0000 after the fault clear");
  CHECK_FALSE(b.ask(FaultClearSource::kNone));  // answered once only
  CHECK(b.event.code == ReasonCode::kNone);
}

TEST_CASE("FaultClearProtocol: an answered clear is not followed by another within 100 ms") {
  // The final check refuses two 0x441 closer than kFaultClearMinInterval; the protocol must not
  // ask for one (it would become a TX_REFUSED fault instead of a refused request).
  ClearBench b;
  REQUIRE(b.ask());
  b.p.on_sent(b.view.now);
  b.v.system_t = b.view.now + 20ms;  // answered quickly, the cause still there
  b.view.now += 20ms;
  CHECK_FALSE(b.ask(FaultClearSource::kNone));
  CHECK(b.event.code == ReasonCode::kFaultClearFailed);
  b.view.now += 79ms;  // 99 ms after the first
  CHECK_FALSE(b.ask(FaultClearSource::kRc));
  CHECK(b.event.view() ==
        "fault clear (RC) refused: the previous fault clear was 99 ms ago (100 "
        "ms apart at least)");
  b.view.now += 1ms;  // exactly the spacing
  CHECK(b.ask(FaultClearSource::kRc));
}

TEST_CASE("FaultClearProtocol: names of the sources") {
  CHECK(std::string(to_string(FaultClearSource::kNone)) == "none");
  CHECK(std::string(to_string(FaultClearSource::kLcm)) == "LCM");
  CHECK(std::string(to_string(FaultClearSource::kRc)) == "RC");
}
