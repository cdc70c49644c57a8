#pragma once
// What the integration tests share: one daemon under test with everything around it (Rig), the
// camera peer that publishes JPEG frames, and the checks several tests make on the daemon's
// telemetry. The pieces it is made of are in harness.hpp.
#include <catch2/catch.hpp>

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cahsor/can_frame_batch_t.hpp>
#include <cahsor/supervisor_state_t.hpp>
#include <cahsor/thread_health_t.hpp>
#include <cstdio>
#include <mutex>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/bridge/camera/frame_source.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "harness.hpp"

namespace cahsor::itest {

inline constexpr std::uint16_t kDaemonPort = 21001;
inline constexpr std::uint16_t kPeerPort = 21000;

// One daemon under test with everything around it.
struct Rig {
  std::string dir;
  HunterPeer peer{kPeerPort, kDaemonPort};
  PtySensor imu{PtySensor::Kind::kImu};
  PtySensor gps{PtySensor::Kind::kGps};
  FakeNotifySocket notify;
  std::unique_ptr<Process> logger;
  std::unique_ptr<Process> daemon;
  MonoTime started{};

  // late_sensors: the IMU and GPS devices are symlinks in the work directory that appear only
  // when plug_sensors() is called (a USB device plugged in after start).
  explicit Rig(const std::string& name, const std::vector<std::string>& env = {},
               bool feedback = true, const std::string& extra_config = "",
               bool late_sensors = false) {
    dir = make_workdir(name);
    const std::string imu_dev = late_sensors ? dir + "/imu" : imu.path();
    const std::string gps_dev = late_sensors ? dir + "/gps" : gps.path();
    // An operator key in the work directory; "@KEY@" in extra_config names it.
    bridge::auth::write_key(key_path());
    std::string extra = extra_config;
    for (auto p = extra.find("@KEY@"); p != std::string::npos; p = extra.find("@KEY@"))
      extra.replace(p, 5, key_path());
    const std::string cfg = write_config(dir, imu_dev, gps_dev, kDaemonPort, kPeerPort, extra);
    peer.feedback_on = feedback;
    peer.rc_engage = false;
    peer.start();
    logger = std::make_unique<Process>(
        std::vector<std::string>{"lcm-logger", "-q", "-c", "CAHSOR_.*",
                                 std::string("--lcm-url=") + kRecordingLcmUrl, "-f",
                                 dir + "/telemetry.lcmlog"},
        std::vector<std::string>{}, dir + "/logger.log");
    std::vector<std::string> e = {"NOTIFY_SOCKET=" + notify.path(), "WATCHDOG_USEC=1000000"};
    e.insert(e.end(), env.begin(), env.end());
    started = SteadyClock::instance().now();
    daemon = std::make_unique<Process>(std::vector<std::string>{cahsord_path(), "--config", cfg}, e,
                                       dir + "/cahsord.log");
  }
  ~Rig() {
    if (daemon && current_test_failed())
      std::fprintf(stderr, "---- the daemon's log (%s), last 120 lines:\n%s\n---- end of log\n",
                   dir.c_str(), tail_lines(daemon->log(), 120).c_str());
    if (daemon) daemon->stop(SIGKILL);
    if (logger) logger->stop(SIGINT);
  }
  std::string key_path() const { return dir + "/operator.key"; }
  void plug_sensors() {
    REQUIRE(::symlink(imu.path().c_str(), (dir + "/imu").c_str()) == 0);
    REQUIRE(::symlink(gps.path().c_str(), (dir + "/gps").c_str()) == 0);
  }
  bool logged(const std::string& text) const {
    return daemon->log().find(text) != std::string::npos;
  }
  std::size_t times_logged(const std::string& text) const {
    const std::string log = daemon->log();
    std::size_t n = 0;
    for (auto p = log.find(text); p != std::string::npos; p = log.find(text, p + 1))
      ++n;
    return n;
  }
  // Every message on `channel` in the recording, decoded (each must decode whole).
  template <typename Msg>
  std::vector<Msg> recorded(const std::string& channel) const {
    std::vector<Msg> out;
    for (const auto& e : read_log(dir + "/telemetry.lcmlog")) {
      if (e.channel != channel) continue;
      Msg m;
      const int n = static_cast<int>(e.data.size());
      REQUIRE(m.decode(e.data.data(), 0, n) == n);
      out.push_back(m);
    }
    return out;
  }
  std::vector<cahsor::thread_health_t> health() const {
    return recorded<cahsor::thread_health_t>("CAHSOR_HEALTH");
  }
  bool got(const std::string& msg) {
    for (const auto& m : notify.messages())
      if (m.text.find(msg) != std::string::npos) return true;
    return false;
  }
  std::vector<double> speeds(MonoTime after = MonoTime{}) const {
    std::vector<double> v;
    for (const auto& f : peer.received()) {
      if (f.frame.id() != bridge::hunter::kIdMotionCommand || f.t < after) continue;
      const auto d = bridge::hunter::HunterCodec::decode_frame(f.frame);
      v.push_back(std::get<bridge::hunter::MotionCommand>(*d.message).speed_mps);
    }
    return v;
  }
  double last_speed() const {
    const auto v = speeds();
    return v.empty() ? -1.0 : v.back();
  }
  // Engage on the RC with a rising edge and drive at the stick value.
  // (30 s limits: a daemon under ASan on a loaded machine can take seconds to start.) As an
  // operator would, it presses again when the first press did not engage: on a loaded machine a
  // sensor can go stale for a tick while the deadman is down, the supervisor leaves READY, and the
  // held press is rightly forgotten (Defect 1). Engagement on the first press is asserted by the
  // tests of engagement, not here. Engaged is the daemon commanding a speed, whatever cap holds
  // it (before perception's first representation the filter's is 0.5 m/s, and a slow perception
  // under ASan must not read as a press that failed); then the vehicle gets above `moving`
  // (lower where a cap is below 0.5 m/s) without another press.
  void engage_and_drive(int stick, double moving = 0.5) {
    peer.rc_speed_stick = stick;
    press_until([&] { return peer.sent_speed() > 0.0; });
    REQUIRE(eventually([&] { return peer.speed() > moving; }, 30s));
  }
  // The deadman released and pressed, up to three times, until `engaged()` holds.
  template <typename Pred>
  void press_until(Pred engaged) {
    REQUIRE(eventually([&] { return peer.count(bridge::hunter::kIdMotionCommand) > 10; }, 30s));
    for (int press = 0; press < 3; ++press) {
      peer.rc_engage = false;
      std::this_thread::sleep_for(200ms);
      peer.rc_engage = true;
      if (eventually(engaged, 10s)) return;
      UNSCOPED_INFO("press " << press + 1 << " did not engage");
    }
    FAIL("three presses did not engage");
  }
  // Stops daemon and logger; returns the daemon's exit status.
  int finish() {
    const int rc = daemon->stop(SIGTERM);
    logger->stop(SIGINT);
    INFO(daemon->log());
    return rc;
  }
  std::vector<cahsor::supervisor_state_t> transitions() const {
    auto out = recorded<cahsor::supervisor_state_t>("CAHSOR_SUPERVISOR");
    std::erase_if(out, [](const cahsor::supervisor_state_t& m) { return m.reason.code == 0; });
    return out;
  }
};

inline const cahsor::thread_stat_t* thread(const cahsor::thread_health_t& h,
                                           const std::string& name) {
  for (const auto& t : h.threads)
    if (t.name == name) return &t;
  return nullptr;
}

inline bool has_transition(const std::vector<cahsor::supervisor_state_t>& ts, int to, int reason) {
  return std::any_of(ts.begin(), ts.end(),
                     [&](const auto& t) { return t.state == to && t.reason.code == reason; });
}

// From the highest command after the cut (the vehicle may still have been accelerating during the
// detection time) the commands fall monotonically to zero through intermediate values.
inline void check_ramp_to_zero(const std::vector<double>& all) {
  REQUIRE(all.size() >= 3);
  const std::vector<double> v(std::max_element(all.begin(), all.end()), all.end());
  REQUIRE(v.size() >= 3);
  CHECK(v.back() == 0.0);
  bool intermediate = false;
  for (std::size_t i = 1; i < v.size(); ++i) {
    CHECK(v[i] <= v[i - 1] + 1e-9);  // never speeds up while stopping
    intermediate = intermediate || (v[i] > 0.0 && v[i] < v.front());
  }
  CHECK(intermediate);  // a ramp, not a jump to zero
}

// WATCHDOG=1 messages the fake notify socket has received so far.
inline std::size_t watchdog_pings(Rig& r) {
  std::size_t n = 0;
  for (const auto& m : r.notify.messages())
    n += m.text == "WATCHDOG=1" ? 1 : 0;
  return n;
}

// The moment the fault hook stalled a thread, from the daemon's log (CLOCK_MONOTONIC is shared).
inline MonoTime stall_time(Rig& r) {
  MonoTime t{};
  eventually([&] {
    const std::string log = r.daemon->log();
    const auto p = log.find("stalls now (CAHSOR_TEST_STALL) t_ns=");
    if (p == std::string::npos) return false;
    t = from_ns(std::stoll(log.substr(p + 36)));
    return true;
  });
  return t;
}

// hunter-sim's camera (config/sim.yaml), on the LCM JPEG source.
inline const std::string kCameraConfig =
    "camera:\n  enabled: true\n  source: lcm\n  channel: CAHSOR_CAMERA\n  timeout_ms: 300\n"
    "  calibration:\n    width: 160\n    height: 120\n    fx: 80.0\n    fy: 80.0\n"
    "    cx: 79.5\n    cy: 59.5\n    x_m: 0.625\n    z_m: 0.58\n    pitch_deg: 30.0\n";

// Publishes solid-colour JPEG frames as image_t (the simulator's camera stands in); each frame's
// colour encodes its index, so a patch cut from it says which frame it came from.
class CameraPeer {
 public:
  struct Sent {
    std::int64_t t_ns;
    cv::Vec3d rgb;  // [0, 1]
  };
  CameraPeer() : pub_("udpm://239.255.76.67:7667?ttl=0", "CAHSOR_CAMERA") {
    REQUIRE(pub_.good());
    thread_ = std::thread([this] { loop(); });
  }
  ~CameraPeer() {
    running_ = false;
    thread_.join();
  }
  // After stream(false) returns, no further frame goes out.
  void stream(bool on) {
    std::lock_guard<std::mutex> l(mu_);
    streaming_ = on;
  }
  std::vector<Sent> sent() const {
    std::lock_guard<std::mutex> l(mu_);
    return sent_;
  }

