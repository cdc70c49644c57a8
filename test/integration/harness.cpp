#include "harness.hpp"

#include <fcntl.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

// The listener interface of Catch v2 (TestEventListenerBase) is declared only with this.
#define CATCH_CONFIG_EXTERNAL_INTERFACES
#include <catch2/catch.hpp>
#include <lcm/lcm-cpp.hpp>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "cahsor/bridge/gps/ubx.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"

namespace cahsor::itest {

namespace hunter = bridge::hunter;

// ------------------------------------------------------------------ HunterPeer
HunterPeer::HunterPeer(std::uint16_t local_port, std::uint16_t daemon_port) {
  port_ = bridge::open_can_port("udp:" + std::to_string(local_port) +
                                ":127.0.0.1:" + std::to_string(daemon_port));
}
HunterPeer::~HunterPeer() {
  stop();
}
void HunterPeer::start() {
  running_ = true;
  thread_ = std::thread([this] { loop(); });
}
void HunterPeer::stop() {
  running_ = false;
  if (thread_.joinable()) thread_.join();
}
void HunterPeer::inject_bus_off() {
  bus_off_ = true;
}

std::vector<RxFrame> HunterPeer::received() const {
  std::lock_guard<std::mutex> l(mu_);
  return rx_;
}
std::size_t HunterPeer::count(std::uint32_t id) const {
  std::lock_guard<std::mutex> l(mu_);
  std::size_t n = 0;
  for (const auto& f : rx_)
    n += f.frame.id() == id ? 1 : 0;
  return n;
}

void HunterPeer::loop() {
  const Clock& clock = SteadyClock::instance();
  MonoTime next = clock.now();
  std::uint64_t k = 0;
  std::uint8_t count211 = 0, count241 = 0;
  while (running_) {
    // Drain everything the daemon sent.
    while (auto rx = port_->receive(Duration::zero())) {
      const auto d = hunter::HunterCodec::decode_frame(rx->frame);
      if (d.ok()) {
        if (const auto* m = std::get_if<hunter::ControlModeCommand>(&*d.message)) {
          if (accepts_enable && !rc_mode) mode_ = m->mode;  // the RC has priority
        }
        if (std::get_if<hunter::FaultClearCommand>(&*d.message) != nullptr)
          latched_ = latched_ & error_code;  // what is still present stays
        if (const auto* m = std::get_if<hunter::MotionCommand>(&*d.message)) {
          if (mode_ == 1 && !rc_mode) cmd_ = m->speed_mps;  // standby and RC ignore 0x111
          sent_speed_ = m->speed_mps;
        }
      }
      std::lock_guard<std::mutex> l(mu_);
      rx_.push_back({rx->rx_time, rx->frame});
    }
    if (bus_off_.exchange(false)) port_->send(bridge::error_frame_for(bridge::BusEvent::kBusOff));
    if (rc_mode) {
      cmd_ = 1.5 * rc_speed_stick.load() / 100.0;  // the operator drives with the RC
      was_rc_ = true;
    } else if (was_rc_) {
      was_rc_ = false;
      mode_ = 0;  // SWB back to command mode: standby until the next 0x421
      cmd_ = 0.0;
    }
    // First-order lag toward the command (tau 100 ms at 10 ms steps).
    speed_ = speed_ + 0.1 * (cmd_ - speed_);
    if (std::fabs(speed_ - cmd_) < 1e-4) speed_ = cmd_.load();
    if (feedback_on && k % 2 == 0) {
      port_->send(hunter::HunterCodec::encode(hunter::MotionState{speed_, 0.0}).frame);
    }
    if (feedback_on && k % 10 == 0) {
      hunter::SystemState s;
      s.vehicle_state_raw = static_cast<std::uint8_t>(vehicle_state.load());
      s.vehicle_state = vehicle_state == 0   ? hunter::VehicleState::kNormal
                        : vehicle_state == 1 ? hunter::VehicleState::kEStop
                                             : hunter::VehicleState::kException;
      s.control_mode_raw = rc_mode ? 0x03 : static_cast<std::uint8_t>(mode_.load());
      s.control_mode = rc_mode      ? hunter::ControlMode::kRc
                       : mode_ == 1 ? hunter::ControlMode::kCan
                                    : hunter::ControlMode::kStandby;
      s.battery_voltage_v = 25.5;
      if (latch_faults) latched_ = latched_ | error_code;
      s.error_code = static_cast<std::uint16_t>(error_code.load() | latched_.load());
      s.count = count211++;
      port_->send(hunter::HunterCodec::encode(s).frame);
    }
    if (rc_on && k % 2 == 1) {
      hunter::RcState rc;
      rc.swa = rc_engage ? hunter::SwitchPos::kDown : hunter::SwitchPos::kUp;
      rc.swb = hunter::SwitchPos::kUp;
      rc.swc = hunter::SwitchPos::kUp;
      rc.swd = rc_swd_down ? hunter::SwitchPos::kDown : hunter::SwitchPos::kUp;
      rc.left_v = static_cast<std::int8_t>(rc_speed_stick.load());
      rc.count = freeze_rc_count ? count241 : count241++;
      port_->send(hunter::HunterCodec::encode(rc).frame);
    }
    ++k;
    next += 10ms;
    std::this_thread::sleep_until(next);
  }
}

// ------------------------------------------------------------------ PtySensor
PtySensor::PtySensor(Kind kind) : kind_(kind) {
  char name[256] = {};
  if (openpty(&master_, &slave_, name, nullptr, nullptr) != 0)
    throw std::runtime_error("openpty failed");
  for (int fd : {master_, slave_}) {
    termios t{};
    tcgetattr(fd, &t);
    cfmakeraw(&t);
    tcsetattr(fd, TCSANOW, &t);
  }
  // Non-blocking writes: once the daemon stops reading (a stalled thread, or it has exited while
  // we hold the slave open) the pty buffer fills, and a blocking write() would never return, so
  // the destructor's join() would hang.
  ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  path_ = name;
  thread_ = std::thread([this] { loop(); });
}
PtySensor::~PtySensor() {
  running_ = false;
  thread_.join();
  ::close(master_);
  ::close(slave_);
}
void PtySensor::loop() {
  namespace wm = bridge::imu::witmotion;
  MonoTime next = SteadyClock::instance().now();
  std::uint32_t k = 0;
  while (running_) {
    if (streaming) {
      std::vector<std::uint8_t> out;
      if (kind_ == Kind::kImu) {
        const auto a = wm::encode_accel({0.0, 0.0, 9.81}, 25.0);
        const auto g = wm::encode_gyro({0.0, 0.0, 0.01});
        const auto an = wm::encode_angle(0.0, 0.0, 0.1);
        for (const auto* p : {&a, &g, &an})
          out.insert(out.end(), p->begin(), p->end());
      } else if (k % 20 == 0) {  // 10 Hz
        bridge::gps::ubx::NavPvt p;
        p.itow_ms = k * 5;
        p.fix_type = 3;
        p.flags = 0x01;
        p.num_sv = 12;
        p.lat_1e7deg = 301234567;
        p.lon_1e7deg = -977654321;
        p.height_mm = 150000;
        p.h_acc_mm = 20;
        p.v_acc_mm = 30;
        out = bridge::gps::ubx::encode_nav_pvt(p);
      }
      if (!out.empty()) {
        const ssize_t n = ::write(master_, out.data(), out.size());
        (void)n;  // a full pty buffer (daemon not reading yet) just drops this sample
      }
    }
    ++k;
    next += 5ms;  // IMU 200 Hz
    std::this_thread::sleep_until(next);
  }
}

// ------------------------------------------------------------------ FakeNotifySocket
FakeNotifySocket::FakeNotifySocket() {
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  path_ = "/tmp/cahsor-itest-notify-" + std::to_string(getpid()) + "-" + std::to_string(fd_);
  ::unlink(path_.c_str());
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::strncpy(a.sun_path, path_.c_str(), sizeof a.sun_path - 1);
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
    throw std::runtime_error("bind notify");
  thread_ = std::thread([this] {
    char buf[1024];
    while (running_) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
      if (n < 0) {
        std::this_thread::sleep_for(5ms);
        continue;
      }
      std::lock_guard<std::mutex> l(mu_);
      got_.push_back(
          {SteadyClock::instance().now(), std::string(buf, static_cast<std::size_t>(n))});
    }
  });
}
FakeNotifySocket::~FakeNotifySocket() {
  running_ = false;
  thread_.join();
  ::close(fd_);
  ::unlink(path_.c_str());
}
std::vector<FakeNotifySocket::Msg> FakeNotifySocket::messages() {
  std::lock_guard<std::mutex> l(mu_);
  return got_;
}

