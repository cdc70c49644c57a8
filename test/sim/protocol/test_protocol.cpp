// hunter-sim's Hunter SE CAN over the UDP backend, end to end against the real process: standby
// until 0x421, 0x111 obeyed, feedback frames present, timeout back to standby. Runs inside
// tools/netns-run (UDP sockets). Waits are bounded loops on conditions, never timing asserts.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"

namespace bridge = cahsor::bridge;
namespace hunter = cahsor::bridge::hunter;
using namespace std::chrono_literals;

namespace {

struct SimProcess {
  pid_t pid = -1;
  explicit SimProcess(const std::string& can) {
    pid = fork();
    if (pid == 0) {
      execl(HUNTER_SIM_BIN, HUNTER_SIM_BIN, "hil", "--driver", "none", "--can", can.c_str(),
            "--duration", "30", "--quiet", static_cast<char*>(nullptr));
      _exit(127);
    }
  }
  ~SimProcess() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      int st = 0;
      waitpid(pid, &st, 0);
    }
  }
};

struct Seen {
  std::map<std::uint32_t, int> count;
  hunter::SystemState sys;
  hunter::MotionState motion;
  bool have_sys = false, have_motion = false;
};

void pump(bridge::CanPort& port, Seen& seen, std::chrono::milliseconds for_how_long,
          const bridge::CanFrame* send_every_20ms = nullptr) {
  const auto end = std::chrono::steady_clock::now() + for_how_long;
  auto next = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() < end) {
    if (send_every_20ms != nullptr && std::chrono::steady_clock::now() >= next) {
      port.send(*send_every_20ms);
      next += 20ms;
    }
    if (auto f = port.receive(std::chrono::milliseconds(5))) {
      const auto r = hunter::HunterCodec::decode_frame(f->frame);
      if (!r.ok()) continue;
      ++seen.count[r.id];
      if (auto* s = std::get_if<hunter::SystemState>(&*r.message)) {
        seen.sys = *s;
        seen.have_sys = true;
      }
      if (auto* m = std::get_if<hunter::MotionState>(&*r.message)) {
        seen.motion = *m;
        seen.have_motion = true;
      }
    }
  }
}

}  // namespace

TEST_CASE("sim protocol: 0x421 gating, 0x111 obeyed, timeout to standby over UDP", "[sim][netns]") {
  std::unique_ptr<bridge::CanPort> port;
  try {
    port = bridge::open_can_port("udp:21001:127.0.0.1:21000");
  } catch (const bridge::CanPortError& e) {
    FAIL(std::string("cannot open UDP CAN port: ") + e.what());
  }
  SimProcess sim("udp:21000:127.0.0.1:21001");
  Seen seen;
  // Feedback arrives; in standby a motion command is ignored. (The loop limits only bound a hung
  // simulator: an ASan build on a loaded machine starts slowly and may run behind real time.)
  const auto move = hunter::HunterCodec::encode(hunter::MotionCommand{1.0, 0.1}).frame;
  for (int i = 0; i < 600 && !(seen.have_sys && seen.have_motion); ++i)
    pump(*port, seen, 100ms);
  REQUIRE(seen.have_sys);
  pump(*port, seen, 1000ms, &move);
  CHECK(seen.sys.control_mode == hunter::ControlMode::kStandby);
  CHECK(std::abs(seen.motion.speed_mps) < 0.05);
  for (std::uint32_t id :
       {0x211u, 0x221u, 0x251u, 0x252u, 0x253u, 0x261u, 0x311u, 0x361u, 0x362u}) {
    INFO("feedback id " << std::hex << id);
    CHECK(seen.count[id] > 0);
  }
  // 0x421 = CAN mode, then 0x111 at 50 Hz: the vehicle follows.
  port->send(
      hunter::HunterCodec::encode(hunter::ControlModeCommand{hunter::kControlModeCan}).frame);
  for (int i = 0; i < 300 && !(seen.motion.speed_mps > 0.9); ++i)
    pump(*port, seen, 100ms, &move);
  CHECK(seen.sys.control_mode == hunter::ControlMode::kCan);
  CHECK(seen.motion.speed_mps == Approx(1.0).margin(0.1));
  CHECK(seen.motion.steer_rad == Approx(0.1).margin(0.02));
  // Frames stop: the firmware's 500 ms timeout stops the vehicle and reports standby.
  for (int i = 0; i < 300 && !(seen.sys.control_mode == hunter::ControlMode::kStandby &&
                               std::abs(seen.motion.speed_mps) < 0.05);
       ++i) {
    pump(*port, seen, 100ms);
  }
  CHECK(seen.sys.control_mode == hunter::ControlMode::kStandby);
  CHECK((seen.sys.error_code & 0x1000) != 0);
  CHECK(std::abs(seen.motion.speed_mps) < 0.05);
}

namespace {
bool exists(const std::string& p) {
  return access(p.c_str(), F_OK) == 0;
}
// Polls `pred` for up to 60 s. The limit only bounds a hung simulator: an ASan build on a loaded
// machine can take many seconds to start, so a short wall-clock wait made the test flaky.
template <typename Pred>
bool eventually(Pred pred) {
  const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!pred()) {
    if (std::chrono::steady_clock::now() > limit) return false;
    usleep(10000);
  }
  return true;
}
}  // namespace

