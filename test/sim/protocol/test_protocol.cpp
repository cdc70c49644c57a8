// hunter-sim's Hunter SE CAN over the UDP backend, end to end against the real process: standby
// until 0x421, 0x111 obeyed, feedback frames present, timeout back to standby. Runs inside
// tools/netns-run (UDP sockets). Waits are bounded loops on conditions, never timing asserts.
#include <catch2/catch.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <string>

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
  // Feedback arrives; in standby a motion command is ignored.
  const auto move = hunter::HunterCodec::encode(hunter::MotionCommand{1.0, 0.1}).frame;
  for (int i = 0; i < 100 && !(seen.have_sys && seen.have_motion); ++i)
    pump(*port, seen, 100ms);
  REQUIRE(seen.have_sys);
  pump(*port, seen, 1000ms, &move);
  CHECK(seen.sys.control_mode == hunter::ControlMode::Standby);
  CHECK(std::abs(seen.motion.speed_mps) < 0.05);
  for (std::uint32_t id :
       {0x211u, 0x221u, 0x251u, 0x252u, 0x253u, 0x261u, 0x311u, 0x361u, 0x362u}) {
    INFO("feedback id " << std::hex << id);
    CHECK(seen.count[id] > 0);
  }
  // 0x421 = CAN mode, then 0x111 at 50 Hz: the vehicle follows.
  port->send(
      hunter::HunterCodec::encode(hunter::ControlModeCommand{hunter::kControlModeCan}).frame);
  for (int i = 0; i < 40 && !(seen.motion.speed_mps > 0.9); ++i)
    pump(*port, seen, 100ms, &move);
  CHECK(seen.sys.control_mode == hunter::ControlMode::Can);
  CHECK(seen.motion.speed_mps == Approx(1.0).margin(0.1));
  CHECK(seen.motion.steer_rad == Approx(0.1).margin(0.02));
  // Frames stop: the firmware's 500 ms timeout stops the vehicle and reports standby.
  for (int i = 0; i < 40 && !(seen.sys.control_mode == hunter::ControlMode::Standby &&
                              std::abs(seen.motion.speed_mps) < 0.05);
       ++i) {
    pump(*port, seen, 100ms);
  }
  CHECK(seen.sys.control_mode == hunter::ControlMode::Standby);
  CHECK((seen.sys.error_code & 0x1000) != 0);
  CHECK(std::abs(seen.motion.speed_mps) < 0.05);
}
