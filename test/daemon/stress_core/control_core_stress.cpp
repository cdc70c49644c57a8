// ThreadSanitizer stress of the daemon's real data path: a human-source thread and a CAN-rx
// thread write their mailboxes and rings, the control thread runs ControlCore::tick (supervisor,
// envelope, codec, UdpCanPort::send on loopback), a telemetry thread drains the rings and a
// supervisor thread reads the health slots, all at once. TSan reports any data race; the checks
// below catch lost or duplicated records. Runs in tools/netns-run (UDP).
#include <catch2/catch.hpp>

#include <atomic>
#include <thread>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/control_core.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

TEST_CASE("ControlCore with every producer and consumer thread running at once") {
  SupervisorConfig cfg;
  cfg.limits.max_speed_fwd_mps = 2.0;
  cfg.imu = {true, false, 50ms};
  cfg.gps.enabled = cfg.camera.enabled = false;
  auto ch = std::make_unique<Channels>();
  auto port = bridge::open_can_port("udp:24001:127.0.0.1:24000");
  auto peer = bridge::open_can_port("udp:24000:127.0.0.1:24001");
  ControlCore core(cfg, *port, *ch);
  ThreadSlot* s_control = ch->health.add("control", true);
  ThreadSlot* s_can = ch->health.add("can_rx", true);
  const Clock& clock = SteadyClock::instance();
  std::atomic<bool> run{true};
  constexpr int kTicks = 3000;

  std::thread human([&] {
    std::uint64_t seq = 0;
    while (run) {
      HumanCommand h;
      h.stamp = clock.now();
      h.seq = ++seq;
      h.source = HumanSource::kLcm;
      h.speed_mps = 0.5 + 0.1 * static_cast<double>(seq % 5);
      h.enabled = (seq / 20) % 10 != 0;  // releases now and then: edges, stops, re-engages
      ch->human.write(h);
      ch->human_ring.try_push(h);
      std::this_thread::sleep_for(200us);
    }
  });
  std::thread can_rx([&] {
    VehicleFeedback v;
    while (run) {
      const MonoTime now = clock.now();
      v.t = v.motion_t = v.system_t = now;
      v.control_mode = bridge::hunter::ControlMode::kCan;
      ch->vehicle.write(v);
      ch->imu_t_ns.store(to_ns(now));
      ch->can_rx.try_push(StampedFrame{now, bridge::CanFrame::standard(0x221)});
      while (peer->receive(Duration::zero())) {
      }
      s_can->progress(now);
      std::this_thread::sleep_for(300us);
    }
  });
  std::atomic<std::uint64_t> records{0}, frames{0};
  std::thread telemetry([&] {
    TickRecord r;
    StampedFrame f;
    HumanCommand h;
    while (run || ch->ticks_ring.size_approx() > 0) {
      while (ch->ticks_ring.try_pop(r))
        ++records;
      while (ch->can_tx.try_pop(f))
        ++frames;
      while (ch->can_rx.try_pop(f)) {
      }
      while (ch->human_ring.try_pop(h)) {
      }
      std::this_thread::sleep_for(1ms);
    }
  });
  std::thread supervisor([&] {
    while (run) {
      ch->stalled.store(ch->health.stalled(clock.now(), 1s, clock.now()));
      (void)ch->state.load();
      (void)s_control->loops.load();
      std::this_thread::sleep_for(2ms);
    }
  });
  std::uint64_t allocs = 0;
  {
    const std::uint64_t base = thread_allocations();
    for (int i = 0; i < kTicks; ++i) {
      core.tick(clock.now(), clock);
      s_control->progress(clock.now());
      std::this_thread::sleep_for(300us);
    }
    allocs = thread_allocations() - base;
  }
  run = false;
  human.join();
  can_rx.join();
  supervisor.join();
  telemetry.join();
  const ControlCounters& c = core.counters();
  CHECK(c.ticks == kTicks);
  CHECK(records.load() + c.records_dropped == kTicks);
  CHECK(c.motion_frames > 0);
  CHECK(frames.load() + ch->can_tx.counters().dropped == c.motion_frames + c.enable_frames);
  CHECK(allocs == 0);
}