 private:
  void loop() {
    MonoTime next = SteadyClock::instance().now();
    int k = 0;
    while (running_) {
      {
        std::lock_guard<std::mutex> l(mu_);
        if (streaming_) {
          // Distinct, JPEG-friendly solid colours (chroma subsampling keeps a flat field flat).
          const int r = 40 + (k * 37) % 180, g = 40 + (k * 71) % 180, b = 40 + (k * 13) % 180;
          const cv::Mat img(120, 160, CV_8UC3, cv::Scalar(b, g, r));
          const MonoTime t = SteadyClock::instance().now();
          if (pub_.publish(img, t))
            sent_.push_back({to_ns(t), cv::Vec3d(r / 255.0, g / 255.0, b / 255.0)});
          ++k;
        }
      }
      next += 100ms;  // 10 Hz, hunter-sim's camera rate
      std::this_thread::sleep_until(next);
    }
  }
  bridge::camera::LcmImagePublisher pub_;
  std::atomic<bool> running_{true};
  mutable std::mutex mu_;
  bool streaming_ = true;
  std::vector<Sent> sent_;
  std::thread thread_;
};

// The newest message on `channel`, if any.
template <typename Msg>
std::optional<Msg> newest(const TelemetryWatch& w, const std::string& channel) {
  const std::size_t n = w.count(channel);
  if (n == 0) return std::nullopt;
  auto v = w.decoded<Msg>(channel, n - 1);
  if (v.empty()) return std::nullopt;
  return v.back();
}

// A message on `channel` from index `from` on that satisfies `pred`.
template <typename Msg, typename Pred>
bool seen_since(const TelemetryWatch& w, const std::string& channel, std::size_t from, Pred pred) {
  for (const auto& m : w.decoded<Msg>(channel, from))
    if (pred(m)) return true;
  return false;
}

// supervisor_state_t.flags: bit (reason code - 20) per active detection flag.
constexpr std::int64_t flag(int code) {
  return std::int64_t{1} << (code - 20);
}
inline constexpr std::int64_t kCameraStaleFlag = flag(23);

// True when the daemon received an RC frame (CAHSOR_CAN_RX, batches from index `from` on) after
// `after` with SWD in `pos`.
inline bool rc_swd_seen(const TelemetryWatch& w, std::size_t from, MonoTime after,
                        bridge::hunter::SwitchPos pos) {
  for (const auto& b : w.decoded<cahsor::can_frame_batch_t>("CAHSOR_CAN_RX", from)) {
    for (const auto& f : b.frames) {
      if (f.id != static_cast<std::int32_t>(bridge::hunter::kIdRcState) || f.t_ns <= to_ns(after))
        continue;
      std::array<std::uint8_t, 8> d{};
      for (int i = 0; i < 8; ++i)
        d[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(f.data[i]);
      const auto n = static_cast<std::size_t>(std::clamp<int>(f.dlc, 0, 8));
      const auto m = bridge::hunter::HunterCodec::decode_frame(bridge::CanFrame::standard(
          bridge::hunter::kIdRcState, std::span<const std::uint8_t>(d.data(), n)));
      if (m.ok() && std::get<bridge::hunter::RcState>(*m.message).swd == pos) return true;
    }
  }
  return false;
}
}  // namespace cahsor::itest
