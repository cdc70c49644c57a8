// The planner cycle's budget (issue 14 §5): PlannerModule::step() as the planner thread runs it
// (pose in, the frame's new cells encoded into the world-fixed cache, 550 x 8 rollouts, their
// queries of the learned VS heads on a 2-thread QueryPool, the plan out), on a vehicle driving
// straight at the configured speed with a frame every cycle. Prints per cycle the new cells, the
// queries, the wall time, its FLOP bound and the ratio, and the rate.
//
//   bench_planner --weights FILE [--config config/sim.yaml] [--isa avx512|avx2|scalar]
//                 [--speed 4.8] [--cycles 60] [--threads 2] [--all-known]
//
// --all-known: every footprint is encoded however coarsely the frame resolves it (min_visible
// and min_patch_pixels 0), so (nearly) every rollout step is a query: the paper's 550 x 8 = 4400.
// Without it, the configured cache rules apply and far/near unknown cells cost no query.
//
// The FLOP count is the useful multiply-adds x 2 of the work done (the same layer sizes as
// models/bench/bench_models.cpp); the bound is that count at the peak of this backend measured at
// the start of this run (independent FMAs in registers, best of many short tries, as
// bench_models does) times the threads. The rollouts, the cache bookkeeping and the weighting
// count as time but not as FLOP: they are the planner's overhead over its bound.
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "../../models/bench/flop_peak.hpp"
#include "bench_util.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/planner/planner_module.hpp"
#include "cahsor/models/isa.hpp"
#include "cahsor/models/kernels.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace cahsor::daemon::planner;

namespace {

// Useful multiply-adds (models/FORMAT.md §3; bench_models.cpp has the same figures).
constexpr double kConvMacs = 8.0 * 27 * 4096 + 2 * 8.0 * 72 * 1024 + 16.0 * 72 * 1024 +
                             2 * 16.0 * 144 * 256 + 32.0 * 144 * 256 + 2 * 32.0 * 288 * 64;
constexpr double kVisionMacs = kConvMacs + 4.0 * 800 * 64 + 2 * 256.0 * 256 + 256.0 * 512;
constexpr int kCmdRaw = 8;
// A VS query: speed encoder layer 1, VS fc1's speed half, fc2, the heads' first layers on
// [y ‖ command row], the LayerNorm term, layers 2 and 3.
constexpr double kQueryMacs = 2.0 * 128 + 128.0 * 512 + 512.0 * 512 + (512.0 + kCmdRaw) * 768 +
                              768.0 + 3 * 256.0 * 64 + 3 * 64.0;
// A new cell: the vision encoder and its cache row (W_x·ψV).
constexpr double kCellMacs = kVisionMacs + 512.0 * 512;

double process_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

void pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  (void)pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
}

// The first cycles fill the cache; the steady state after them is measured.
constexpr int kWarmupCycles = 5;

struct Opts {
  std::string weights, config = "config/sim.yaml", isa;
  double speed = 4.8;
  int cycles = 60, threads = 2;
  bool all_known = false;
};

