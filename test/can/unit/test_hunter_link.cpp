// HunterLink on a recording port and a ManualClock: detection, the enable sequence, feedback
// timeouts per frame, fault decoding. Every time is exact (no sleeping).
#include <catch2/catch.hpp>

#include <deque>

#include "cahsor/bridge/can/candump.hpp"
#include "cahsor/bridge/can/hunter_link.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using namespace cahsor::bridge::hunter;
using std::chrono::milliseconds;

namespace {

// A CanPort that records what is sent and answers with a chosen status. Receive is not used:
// the link is fed through on_frame(), as the daemon's receive thread does.
class RecordingPort final : public CanPort {
 public:
  SendResult send(const CanFrame& f) override {
    if (next_status != SendStatus::kOk) return {next_status, 1};
    sent.push_back(f);
    return {};
  }
  std::optional<ReceivedFrame> receive(Duration) override { return std::nullopt; }
  int fd() const override { return -1; }
  const std::string& uri() const override { return uri_; }
  CanPortCounters counters() const override { return {}; }
  BusState bus_state() const override { return BusState::kErrorActive; }
  std::optional<BusStateEvent> next_bus_event() override { return std::nullopt; }
  int last_rx_error() const override { return 0; }

  std::deque<CanFrame> sent;
  SendStatus next_status = SendStatus::kOk;

 private:
  std::string uri_ = "recording";
};

ReceivedFrame rx(const char* candump, MonoTime t) {
  const auto r = parse_candump_line(candump);
  REQUIRE(r.ok());
  return {r.line->frame, t};
}

}  // namespace

TEST_CASE("protocol detection: V2, V1, both, neither", "[link][detect]") {
  ManualClock clock;
  RecordingPort port;
  HunterLink link(port, clock);
  CHECK(link.protocol_version() == ProtocolVersion::kUnknown);  // neither
  link.on_frame(rx("211#0000000000000000", clock.now()));       // 0x211 is in both: no vote
  CHECK(link.protocol_version() == ProtocolVersion::kUnknown);
  link.on_frame(rx("221#0000000000000000", clock.now()));
  CHECK(link.protocol_version() == ProtocolVersion::kV2);
  link.on_frame(rx("151#0000000000000000", clock.now()));
  CHECK(link.protocol_version() == ProtocolVersion::kUnknown);  // both
  link.reset_detection();
  link.on_frame(rx("151#0000000000000000", clock.now()));
  CHECK(link.protocol_version() == ProtocolVersion::kV1);

  ProtocolDetector d;
  d.observe(CanFrame::standard(0x241));
  CHECK(d.result() == ProtocolVersion::kV2);
  ProtocolDetector e;
  e.observe(CanFrame::extended(0x221));  // not a standard frame: no vote
  e.observe(CanFrame::remote(0x151, 8));
  CHECK(e.result() == ProtocolVersion::kUnknown);
}

TEST_CASE("enable sequence: standby -> 0x421 -> command mode", "[link][enable]") {
  ManualClock clock;
  RecordingPort port;
  HunterLink link(port, clock);
  CHECK(link.enable_state() == EnableState::kIdle);
  CHECK(port.sent.empty());  // nothing is sent unless asked

  // The vehicle reports standby; then we request command mode.
  link.on_frame(rx("211#0000010200000001", clock.now()));
  CHECK(link.enable_state() == EnableState::kIdle);
  clock.advance(milliseconds(10));
  REQUIRE(link.request_command_mode().ok());
  REQUIRE(port.sent.size() == 1);
  CHECK(format_candump(port.sent.front()) == "421#0100000000000000");
  CHECK(link.enable_state() == EnableState::kRequested);

  // A stale report (received before the request) showing CAN mode does not count.
  link.on_frame(rx("211#0001010200000002", clock.now() - milliseconds(5)));
  CHECK(link.enable_state() == EnableState::kRequested);
  clock.advance(milliseconds(100));
  link.on_frame(rx("211#0000010200000003", clock.now()));  // still standby
  CHECK(link.enable_state() == EnableState::kRequested);
  clock.advance(milliseconds(100));
  link.on_frame(rx("211#0001010200000004", clock.now()));
  CHECK(link.enable_state() == EnableState::kCommandMode);

  // RC takes over (SWB to middle): Lost. The link does not resend anything by itself.
  clock.advance(milliseconds(100));
  link.on_frame(rx("211#0003010200000005", clock.now()));
  CHECK(link.enable_state() == EnableState::kLost);
  CHECK(port.sent.size() == 1);

  REQUIRE(link.request_standby().ok());
  CHECK(format_candump(port.sent.back()) == "421#0000000000000000");
  CHECK(link.enable_state() == EnableState::kIdle);
}

