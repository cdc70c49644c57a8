#pragma once
// Harness for the integration tests: the REAL cahsord binary against
//  - a scripted Hunter SE peer on the UDP CAN backend (cannelloni format, loopback),
//  - WitMotion IMU and u-blox GPS streams on ptys,
//  - a fake systemd notify socket,
//  - lcm-logger recording the telemetry, decoded afterwards with the generated types.
// Every test runs inside tools/netns-run (a private network namespace).

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/clock.hpp"

namespace cahsor::itest {

using namespace std::chrono_literals;

struct RxFrame {
  MonoTime t;
  bridge::CanFrame frame;
};

// The vehicle: 0x221 every 20 ms, 0x211 every 100 ms, RC 0x241 every 20 ms (while rc_on); obeys
// 0x421 (standby -> CAN mode, unless accepts_enable is off) and integrates 0x111 speed with a
// first-order lag. rc_mode: the operator took over with the RC (SWB): 0x211 reports RC mode and
// the vehicle follows the RC stick, ignoring 0x111; leaving it drops to standby (0x421 again).
class HunterPeer {
 public:
  HunterPeer(std::uint16_t local_port, std::uint16_t daemon_port);
  ~HunterPeer();
  void start();
  void stop();

  // Scripting (any thread).
  std::atomic<bool> feedback_on{true};
  std::atomic<bool> rc_on{true};
  std::atomic<bool> rc_engage{true};   // SWA down
  std::atomic<int> rc_speed_stick{0};  // left stick V, -100..100
  std::atomic<int> error_code{0};      // the fault present now
  std::atomic<int> vehicle_state{0};
  // Like the real firmware (and hunter-sim): a fault stays reported in 0x211 after its cause is
  // gone, until a 0x441 clears what is no longer present.
  std::atomic<bool> latch_faults{false};
  std::atomic<bool> rc_swd_down{false};    // SWD position (the fault-clear gesture switch in tests)
  std::atomic<bool> accepts_enable{true};  // false: stays in standby whatever 0x421 says
  std::atomic<bool> rc_mode{false};        // RC takeover (see above)
  std::atomic<bool> freeze_rc_count{false};  // 0x241 B7 stops advancing (a receiver stuck)
  void inject_bus_off();

  std::vector<RxFrame> received() const;  // every frame the daemon sent, with reception time
  std::size_t count(std::uint32_t id) const;
  double speed() const { return speed_.load(); }
  double sent_speed() const { return sent_speed_.load(); }  // the newest 0x111's, obeyed or not
  int control_mode() const { return mode_.load(); }

 private:
  void loop();
  std::unique_ptr<bridge::CanPort> port_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  std::atomic<double> speed_{0.0};
  std::atomic<double> cmd_{0.0};
  std::atomic<double> sent_speed_{0.0};
  std::atomic<int> mode_{0};
  std::atomic<bool> bus_off_{false};
  std::atomic<int> latched_{0};
  bool was_rc_ = false;  // loop thread only
  mutable std::mutex mu_;
  std::vector<RxFrame> rx_;
};

// A pty whose slave path goes into the daemon's config; a thread writes a sensor stream.
class PtySensor {
 public:
  enum class Kind { kImu, kGps };
  explicit PtySensor(Kind kind);
  ~PtySensor();
  const std::string& path() const { return path_; }
  std::atomic<bool> streaming{true};

 private:
  void loop();
  Kind kind_;
  int master_ = -1, slave_ = -1;
  std::string path_;
  std::atomic<bool> running_{true};
  std::thread thread_;
};

// The systemd side of sd_notify.
class FakeNotifySocket {
 public:
  FakeNotifySocket();
  ~FakeNotifySocket();
  const std::string& path() const { return path_; }
  // Messages received so far (drains the socket), each with its arrival time.
  struct Msg {
    MonoTime t;
    std::string text;
  };
  std::vector<Msg> messages();

 private:
  int fd_ = -1;
  std::string path_;
  std::mutex mu_;
  std::vector<Msg> got_;
  std::atomic<bool> running_{true};
  std::thread thread_;  // drains the socket like systemd does
};

// A child process (cahsord, lcm-logger) with its stderr captured to a file.
class Process {
 public:
  Process(std::vector<std::string> argv, std::vector<std::string> env, const std::string& log_path);
  ~Process();
  pid_t pid() const { return pid_; }
  bool alive();
  // SIGTERM (or the given signal), wait; returns the exit status (or 128+signal).
  int stop(int sig = 15);
  int wait();
  std::string log() const;

 private:
  pid_t pid_ = -1;
  std::string log_path_;
  int status_ = -1;
  bool reaped_ = false;
};

// True once an assertion of the running test case has failed (a Catch listener in harness.cpp
// keeps it): a Rig that goes out of scope then prints what the daemon logged, so a CI run that
// fails says why (its work directory is gone with the CI machine).
bool current_test_failed();

// The last `max_lines` lines of `text`.
std::string tail_lines(const std::string& text, std::size_t max_lines);

// A fresh working directory under /tmp for one test, never one an earlier run left behind.
std::string make_workdir(const std::string& name);
std::string write_config(const std::string& dir, const std::string& imu, const std::string& gps,
                         std::uint16_t daemon_port, std::uint16_t peer_port,
                         const std::string& extra = "");
std::string cahsord_path();
// Polls `pred` every 10 ms up to `limit`; true when it held. The limit only bounds a hung test.
template <typename Pred>
bool eventually(Pred pred, Duration limit = 10s) {
  const MonoTime end = SteadyClock::instance().now() + limit;
  while (SteadyClock::instance().now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return pred();
}

// The tests' LCM URL for receivers that must not lose a message (lcm-logger, TelemetryWatch): a
// 4 MiB socket buffer. Every receiver gets every channel of the group, camera frames included, and
// the kernel's default 208 KiB overflowed on a loaded machine (a perception record went missing).
inline constexpr const char* kRecordingLcmUrl =
    "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304";

// The daemon's telemetry as it is published: tests wait on the daemon's own messages, never on
// wall-clock gaps. Subscribes (in the constructor) to the given channels on the tests' LCM URL
// and keeps every message received, in order; construct it before the daemon starts to see all.
class TelemetryWatch {
 public:
  explicit TelemetryWatch(std::vector<std::string> channels);
  ~TelemetryWatch();
  TelemetryWatch(const TelemetryWatch&) = delete;
  TelemetryWatch& operator=(const TelemetryWatch&) = delete;
  std::size_t count(const std::string& channel) const;
  // The messages received on `channel` from index `from` on, decoded as Msg.
  template <typename Msg>
  std::vector<Msg> decoded(const std::string& channel, std::size_t from = 0) const {
    std::vector<Msg> out;
    for (const auto& bytes : raw(channel, from)) {
      Msg m;
      if (m.decode(bytes.data(), 0, static_cast<int>(bytes.size())) >= 0) out.push_back(m);
    }
    return out;
  }

 private:
  std::vector<std::vector<std::uint8_t>> raw(const std::string& channel, std::size_t from) const;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Decoded lcm-logger output.
struct LogEvent {
  std::string channel;
  std::vector<std::uint8_t> data;
};
std::vector<LogEvent> read_log(const std::string& path);

}  // namespace cahsor::itest
