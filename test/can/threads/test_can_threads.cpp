// Threaded use as the daemon does it, for ThreadSanitizer (label tsan): a receive thread feeds a
// HunterLink from a UdpCanPort while a control thread sends motion commands through the same
// port and link, and a third thread reads state. The "vehicle" is a second UdpCanPort.
#include <catch2/catch.hpp>

#include <atomic>
#include <thread>

#include "../contract/backends.hpp"
#include "cahsor/bridge/can/hunter_link.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using namespace cahsor::bridge::hunter;

TEST_CASE("link and udp port under concurrent receive, send and read", "[threads]") {
  // (not a structured binding: clang 14 cannot capture one in a lambda)
  auto ports = cahsor::test::UdpBackend::make_pair();
  CanPort* host = ports.first.get();
  CanPort* vehicle = ports.second.get();
  HunterLink link(*host, SteadyClock::instance());
  constexpr int kCommands = 2000;
  constexpr int kFeedback = 2000;
  std::atomic<bool> stop{false};

  std::thread rx([&] {
    while (!stop.load()) {
      if (auto f = host->receive(std::chrono::milliseconds(5))) link.on_frame(*f);
    }
  });
  std::thread reader([&] {
    while (!stop.load()) {
      (void)link.motion_state();
      (void)link.faults();
      (void)link.stale_mask();
      (void)host->counters();
      (void)host->bus_state();
    }
  });
  std::thread control([&] {
    for (int i = 0; i < kCommands; ++i) {
      SendResult r = link.send_motion({(i % 100) / 100.0, 0.0}).send;
      while (r.status == SendStatus::kWouldBlock) {
        r = link.send_motion({0.0, 0.0}).send;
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
  // Wait until the link has seen the last feedback frame (or give up after a bounded wait).
  for (int i = 0; i < 500; ++i) {
    const auto m = link.motion_state();
    if (m && m->value.speed_mps == 1.234) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stop.store(true);
  rx.join();
  reader.join();
  CHECK(commands == kCommands);
  REQUIRE(link.motion_state().has_value());
  CHECK(link.motion_state()->value.speed_mps == 1.234);
  CHECK(link.codec_counters().decoded == static_cast<std::uint64_t>(kFeedback));
}
