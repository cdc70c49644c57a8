// Latency from a new human sample to the 0x111 frame written (CanPort::send returned), through
// the daemon's own path: human thread -> seqlock mailbox -> control thread -> ControlCore::tick
// (supervisor, envelope, HunterCodec) -> UdpCanPort::send on loopback.
//  (a) event-driven: the control thread ticks as soon as a new sample lands (the path's own cost),
//  (b) the daemon's 50 Hz schedule: the sample also waits for the next tick (asynchronous source),
//  plus the tick's compute time and the heap allocations in the measured loops (must be 0).
// With a weight file, (a) runs three times: envelope only, then the CAHSOR shared-control filter
// before it (daemon/src/learned/shared_control_filter.hpp) on a VSI representation that a
// stand-in perception refreshes at 10 Hz: once with the human's command feasible (the filter
// evaluates it alone), once with nothing feasible (the whole candidate grid every tick).
//   tools/netns-run bench_human_to_can [samples] [ticks_50hz] [weights.cahw]
#include <sched.h>
#include <time.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <thread>
#include <vector>

#include "bench_util.hpp"
#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/control_core.hpp"
#include "cahsor/daemon/schedule.hpp"
#include "cahsor/daemon/topics.hpp"
#include "shared_control_filter.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

namespace {

SupervisorConfig config() {
  SupervisorConfig c;
  c.limits.max_speed_fwd_mps = 2.0;
  c.limits.max_speed_rev_mps = 0.5;
  c.limits.max_steer_rad = 0.38;
  c.limits.max_accel_mps2 = 1.5;
  c.limits.max_decel_mps2 = 3.0;
  c.limits.max_jerk_mps3 = 15.0;
  c.limits.max_steer_rate_radps = 1.2;
  c.limits.stop_decel_mps2 = 3.0;
  // IMU and camera watched (not required) so the representation in force is VSI; the feed keeps
  // their times fresh.
  c.gps.enabled = false;
  c.imu.required = c.camera.required = false;
  c.camera.enabled = true;
  c.human_timeout = 100ms;
  return c;
}

double us(Duration d) {
  return std::chrono::duration<double, std::micro>(d).count();
}

void sleep_until(MonoTime t) {
  const std::int64_t ns = to_ns(t);
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

struct Rig {
  const Clock& clock = SteadyClock::instance();
  std::unique_ptr<Channels> ch = std::make_unique<Channels>();
  std::unique_ptr<bridge::CanPort> port = bridge::open_can_port("udp:23001:127.0.0.1:23000");
  std::unique_ptr<bridge::CanPort> peer = bridge::open_can_port("udp:23000:127.0.0.1:23001");
  ControlCore core{config(), *port, *ch};
  CommandFilter* chain[1] = {nullptr};
  std::unique_ptr<RepresentationTopic> rep;  // written by feed() when a filter runs
  MonoTime rep_written{};
  std::atomic<bool> run{true};
  std::thread sink;  // the vehicle side drains the frames so the socket never fills
  Rig() {
    sink = std::thread([this] {
      while (run)
        peer->receive(10ms);
    });
  }
  ~Rig() {
    run = false;
    sink.join();
  }
  void use_filter(CommandFilter* f, const RepresentationTopic& r) {
    chain[0] = f;
    core.supervisor().set_filters(chain);
    rep = std::make_unique<RepresentationTopic>(r);
  }
  void feed(MonoTime now, std::uint64_t seq, double speed, bool engage) {
    ch->imu_t_ns.store(to_ns(now), std::memory_order_release);
    ch->camera_t_ns.store(to_ns(now), std::memory_order_release);
    if (rep && now - rep_written >= 100ms) {           // perception's stand-in, 10 Hz
      rep->vs_stamp = rep->vs_t = rep->i_stamp = now;  // ψVS ages by vs_t
      ++rep->seq;
      ch->representation.write(*rep);
      rep_written = now;
    }
    VehicleFeedback v;
    v.t = v.motion_t = v.system_t = now;
    v.control_mode = bridge::hunter::ControlMode::kCan;
    ch->vehicle.write(v);
    HumanCommand h;
    h.stamp = now;
    h.seq = seq;
    h.source = HumanSource::kRc;
    h.speed_mps = speed;
    h.enabled = engage;
    ch->human.write(h);
  }
  // Gets the supervisor to ACTIVE (ready, then an engage edge).
  void engage() {
    for (int i = 0; i < 5; ++i) {
      feed(clock.now(), static_cast<std::uint64_t>(i), 0.0, i >= 3);
      core.tick(clock.now(), clock);
    }
    drain();
    if (core.supervisor().state() != State::kActive) {
      std::fprintf(stderr, "supervisor not active: %s\n", to_string(core.supervisor().state()));
      std::exit(1);
    }
  }
  void drain() {
    TickRecord r;
    while (ch->ticks_ring.try_pop(r)) {
    }
    StampedFrame f;
    while (ch->can_tx.try_pop(f)) {
    }
  }
};

// (a) event-driven: one sample every `period`; the control thread spins on the mailbox.
void event_driven(Rig& r, int samples, Duration period, const char* label) {
  std::printf("(a) %s\n", label);
  r.engage();
  std::vector<double> lat, compute;
  lat.reserve(static_cast<std::size_t>(samples));
  compute.reserve(static_cast<std::size_t>(samples));
  std::atomic<bool> done{false};
  std::atomic<std::size_t> collected{0};
  std::uint64_t allocs = 0;
  std::thread control([&] {
    std::uint64_t seen = r.ch->human.version();
    TickRecord rec;
    const std::uint64_t base = thread_allocations();
    while (!done.load(std::memory_order_relaxed)) {
      const std::uint64_t v = r.ch->human.version();
      if (v == seen) continue;
      seen = v;
      const MonoTime start = r.clock.now();
      const MonoTime written = r.core.tick(start, r.clock);
      while (r.ch->ticks_ring.try_pop(rec)) {
      }
      StampedFrame f;
      while (r.ch->can_tx.try_pop(f)) {
      }
      if (written != MonoTime{} && lat.size() < lat.capacity()) {
        lat.push_back(us(written - rec.human.stamp));
        compute.push_back(us(written - start));
        collected.store(lat.size(), std::memory_order_relaxed);
      }
    }
    allocs = thread_allocations() - base;
  });
  MonoTime next = r.clock.now();
  // A sample the control thread has not picked up yet is overwritten by the next one
  // (latest-value mailbox): keep feeding until enough samples went through.
  std::atomic<std::size_t> got{0};
  for (int i = 0; got.load() < static_cast<std::size_t>(samples) && i < 4 * samples; ++i) {
    next += period;
    sleep_until(next);
    r.feed(r.clock.now(), static_cast<std::uint64_t>(100 + i), 0.5 + 0.001 * (i % 100), true);
    got = collected.load();
  }
  std::this_thread::sleep_for(20ms);
  done = true;
  control.join();
  bench::print_row("    sample -> frame written", lat.size(), bench::percentiles(lat), "us");
  bench::print_row("    of which tick (supervisor+filters+send)", compute.size(),
                   bench::percentiles(compute), "us");
  std::printf("    heap allocations in the control thread during the run: %llu\n",
              static_cast<unsigned long long>(allocs));
  std::printf("    state at the end: %s\n", to_string(r.core.supervisor().state()));
}

RepresentationTopic unit_representation() {
  RepresentationTopic rep;
  for (int i = 0; i < 2 * models::kRep; ++i)  // each half of unit norm, as the encoders output
    rep.psi[i] = static_cast<float>(((i * 7919) % 101) - 50) / (50.0f * 13.0f);
  for (int half = 0; half < 2; ++half) {
    double n2 = 0;
    for (int i = 0; i < models::kRep; ++i)
      n2 += static_cast<double>(rep.psi[half * models::kRep + i]) *
            static_cast<double>(rep.psi[half * models::kRep + i]);
    for (int i = 0; i < models::kRep; ++i)
      rep.psi[half * models::kRep + i] /= static_cast<float>(std::sqrt(n2));
  }
  rep.novelty_vsi = 1.0f;
  return rep;
}

// The filter's last decision; false (the run measured the envelope alone) when it bypassed.
bool report_filter(const SharedControlFilter& f) {
  std::printf("    filter: %s, %d candidates evaluated\n", to_string(f.decision().outcome),
              f.decision().candidates);
  if (f.decision().outcome != FilterOutcome::kBypass) return true;
  std::fprintf(stderr,
               "bench_human_to_can: the filter bypassed (%s): the figures measure nothing\n",
               f.decision().reason.text.data());
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  const int samples = argc > 1 ? std::atoi(argv[1]) : 10000;
  const int ticks50 = argc > 2 ? std::atoi(argv[2]) : 500;
  const char* weights = argc > 3 ? argv[3] : nullptr;
  std::printf("human sample -> 0x111 written (UdpCanPort::send returned), %u CPUs\n",
              std::thread::hardware_concurrency());
  {
    Rig r;
    event_driven(r, samples, 1ms, "envelope only");
  }
  if (weights != nullptr) {
    const models::Model model = models::Model::load(weights);
    SharedControlConfig cfg;
    cfg.novelty_thresholds = {50.0f, 25.0f, 50.0f};
    const RepresentationTopic rep = unit_representation();
    {
      cfg.limits = {1e9f, 1e9f, 1e9f};
      SharedControlFilter f(model, cfg, SteadyClock::instance());
      Rig r;
      r.use_filter(&f, rep);
      event_driven(r, samples, 1ms, "CAHSOR filter + envelope, human's command feasible");
      if (!report_filter(f)) return 1;
    }
    {
      cfg.limits = {1e-7f, 1e-7f, 1e-7f};
      SharedControlFilter f(model, cfg, SteadyClock::instance());
      Rig r;
      r.use_filter(&f, rep);
      event_driven(r, samples / 4, 5ms, "CAHSOR filter + envelope, nothing feasible (grid)");
      if (!report_filter(f)) return 1;
    }
  }

  // (b) the daemon's schedule: 50 Hz absolute deadlines, human samples every 7 ms (a period that
  // does not divide 20 ms, so the phase between sample and tick sweeps like a real source's).
  if (ticks50 > 0) {
    Rig r;
    r.engage();
    std::vector<double> age;
    age.reserve(static_cast<std::size_t>(ticks50));
    std::atomic<bool> done{false};
    std::thread human([&] {
      MonoTime next = r.clock.now();
      std::uint64_t seq = 1000;
      while (!done) {
        next += 7ms;
        sleep_until(next);
        r.feed(r.clock.now(), seq++, 0.8, true);
      }
    });
    PeriodicSchedule sched(r.clock.now() + 20ms, 20ms);
    TickRecord rec;
    std::vector<double> late;
    for (int i = 0; i < ticks50; ++i) {
      sleep_until(sched.next());
      const MonoTime wake = r.clock.now();
      late.push_back(us(wake - sched.next()));
      const MonoTime written = r.core.tick(wake, r.clock);
      while (r.ch->ticks_ring.try_pop(rec)) {
      }
      StampedFrame f;
      while (r.ch->can_tx.try_pop(f)) {
      }
      if (written != MonoTime{}) age.push_back(us(written - rec.human.stamp));
      sched.advance(r.clock.now());
    }
    done = true;
    human.join();
    bench::print_row("(b) 50 Hz loop: sample age at frame write", age.size(),
                     bench::percentiles(age), "us");
    bench::print_row("    wake-up lateness of the 50 Hz loop", late.size(),
                     bench::percentiles(late), "us");
    std::printf("    overruns: %llu\n", static_cast<unsigned long long>(sched.overruns()));
  }
  std::printf(
      "note: shared 2-core VM without PREEMPT_RT: medians are meaningful, tails (p99, max) are\n"
      "      not a claim about the vehicle (no RT kernel, no isolated CPU).\n");
  return 0;
}