TEST_CASE("enable sequence: no CAN mode within enable_timeout -> Failed", "[link][enable]") {
  ManualClock clock;
  RecordingPort port;
  HunterLinkConfig cfg;
  cfg.enable_timeout = milliseconds(300);
  HunterLink link(port, clock, cfg);
  REQUIRE(link.request_command_mode().ok());
  clock.advance(milliseconds(300));
  CHECK(link.enable_state() == EnableState::kRequested);  // exactly at the limit: not yet
  clock.advance(milliseconds(1));
  CHECK(link.enable_state() == EnableState::kFailed);
  // A late confirmation is still reported truthfully.
  link.on_frame(rx("211#0001010200000001", clock.now()));
  CHECK(link.enable_state() == EnableState::kCommandMode);
}

TEST_CASE("enable request that cannot be sent leaves the state alone", "[link][enable]") {
  ManualClock clock;
  RecordingPort port;
  HunterLink link(port, clock);
  port.next_status = SendStatus::kInterfaceDown;
  const SendResult r = link.request_command_mode();
  CHECK(r.status == SendStatus::kInterfaceDown);
  CHECK(link.enable_state() == EnableState::kIdle);
}

TEST_CASE("motion, fault clear, light and version requests go out as encoded", "[link][send]") {
  ManualClock clock;
  RecordingPort port;
  HunterLink link(port, clock);
  const MotionSendResult m = link.send_motion({1.2, 0.3});
  CHECK(m.send.ok());
  CHECK_FALSE(m.clamped);
  CHECK(format_candump(port.sent.back()) == "111#04B000000000012C");
  const MotionSendResult c = link.send_motion({9.0, -1.0});
  CHECK(c.clamped);
  CHECK(format_candump(c.frame) == "111#12C000000000FE70");
  CHECK(link.send_fault_clear(kFaultClearSteerDriverComm).ok());
  CHECK(format_candump(port.sent.back()) == "441#0400000000000000");
  LightCommand l;
  l.enable = true;
  l.front_mode = 1;
  CHECK(link.send_light(l).ok());
  CHECK(format_candump(port.sent.back()) == "121#0101000000000000");
  CHECK(link.send_light(l).ok());  // the link keeps the rolling count
  CHECK(format_candump(port.sent.back()) == "121#0101000000000001");
  CHECK(link.send_version_request().ok());
  CHECK(format_candump(port.sent.back()) == "4A1#01");
  link.on_frame(rx("4A1#4853452056312E32", clock.now()));
  link.on_frame(rx("4A1#2E33000000000000", clock.now()));
  CHECK(link.version_text() == "HSE V1.2.3      ");
}

TEST_CASE("feedback timeout per expected frame", "[link][timeout]") {
  ManualClock clock;
  RecordingPort port;
  HunterLinkConfig cfg;
  cfg.timeout.fill(Duration::zero());
  cfg.timeout[static_cast<std::size_t>(Feedback::kSystemState)] = milliseconds(500);
  cfg.timeout[static_cast<std::size_t>(Feedback::kMotionState)] = milliseconds(100);
  cfg.timeout[static_cast<std::size_t>(Feedback::kActuatorHs2)] = milliseconds(100);
  HunterLink link(port, clock, cfg);
  const auto bit = [](Feedback f) { return 1U << static_cast<unsigned>(f); };

  CHECK(link.stale_mask() == 0);  // grace period from construction
  CHECK_FALSE(link.age(Feedback::kMotionState).has_value());
  clock.advance(milliseconds(101));
  CHECK(link.stale_mask() == (bit(Feedback::kMotionState) | bit(Feedback::kActuatorHs2)));

  link.on_frame(rx("221#0000000000000000", clock.now()));
  link.on_frame(rx("252#0000000000000000", clock.now()));
  link.on_frame(rx("211#0000000000000000", clock.now()));
  CHECK(link.stale_mask() == 0);
  CHECK(*link.age(Feedback::kMotionState) == Duration::zero());

  clock.advance(milliseconds(100));
  CHECK(link.stale_mask() == 0);  // exactly at the limit
  clock.advance(milliseconds(1));
  CHECK(link.is_stale(Feedback::kMotionState));
  CHECK(link.is_stale(Feedback::kActuatorHs2));
  CHECK_FALSE(link.is_stale(Feedback::kSystemState));
  CHECK_FALSE(link.is_stale(Feedback::kOdometry));  // not expected: never stale
  link.on_frame(rx("221#0000000000000000", clock.now()));
  CHECK(link.stale_mask() == bit(Feedback::kActuatorHs2));  // per frame: HS2 still missing

  clock.advance(milliseconds(400));
  CHECK((link.stale_mask() & bit(Feedback::kSystemState)) != 0);
  CHECK(link.faults().stale_mask == link.stale_mask());
  const auto names = link.faults().describe();
  CHECK(std::find(names.begin(), names.end(), "feedback_missing=system_state") != names.end());

  // A frame with the wrong DLC is not feedback.
  clock.advance(milliseconds(1));
  link.on_frame(rx("211#00", clock.now()));
  CHECK(link.is_stale(Feedback::kSystemState));
  CHECK(link.codec_counters().wrong_dlc == 1);
}