// ------------------------------------------------------------------ Process
// posix_spawn, not fork + exec: the test process has threads (the peer, the pty writers, LCM
// receivers), and a forked child that allocates before exec can block for good on a lock another
// thread held at the fork (it did under ASan: an lcm-logger child that never ran, and a test
// that waited on it until CTest's timeout). Everything the child needs is made here, before.
Process::Process(std::vector<std::string> argv, std::vector<std::string> env,
                 const std::string& log_path)
    : log_path_(log_path) {
  std::vector<std::string> envs;
  for (char** e = environ; *e != nullptr; ++e)
    envs.emplace_back(*e);
  for (const auto& e : env) {  // an entry given here replaces the inherited one
    const std::string key = e.substr(0, e.find('=') + 1);
    std::erase_if(envs, [&](const std::string& x) { return x.rfind(key, 0) == 0; });
    envs.push_back(e);
  }
  std::vector<char*> args, envp;
  for (auto& a : argv)
    args.push_back(a.data());
  args.push_back(nullptr);
  for (auto& e : envs)
    envp.push_back(e.data());
  envp.push_back(nullptr);

  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 1, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&files, 1, 2);
  // The child starts with no signal blocked and SIGINT/SIGTERM at their defaults, whatever the
  // spawning thread had.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  const int rc = ::posix_spawnp(&pid_, args[0], &files, &attr, args.data(), envp.data());
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&files);
  if (rc != 0) {
    std::ofstream(log_path) << "spawn " << argv[0] << ": " << std::strerror(rc) << "\n";
    pid_ = -1;
    reaped_ = true;
    status_ = 127 << 8;  // as the shell reports a command it could not run
  }
}
Process::~Process() {
  if (!reaped_ && pid_ > 0) stop(SIGKILL);
}
bool Process::alive() {
  if (reaped_) return false;
  const pid_t r = ::waitpid(pid_, &status_, WNOHANG);
  if (r == pid_) reaped_ = true;
  return !reaped_;
}
int Process::wait() {
  if (!reaped_) {
    ::waitpid(pid_, &status_, 0);
    reaped_ = true;
  }
  if (WIFEXITED(status_)) return WEXITSTATUS(status_);
  if (WIFSIGNALED(status_)) return 128 + WTERMSIG(status_);
  return -1;
}
int Process::stop(int sig) {
  if (!reaped_) ::kill(pid_, sig);
  return wait();
}
std::string Process::log() const {
  std::ifstream in(log_path_);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ------------------------------------------------------------------ helpers
namespace {

std::atomic<bool> g_test_failed{false};

struct FailureListener : Catch::TestEventListenerBase {
  using TestEventListenerBase::TestEventListenerBase;
  void testCaseStarting(Catch::TestCaseInfo const& info) override {
    g_test_failed = false;
    TestEventListenerBase::testCaseStarting(info);
  }
  // Called before a failed REQUIRE unwinds, so a Rig's destructor already sees the failure.
  bool assertionEnded(Catch::AssertionStats const& stats) override {
    if (!stats.assertionResult.isOk()) g_test_failed = true;
    return TestEventListenerBase::assertionEnded(stats);
  }
};

}  // namespace

CATCH_REGISTER_LISTENER(FailureListener)

bool current_test_failed() {
  return g_test_failed.load();
}

std::string tail_lines(const std::string& text, std::size_t max_lines) {
  std::size_t end = text.size();
  if (end > 0 && text[end - 1] == '\n') --end;
  std::size_t lines = 0;
  for (std::size_t i = end; i > 0; --i)
    if (text[i - 1] == '\n' && ++lines == max_lines) return text.substr(i);
  return text;
}

// mkdtemp, not name + pid: a later run gets an earlier run's pid again, and the directory that
// run left behind still held its operator.key, which the key writer (O_EXCL, rightly) refuses to
// overwrite (a CI run failed so: "operator.key: cannot create: File exists").
std::string make_workdir(const std::string& name) {
  std::string templ = "/tmp/cahsor-itest-" + name + "-XXXXXX";
  if (::mkdtemp(templ.data()) == nullptr)
    throw std::runtime_error(templ + ": mkdtemp: " + std::strerror(errno));
  return templ;
}

std::string write_config(const std::string& dir, const std::string& imu, const std::string& gps,
                         std::uint16_t daemon_port, std::uint16_t peer_port,
                         const std::string& extra) {
  const std::string path = dir + "/cahsord.yaml";
  std::ofstream o(path);
  o << "can:\n  uri: udp:" << daemon_port << ":127.0.0.1:" << peer_port << "\n"
    << "control:\n  rate_hz: 50\n  realtime_priority: 0\n  lock_memory: false\n"
    // Timeouts generous for a loaded 2-core CI machine under ASan; the logic is the same.
    << "human:\n  source: rc\n  timeout_ms: 250\n"
    << "imu:\n  device: " << imu << "\n  timeout_ms: 300\n"
    << "gps:\n  device: " << gps << "\n  timeout_ms: 500\n"
    << "limits:\n  max_speed_fwd_mps: 1.2\n  max_speed_rev_mps: 0.5\n  max_steer_rad: 0.38\n"
    << "  max_accel_mps2: 2.0\n  max_decel_mps2: 3.0\n  max_jerk_mps3: 50\n"
    << "  max_steer_rate_radps: 1.0\n  stop_decel_mps2: 3.0\n"
    << "vehicle:\n  motion_feedback_timeout_ms: 300\n  system_feedback_timeout_ms: 800\n"
    << "degradation:\n  fault_clear_hold_ms: 500\n"
    // A serial reader can block in the kernel (poll() on a tty waits for the tty layer's
    // flush work, a kworker) for 380-750 ms when the 2 cores are busy: seen in D state in
    // __flush_work, the imu and gps threads together. A hang is what this detects, not that.
    << "watchdog:\n  stall_timeout_ms: 1000\n"
    << extra;
  return path;
}

std::string cahsord_path() {
  // CAHSOR_ITEST_CAHSORD runs the same tests against another build (e.g. an older commit, to
  // show that a test fails there).
  if (const char* other = std::getenv("CAHSOR_ITEST_CAHSORD")) return other;
  return std::string(CAHSOR_BINARY_DIR) + "/daemon/cahsord";
}

// ------------------------------------------------------------------ TelemetryWatch
struct TelemetryWatch::Impl {
  lcm::LCM lcm{kRecordingLcmUrl};
  std::vector<lcm_subscription_t*> subs;
  mutable std::mutex mu;
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> got;
  std::atomic<bool> running{true};
  std::thread thread;

  // The C API directly: lcm-cpp's member-function subscription trips UBSan's vptr check.
  static void on_message(const lcm_recv_buf_t* rbuf, const char* channel, void* self) {
    auto* m = static_cast<Impl*>(self);
    const auto* p = static_cast<const std::uint8_t*>(rbuf->data);
    std::lock_guard<std::mutex> l(m->mu);
    m->got[channel].emplace_back(p, p + rbuf->data_size);
  }
};

TelemetryWatch::TelemetryWatch(std::vector<std::string> channels)
    : impl_(std::make_unique<Impl>()) {
  if (!impl_->lcm.good()) throw std::runtime_error("TelemetryWatch: LCM did not open");
  for (const auto& c : channels) {
    lcm_subscription_t* s =
        lcm_subscribe(impl_->lcm.getUnderlyingLCM(), c.c_str(), &Impl::on_message, impl_.get());
    lcm_subscription_set_queue_capacity(s, 10000);
    impl_->subs.push_back(s);
  }
  impl_->thread = std::thread([m = impl_.get()] {
    while (m->running)
      m->lcm.handleTimeout(50);
  });
}
TelemetryWatch::~TelemetryWatch() {
  impl_->running = false;
  impl_->thread.join();
  for (auto* s : impl_->subs)
    lcm_unsubscribe(impl_->lcm.getUnderlyingLCM(), s);
}
std::size_t TelemetryWatch::count(const std::string& channel) const {
  std::lock_guard<std::mutex> l(impl_->mu);
  const auto it = impl_->got.find(channel);
  return it == impl_->got.end() ? 0 : it->second.size();
}
std::vector<std::vector<std::uint8_t>> TelemetryWatch::raw(const std::string& channel,
                                                           std::size_t from) const {
  std::lock_guard<std::mutex> l(impl_->mu);
  const auto it = impl_->got.find(channel);
  if (it == impl_->got.end() || from >= it->second.size()) return {};
  return {it->second.begin() + static_cast<std::ptrdiff_t>(from), it->second.end()};
}

std::vector<LogEvent> read_log(const std::string& path) {
  std::vector<LogEvent> out;
  lcm::LogFile log(path, "r");
  if (!log.good()) return out;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    const auto* p = static_cast<const std::uint8_t*>(e->data);
    out.push_back({e->channel, std::vector<std::uint8_t>(p, p + e->datalen)});
  }
  return out;
}

}  // namespace cahsor::itest
