// Threaded use of one port as the daemon does it, for ThreadSanitizer (label tsan): a receive
// thread decodes feedback from a UdpCanPort while a control thread sends motion commands through
// the same port, and a third thread reads its counters and bus state. The "vehicle" is a second
// UdpCanPort. (The daemon's own modules on top of a port: test/daemon/stress_core.)
#include <catch2/catch.hpp>

#include <atomic>
#include <thread>
#include <variant>

#include "../contract/backends.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using namespace cahsor::bridge::hunter;

TEST_CASE("udp port under concurrent receive, send and read", "[threads]") {
  // (not a structured binding: clang 14 cannot capture one in a lambda)
  auto ports = cahsor::test::UdpBackend::make_pair();
  CanPort* host = ports.first.get();
  CanPort* vehicle = ports.second.get();
  constexpr int kCommands = 2000;
  constexpr int kFeedback = 2000;
  std::atomic<bool> stop{false};
  std::atomic<int> decoded{0};
  std::atomic<double> last_speed{0.0};

  std::thread rx([&] {
    while (!stop.load()) {
      const auto f = host->receive(std::chrono::milliseconds(5));
      if (!f) continue;
      const DecodeResult d = HunterCodec::decode_frame(f->frame);
      if (!d.message) continue;
      decoded.fetch_add(1);
      if (const auto* m = std::get_if<MotionState>(&*d.message)) last_speed.store(m->speed_mps);
    }
  });
  std::thread reader([&] {
    while (!stop.load()) {
      (void)host->counters();
      (void)host->bus_state();
    }
  });
  std::thread control([&] {
    for (int i = 0; i < kCommands; ++i) {
      const CanFrame f = HunterCodec::encode(MotionCommand{(i % 100) / 100.0, 0.0}).frame;
      while (host->send(f).status == SendStatus::kWouldBlock) {
      }
    }
  });
  std::thread sim([&] {
    for (int i = 0; i < kFeedback; ++i) {
      const double v = (i == kFeedback - 1) ? 1.234 : 0.5;
      (void)vehicle->send(HunterCodec::encode(MotionState{v, 0.0}).frame);
      if (i % 20 == 0) std::this_thread::yield();
    }
  });
  int commands = 0;
  while (commands < kCommands) {
    const auto f = vehicle->receive(std::chrono::seconds(5));
    if (!f) break;
    if (f->frame.id() == kIdMotionCommand) ++commands;
  }
  control.join();
  sim.join();
  // Wait until the receiver has seen the last feedback frame (or give up after a bounded wait).
  for (int i = 0; i < 500 && last_speed.load() != 1.234; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  stop.store(true);
  rx.join();
  reader.join();
  CHECK(commands == kCommands);
  CHECK(last_speed.load() == 1.234);
  CHECK(decoded.load() == kFeedback);
  CHECK(host->counters().tx_frames == static_cast<std::uint64_t>(kCommands));
}