TEST_CASE("default timeouts are 5 nominal periods of the documented frames", "[link][timeout]") {
  const auto t = HunterLinkConfig::default_timeouts();
  CHECK(t[static_cast<std::size_t>(Feedback::kSystemState)] == milliseconds(500));
  CHECK(t[static_cast<std::size_t>(Feedback::kMotionState)] == milliseconds(100));
  CHECK(t[static_cast<std::size_t>(Feedback::kActuatorLs3)] == milliseconds(500));
  CHECK(t[static_cast<std::size_t>(Feedback::kBmsBasic)] == milliseconds(2500));
  CHECK(t[static_cast<std::size_t>(Feedback::kRcState)] == Duration::zero());
}

TEST_CASE("fault decoding: vehicle state, SE error bits, driver states, BMS", "[link][fault]") {
  ManualClock clock;
  RecordingPort port;
  HunterLinkConfig cfg;
  cfg.timeout.fill(Duration::zero());
  HunterLink link(port, clock, cfg);
  CHECK_FALSE(link.faults().any());
  link.on_frame(rx("211#020300F301140007", clock.now()));  // sdk vector #7 (test_hunter_codec)
  link.on_frame(rx("262#00F600230A4C0000", clock.now()));  // over-current + over-temp + enable
  link.on_frame(rx("263#010600232D400000", clock.now()));  // enable bit only: no fault
  link.on_frame(rx("362#04000000", clock.now()));          // under-voltage alarm
  const HunterFaults f = link.faults();
  CHECK(f.any());
  CHECK(f.vehicle_state == VehicleState::kException);
  CHECK(f.error_code == 0x0114);
  CHECK(f.driver_faults == std::array<std::uint8_t, 3>{0, 0x0C, 0});
  CHECK(f.bms.alarm1 == kBms1UnderVoltage);
  CHECK(f.describe() == std::vector<std::string>{"vehicle_state=exception", "se_error=rc_comm_lost",
                                                 "se_error=rear_right_driver_comm",
                                                 "se_error=motor_over_temp", "driver2_fault=0x0C",
                                                 "bms_alarm1=0x04"});
  // Faults clear when the vehicle says so.
  link.on_frame(rx("211#000100F300000008", clock.now()));
  link.on_frame(rx("262#00F6002300400000", clock.now()));
  link.on_frame(rx("362#00000000", clock.now()));
  CHECK_FALSE(link.faults().any());
}

TEST_CASE("latest values carry their reception time", "[link]") {
  ManualClock clock;
  RecordingPort port;
  HunterLink link(port, clock);
  const MonoTime t = clock.now() + milliseconds(3);
  link.on_frame(rx("221#04B000000000012C", t));
  link.on_frame(rx("241#B610F0649C000005", t));
  link.on_frame(rx("251#0BB8FFCE000186A0", t));
  link.on_frame(rx("261#0106002300400000", t));
  link.on_frame(rx("311#00003039FFFFFF9C", t));
  link.on_frame(rx("361#50640A5AFFEC010E", t));
  REQUIRE(link.motion_state());
  CHECK(link.motion_state()->value.speed_mps == 1.2);
  CHECK(link.motion_state()->rx_time == t);
  CHECK(link.rc_state()->value.swb == SwitchPos::kMiddle);
  CHECK(link.actuator_hs(1)->value.speed_rpm == 3000);
  CHECK_FALSE(link.actuator_hs(2).has_value());
  CHECK_FALSE(link.actuator_hs(0).has_value());
  CHECK_FALSE(link.actuator_hs(4).has_value());
  CHECK(link.actuator_ls(1)->value.driver_temp_c == 35);
  CHECK(link.odometry()->value.left_m == Approx(12.345));
  CHECK(link.bms_basic()->value.soc_pct == 80);
  CHECK_FALSE(link.system_state().has_value());
  CHECK_FALSE(link.bms_status().has_value());
  // Unknown ids are ignored and counted.
  const auto r = link.on_frame(rx("7AB#00", t));
  CHECK(r.status == DecodeStatus::kUnknownId);
  CHECK(link.codec_counters().unknown_id == 1);
  CHECK(link.codec_counters().decoded == 6);
}