int usage() {
  std::fprintf(stderr,
               "usage: bench_planner --weights FILE [--config FILE] [--isa NAME] [--speed MPS] "
               "[--cycles N] [--threads N] [--all-known]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Opts o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--weights" && has) {
      o.weights = argv[++i];
    } else if (a == "--config" && has) {
      o.config = argv[++i];
    } else if (a == "--isa" && has) {
      o.isa = argv[++i];
    } else if (a == "--speed" && has) {
      o.speed = std::atof(argv[++i]);
    } else if (a == "--cycles" && has) {
      o.cycles = std::atoi(argv[++i]);
    } else if (a == "--threads" && has) {
      o.threads = std::atoi(argv[++i]);
    } else if (a == "--all-known") {
      o.all_known = true;
    } else {
      return usage();
    }
  }
  if (o.weights.empty() || o.threads < 1) return usage();
  if (o.cycles <= kWarmupCycles) {
    std::fprintf(stderr,
                 "bench_planner: --cycles %d: the first %d cycles only fill the cache; "
                 "give more to measure any\n",
                 o.cycles, kWarmupCycles);
    return 2;
  }
  try {
    const auto isa = o.isa.empty() ? models::default_isa() : models::parse_isa(o.isa);
    if (!isa || !models::isa_supported(*isa)) {
      std::fprintf(stderr, "bench_planner: backend %s not available here\n", o.isa.c_str());
      return 2;
    }
    pin_to(0);
    DaemonConfig cfg =
        load_config(o.config, {"camera.enabled=true", "planner.mode=cahsor", "control.cpu=-1"});
    cfg.waypoints = {Waypoint{false, 1000.0, 0.0}};  // far ahead: never reached
    cfg.planner.max_speed_mps = o.speed;
    cfg.planner.threads = o.threads;
    cfg.planner.cpus.clear();
    for (int t = 0; t < o.threads; ++t)
      cfg.planner.cpus.push_back(t % 2);
    if (o.all_known) {
      cfg.planner.min_visible = 0.0;
      cfg.planner.min_patch_pixels = 0.0;
    }
    cfg.planner.max_new_cells = 765;  // nothing deferred: each frame's new cells in its cycle
    const models::Model model = models::Model::load(o.weights, models::kernels_for(*isa));

    // A frame's patches and visibility from the real extractor on a random image.
    const PatchExtractor ex(cfg.camera.calibration, cfg.perception);
    TripleBuffer<PatchSet> patches;
    patches.init([&](PatchSet& p) { ex.init(p); });
    cv::Mat img(ex.image_size(), CV_8UC3);
    cv::randu(img, cv::Scalar::all(0), cv::Scalar::all(255));
    PatchSet frame;
    ex.init(frame);
    ex.extract(img, frame);

    ManualClock clock;
    Mailbox<PoseEstimate> pose;
    Mailbox<PlanCommand> plan;
    PlannerModule m(cfg, &model,
                    grid_geometry(to_calibration(cfg.camera.calibration), cfg.perception),
                    PlannerPorts{&pose, &patches, &plan}, clock);

    const double peak = models::bench::measured_peak(*isa);
    const double period = 1.0 / cfg.planner.rate_hz;
    std::printf(
        "# cahsor planner bench: backend %s, %d threads, %d x %d rollouts, %.1f m/s, a frame "
        "every %.0f ms (%.3f m), cells %.2f m, %s\n",
        models::isa_name(*isa), o.threads, cfg.planner.samples, cfg.planner.steps, o.speed,
        period * 1e3, o.speed * period, cfg.planner.cell_m,
        o.all_known ? "every footprint encoded" : "cache rules as configured");
    std::printf(
        "# bound = FLOP / (%d x %.1f GFLOP/s: this backend's peak on one core, measured "
        "now)\n",
        o.threads, peak);

    double x = 0.0;
    std::vector<double> wall_ms, ratio, new_cells, queries, share, cpu_ratio;
    for (int c = 0; c < o.cycles; ++c) {
      clock.advance(std::chrono::duration_cast<Duration>(std::chrono::duration<double>(period)));
      x += o.speed * period;
      PoseEstimate p;
      p.stamp = clock.now();
      p.valid = true;
      p.x_m = x;
      p.vx_mps = o.speed;
      pose.write(p);
      PatchSet& back = patches.back();
      std::copy(frame.grid.begin(), frame.grid.end(), back.grid.begin());
      std::copy(frame.grid_visible.begin(), frame.grid_visible.end(), back.grid_visible.begin());
      back.frame_stamp = back.capture = clock.now();  // placed by its capture time
      ++back.seq;
      patches.publish();
      const double cpu0 = process_cpu_ms();
      const auto a = std::chrono::steady_clock::now();
      m.step();
      const auto b = std::chrono::steady_clock::now();
      const double cpu1 = process_cpu_ms();
      if (c < kWarmupCycles) continue;
      const double ms = std::chrono::duration<double, std::milli>(b - a).count();
      const double flop =
          2.0 * (m.stats().new_cells * kCellMacs + m.stats().last.queries * kQueryMacs);
      const double bound_ms = peak > 0 ? flop / (o.threads * peak * 1e9) * 1e3 : 0.0;
      wall_ms.push_back(ms);
      share.push_back((cpu1 - cpu0) / (o.threads * ms));
      cpu_ratio.push_back(bound_ms > 0 ? (cpu1 - cpu0) / o.threads / bound_ms : 0.0);
      ratio.push_back(bound_ms > 0 ? ms / bound_ms : 0.0);
      new_cells.push_back(m.stats().new_cells);
      queries.push_back(m.stats().last.queries);
    }
    // A cycle that encoded and queried nothing measured the rollouts alone: say so, and fail.
    if (*std::max_element(queries.begin(), queries.end()) == 0) {
      std::fprintf(stderr,
                   "bench_planner: no cycle queried the heads (%llu frames taken, %llu "
                   "cells encoded): the figures would measure nothing\n",
                   static_cast<unsigned long long>(m.stats().frames),
                   static_cast<unsigned long long>(m.stats().cells_encoded));
      return 1;
    }
    const auto w = bench::percentiles(wall_ms);
    const auto r = bench::percentiles(ratio);
    const auto nc = bench::percentiles(new_cells);
    const auto nq = bench::percentiles(queries);
    std::printf(
        "new cells per frame: mean %.1f (p50 %.0f, max %.0f); queries per cycle: mean %.0f "
        "(p50 %.0f, max %.0f) of %d\n",
        nc.mean, nc.p50, nc.max, nq.mean, nq.p50, nq.max, cfg.planner.samples * cfg.planner.steps);
    std::printf("cycle ms: min %.2f p50 %.2f p90 %.2f max %.2f\n",
                *std::min_element(wall_ms.begin(), wall_ms.end()), w.p50, w.p90, w.max);
    // What the machine gave us: the process's CPU time over threads x wall time (1 = both
    // threads ran the whole cycle; less: preempted by other tenants, or a thread waiting).
    std::printf("cpu share of %d threads: p50 %.2f\n", o.threads, bench::percentiles(share).p50);
    std::printf("x bound: min %.2f p50 %.2f\n", *std::min_element(ratio.begin(), ratio.end()),
                r.p50);
    // On a machine shared with other work the wall time mostly measures the neighbours; the CPU
    // time the cycle used, spread over its threads, is what it would take on idle cores (an
    // estimate: preemption also costs cache contents, and a waiting thread uses no CPU).
    std::printf("x bound by CPU time (process CPU / threads): min %.2f p50 %.2f\n",
                *std::min_element(cpu_ratio.begin(), cpu_ratio.end()),
                bench::percentiles(cpu_ratio).p50);
    std::printf("rate: %.1f Hz at the p50 cycle, %.1f Hz at the fastest\n", 1e3 / w.p50,
                1e3 / *std::min_element(wall_ms.begin(), wall_ms.end()));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_planner: %s\n", e.what());
    return 1;
  }
  return 0;
}