TEST_CASE("sim protocol: WitMotion on a pty link, unplugged and plugged back by the fault script",
          "[sim][netns]") {
  const std::string dir = "/tmp/hunter-sim-test-" + std::to_string(getpid());
  REQUIRE(system(("mkdir -p " + dir).c_str()) == 0);
  const std::string imu = dir + "/imu", gps = dir + "/gps";
  pid_t pid = fork();
  if (pid == 0) {
    execl(HUNTER_SIM_BIN, HUNTER_SIM_BIN, "hil", "--driver", "none", "--can",
          "udp:21010:127.0.0.1:21011", "--imu-link", imu.c_str(), "--gps-link", gps.c_str(),
          "--fault", "unplug:imu:2:3", "--duration", "20", "--quiet", static_cast<char*>(nullptr));
    _exit(127);
  }
  REQUIRE(eventually([&] { return exists(imu); }));
  const int fd = open(imu.c_str(), O_RDONLY | O_NOCTTY);
  REQUIRE(fd >= 0);
  std::vector<std::uint8_t> buf;
  std::uint8_t tmp[512];
  for (int i = 0; i < 100 && buf.size() < 440; ++i) {
    const ssize_t n = read(fd, tmp, sizeof tmp);
    if (n > 0) buf.insert(buf.end(), tmp, tmp + n);
  }
  // Find a packet boundary and check a run of packets: header 0x55, type 0x51..0x59, checksum.
  std::size_t start = 0;
  while (start + 11 <= buf.size() && !(buf[start] == 0x55 && buf[start + 1] == 0x51))
    ++start;
  int good = 0;
  for (std::size_t off = start; off + 11 <= buf.size(); off += 11) {
    std::uint8_t sum = 0;
    for (int k = 0; k < 10; ++k)
      sum = static_cast<std::uint8_t>(sum + buf[off + static_cast<std::size_t>(k)]);
    if (buf[off] == 0x55 && sum == buf[off + 10]) ++good;
  }
  CHECK(good >= 20);
  // Unplug at t = 2 s: the reader sees hang-up (read() == 0 or EIO) and the link disappears.
  bool hung_up = false;
  for (int i = 0; i < 2000 && !hung_up; ++i) {
    const ssize_t n = read(fd, tmp, sizeof tmp);
    hung_up = n == 0 || (n < 0 && errno == EIO);
  }
  CHECK(hung_up);
  close(fd);
  CHECK_FALSE(exists(imu));
  // Plugged back at t = 3 s.
  CHECK(eventually([&] { return exists(imu); }));
  CHECK(exists(gps));
  kill(pid, SIGTERM);
  int st = 0;
  waitpid(pid, &st, 0);
  CHECK(WIFEXITED(st));
  CHECK(WEXITSTATUS(st) == 0);
  CHECK_FALSE(exists(imu));  // links removed on exit
  REQUIRE(system(("rm -rf " + dir).c_str()) == 0);
}

TEST_CASE("sim protocol: --rc-autonomy holds SWD down on 0x241 after the deadman, sticks centred",
          "[sim][netns]") {
  std::unique_ptr<bridge::CanPort> port;
  try {
    port = bridge::open_can_port("udp:21003:127.0.0.1:21002");
  } catch (const bridge::CanPortError& e) {
    FAIL(std::string("cannot open UDP CAN port: ") + e.what());
  }
  const pid_t pid = fork();
  if (pid == 0) {
    execl(HUNTER_SIM_BIN, HUNTER_SIM_BIN, "hil", "--driver", "maneuver:30:0:0", "--can",
          "udp:21002:127.0.0.1:21003", "--rc-autonomy", "1.0", "--duration", "30", "--quiet",
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // The RC receiver's frames in order: SWD up (with the deadman released, then pressed) before
  // the switch goes down; the sticks stay centred throughout.
  bool swd_up_first = false, swd_down = false, deadman_down_before = false, sticks_centred = true;
  const auto limit = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!swd_down && std::chrono::steady_clock::now() < limit) {
    auto f = port->receive(std::chrono::milliseconds(20));
    if (!f) continue;
    const auto r = hunter::HunterCodec::decode_frame(f->frame);
    if (!r.ok()) continue;
    const auto* rc = std::get_if<hunter::RcState>(&*r.message);
    if (rc == nullptr) continue;
    sticks_centred = sticks_centred && rc->left_v == 0 && rc->right_h == 0;
    if (rc->swd == hunter::SwitchPos::kUp) {
      swd_up_first = true;
      deadman_down_before = rc->swa == hunter::SwitchPos::kDown;
    } else {
      swd_down = true;
    }
  }
  kill(pid, SIGTERM);
  int st = 0;
  waitpid(pid, &st, 0);
  CHECK(swd_up_first);
  CHECK(swd_down);
  CHECK(deadman_down_before);  // the last frame with SWD up already had the deadman pressed
  CHECK(sticks_centred);
}
