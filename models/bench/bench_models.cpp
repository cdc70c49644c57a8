// Benchmarks of the inference path: prints one line per case with the median and minimum wall
// time per call, the FLOP count of the computation we actually run (useful multiply-adds × 2;
// the padding columns the 3×3 kernel computes and discards are not counted), the achieved
// GFLOP/s and the FLOP bound of this machine at the backend's peak.
//
//   bench_models --weights FILE [--isa avx512|avx2|scalar|neon] [--repeats N] [--quick]
//
// The bound uses the peak measured at the start of the same run (independent FMAs in registers,
// best of many short tries), not a nominal figure: on this shared VM the clock and the neighbours
// change from run to run, and a bound taken at a different moment would flatter or blame the
// kernels. The nominal peak (on the development VM: 64 FLOP/cycle with 512-bit FMAs ×
// 3.59 GHz ≈ 230 GFLOP/s, AVX2 half) is printed beside it. The scalar backend is reported against
// the AVX-512 peak (it is the reference, not a contender).
#include <pthread.h>
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cahsor/models/networks.hpp"
#include "cahsor/models/query.hpp"
#include "flop_peak.hpp"

using namespace cahsor::models;

namespace {

struct Opts {
  std::string weights;
  std::string isa;
  int repeats = 15;
  double min_seconds = 0.3;
  bool quick = false;
};

double nominal_peak(Isa isa) {
  switch (isa) {
    case Isa::kAvx2:
      return 115.0;
    case Isa::kNeon:
      return 0.0;
    default:
      return 230.0;
  }
}

double g_peak = 0.0;  // GFLOP/s of one core for the backend under test, measured in this run

double peak_gflops(Isa) {
  return g_peak;
}

struct Timing {
  double median_us, min_us, cpu_mean_us;
};

double thread_cpu_us() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}

Timing time_it(const std::function<void()>& fn, const Opts& o) {
  fn();
  fn();
  std::vector<double> t;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.min_seconds);
  // The thread's CPU time is read once around all calls: it is a system call, and one between
  // calls costs the next small call 4–5 µs here (the kernel entry evicts its cached state).
  const double c0 = thread_cpu_us();
  while (static_cast<int>(t.size()) < o.repeats ||
         (std::chrono::steady_clock::now() < end && static_cast<int>(t.size()) < 50 * o.repeats)) {
    const auto a = std::chrono::steady_clock::now();
    fn();
    const auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(b - a).count());
  }
  const double cpu_mean = (thread_cpu_us() - c0) / static_cast<double>(t.size());
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t.front(), cpu_mean};
}

Isa g_isa = Isa::kScalar;

void row(const char* name, int batch, int threads, double mflop, const Timing& t) {
  // Rates from the minimum: on this shared VM the median mostly measures other tenants.
  const double gflops = mflop * 1e6 / (t.min_us * 1e-6) / 1e9;
  const double peak = peak_gflops(g_isa) * threads;
  const double bound_us = peak > 0.0 ? mflop * 1e6 / (peak * 1e9) * 1e6 : 0.0;
  // Wall time is what counts; the calling thread's CPU time (mean per call) shows how much of the
  // wall time the shared machine took away (for 2-thread cases it covers the caller's share only).
  std::printf("%-30s %-7s %6d %3d %12.1f %12.1f %12.1f %12.2f %10.2f %9.1f", name, isa_name(g_isa),
              batch, threads, t.median_us, t.min_us, t.cpu_mean_us, t.min_us / batch, mflop,
              gflops);
  if (bound_us > 0.0) {
    std::printf(" %10.1f %7.2f\n", bound_us, t.min_us / bound_us);
  } else {
    std::printf(" %10s %7s\n", "-", "-");
  }
  std::fflush(stdout);
}

// Useful multiply-adds, from the layer sizes (models/FORMAT.md §3).
constexpr double kConvMacs = 8.0 * 27 * 4096 + 2 * 8.0 * 72 * 1024 + 16.0 * 72 * 1024 +
                             2 * 16.0 * 144 * 256 + 32.0 * 144 * 256 + 2 * 32.0 * 288 * 64;
constexpr double kVisionMacs = kConvMacs + 4.0 * 800 * 64 + 2 * 256.0 * 256 + 256.0 * 512;
constexpr double kSpeedMacs = 2.0 * 128 + 128.0 * 512;
// VS fc1 factorised (W_x·ψV + (W_v·W_S2)·h): the speed encoder's first layer, 128 + 512 inputs,
// fc2.
constexpr double kFusionMacs = 2.0 * 128 + 128.0 * 512 + 512.0 * 512 + 512.0 * 512;
constexpr double kPsdMacs = 3.0 * 400 * 402;
constexpr double kInertiaMacs = 2 * (kPsdMacs + 603.0 * 128 + 128.0 * 256) + 512.0 * 512 * 2;
double plain_heads_macs(int r) {
  return 3.0 * ((r + kCmdFeatures) * 256.0 + 256.0 * 64 + 64.0);
}
// A VS query: speed encoder layer 1, VS fc1's speed half, fc2, the heads' first layers on
// [y ‖ command row] (512 + 8 inputs, 768 outputs) plus the LayerNorm term, layer 2, layer 3.
constexpr double kQueryMacs = 2.0 * 128 + 128.0 * 512 + 512.0 * 512 + (512.0 + kCmdRaw) * 768 +
                              768.0 + 3 * 256.0 * 64 + 3 * 64.0;
using bench::fixed_rep_macs;
using bench::kCandidateMacs;
// Novelty: two products through the k components, the subtraction and the two sums of squares.
double novelty_macs(int r, int k) {
  return 2.0 * r * k + 2.0 * r + k;
}
using bench::mf;

void pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  (void)pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
}

}  // namespace

int main(int argc, char** argv) {
  Opts o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--weights") {
      o.weights = next();
    } else if (a == "--isa") {
      o.isa = next();
    } else if (a == "--repeats") {
      o.repeats = std::atoi(next().c_str());
    } else if (a == "--quick") {
      o.quick = true;
    } else {
      std::fprintf(stderr,
                   "usage: bench_models --weights FILE [--isa NAME] [--repeats N] [--quick]\n");
      return 2;
    }
  }
  if (o.weights.empty()) {
    std::fprintf(stderr, "bench_models: --weights FILE is required\n");
    return 2;
  }
  try {
    g_isa = o.isa.empty() ? default_isa() : parse_isa(o.isa).value_or(Isa::kScalar);
    if (!o.isa.empty() && (!parse_isa(o.isa) || !isa_supported(*parse_isa(o.isa)))) {
      std::fprintf(stderr, "bench_models: backend %s not available here\n", o.isa.c_str());
      return 2;
    }
    pin_to(0);
    const Model m = Model::load(o.weights, kernels_for(g_isa));
    const QueryEngine e(m);
    std::mt19937 rng(0);
    std::uniform_real_distribution<float> u01(0.0f, 1.0f), uv(-1.0f, 4.8f), ud(-0.51f, 0.51f),
        uy(-0.6f, 0.6f), un(-1.0f, 1.0f);
    const int max_patches = o.quick ? 51 : 765;
    const int max_q = o.quick ? 1000 : 4400;
    Workspace ws(m, std::max(max_patches, max_q));
    std::vector<float> patches(static_cast<std::size_t>(max_patches) * kPatchFloats);
    for (auto& x : patches)
      x = u01(rng);
    std::vector<float> speeds(static_cast<std::size_t>(max_q) * 2), cmds(speeds.size());
    for (int i = 0; i < max_q; ++i) {
      speeds[2 * i] = uv(rng);
      speeds[2 * i + 1] = uy(rng);
      cmds[2 * i] = uv(rng);
      cmds[2 * i + 1] = ud(rng);
    }
    std::vector<float> out(static_cast<std::size_t>(std::max(max_patches, max_q)) * 1024);
    std::vector<float> reps(static_cast<std::size_t>(max_q) * 1024);
    for (auto& x : reps)
      x = un(rng) * 0.05f;
    std::vector<float> imu(2 * 400 * 3);
    for (auto& x : imu)
      x = un(rng);
    std::vector<float> rows(static_cast<std::size_t>(max_q) * kCmdRaw);
    std::vector<Query> hist_q(static_cast<std::size_t>(max_q));
    for (int i = 0; i < max_q; ++i) {
      // Raw command rows (FORMAT.md §3.6): the candidate, then a history near it.
      float* r = rows.data() + static_cast<std::size_t>(i) * kCmdRaw;
      r[0] = cmds[2 * i];
      r[1] = cmds[2 * i + 1];
      for (int j = 0; j < kCmdHistory; ++j) {
        r[2 + 2 * j] = r[2 * j] + 0.05f * un(rng);
        r[3 + 2 * j] = r[2 * j + 1] + 0.01f * un(rng);
        hist_q[static_cast<std::size_t>(i)].history.last[j] = Command{r[2 + 2 * j], r[3 + 2 * j]};
      }
    }
    const CommandHistory tick_history = hist_q[0].history;

    std::printf("# cahsor models bench, backend %s, weights %s\n", isa_name(g_isa),
                o.weights.c_str());
    g_peak = bench::measured_peak(g_isa);
    std::printf(
        "# bound = FLOP / (threads x %.1f GFLOP/s: peak of this backend on this core, "
        "measured now; nominal %.0f)\n",
        peak_gflops(g_isa), nominal_peak(g_isa));
    std::printf("%-30s %-7s %6s %3s %12s %12s %12s %12s %10s %9s %10s %7s\n", "case", "isa",
                "batch", "thr", "median_us", "min_us", "cpu_mean_us", "min_per_item", "MFLOP",
                "GFLOP/s", "bound_us", "x_bound");

    for (int b : {1, 51, 765}) {
      if (b > max_patches) continue;
      row("vision_encoder", b, 1, b * mf(kVisionMacs),
          time_it([&] { m.vision(patches.data(), b, out.data(), ws); }, o));
    }
    for (int b : {1, 51, 765}) {
      if (b > max_patches) continue;
      row("vs_encoder(patch,speed)", b, 1, b * mf(kVisionMacs + kFusionMacs),
          time_it([&] { m.vs(patches.data(), speeds.data(), b, out.data(), ws); }, o));
    }
    for (int b : {1, 100, 1000, 4400}) {
      if (b > max_q) continue;
      row("speed_encoder", b, 1, b * mf(kSpeedMacs),
          time_it([&] { m.speed(speeds.data(), b, out.data(), ws); }, o));
    }
    for (int b : {1, 100, 1000, 4400}) {
      if (b > max_q) continue;
      row("vs_fusion(psiV,psiS)", b, 1, b * mf(kFusionMacs),
          time_it([&] { m.vs_from_vision(reps.data(), speeds.data(), b, out.data(), ws); }, o));
    }
    row("psd(400x3)", 1, 1, mf(kPsdMacs),
        time_it([&] { m.psd(imu.data(), 1, out.data(), ws); }, o));
    row("inertia_encoder", 1, 1, mf(kInertiaMacs),
        time_it([&] { m.inertia(imu.data(), imu.data() + 1200, 1, out.data(), ws); }, o));
    const HeadSet sets[3] = {HeadSet::kVs, HeadSet::kI, HeadSet::kVsi};
    const char* names[3] = {"heads_vs(3 heads)", "heads_i(3 heads)", "heads_vsi(3 heads)"};
    for (int s = 0; s < 3; ++s) {
      for (int b : {1, 100, 1000, 4400}) {
        if (b > max_q) continue;
        row(names[s], b, 1, b * mf(plain_heads_macs(head_rep_size(sets[s]))),
            time_it([&] { m.heads(sets[s], reps.data(), rows.data(), b, out.data(), ws); }, o));
      }
    }
    // Factorised heads on one representation (the shared-control shape), per candidate batch.
    QueryWorkspace qws(128);
    FixedRep fixed;
    for (int b : {1, 100, 1000, 4400}) {
      if (b > max_q) continue;
      row("heads_vsi_fixed_rep(factored)", b, 1, mf(fixed_rep_macs(1024)) + b * mf(kCandidateMacs),
          time_it(
              [&] {
                e.query_fixed(HeadSet::kVsi, reps.data(), tick_history, cmds.data(), b, out.data(),
                              qws, fixed);
              },
              o));
    }
    // Novelty of one representation (the 50 Hz tick scores ψVSI, or ψVS / ψI when degraded).
    const char* nov_names[3] = {"novelty_vs", "novelty_i", "novelty_vsi"};
    for (int s = 0; s < 3; ++s) {
      const int r = head_rep_size(sets[s]);
      const double mflop = mf(novelty_macs(r, m.metadata().novelty_model(sets[s]).rank()));
      float dist = 0.0f;
      row(nov_names[s], 1, 1, mflop, time_it([&] { e.novelty(sets[s], reps.data(), dist); }, o));
    }
    {
      // The same with the caches cold: between calls 8 MB are written, as the rest of a tick
      // does to the novelty matrices (512 KB for VSI, beyond L1).
      std::vector<float> evict(2u << 20);
      std::vector<double> t;
      float dist = 0.0f;
      for (int i = 0; i < 3 * o.repeats; ++i) {
        for (std::size_t j = 0; j < evict.size(); j += 16)
          evict[j] += 1.0f;
        const auto a = std::chrono::steady_clock::now();
        e.novelty(HeadSet::kVsi, reps.data(), dist);
        const auto b = std::chrono::steady_clock::now();
        t.push_back(std::chrono::duration<double, std::micro>(b - a).count());
      }
      std::sort(t.begin(), t.end());
      // No CPU-time column here: reading the thread clock around each call costs more than it.
      row("novelty_vsi(caches cold)", 1, 1,
          mf(novelty_macs(1024, m.metadata().novelty_model(HeadSet::kVsi).rank())),
          Timing{t[t.size() / 2], t.front(), std::nan("")});
    }

    // Shared-control tick: the newest patch (CNN), VS fusion at the measured speed, the inertia
    // encoder, then ≥1000 candidates through the factorised VSI heads.
    std::vector<float> rep(1024);
    const double tick_cnn_mflop =
        mf(kVisionMacs + kFusionMacs + kInertiaMacs + fixed_rep_macs(1024)) +
        1000 * mf(kCandidateMacs);
    row("shared_tick(VSI, 1000 cand)", 1000, 1, tick_cnn_mflop,
        time_it(
            [&] {
              m.vs(patches.data(), speeds.data(), 1, rep.data(), ws);
              m.inertia(imu.data(), imu.data() + 1200, 1, rep.data() + 512, ws);
              e.query_fixed(HeadSet::kVsi, rep.data(), tick_history, cmds.data(), 1000, out.data(),
                            qws, fixed);
            },
            o));
    // The same tick when perception already holds ψV for the patch (the daemon's split).
    std::vector<float> psi_v(512);
    m.vision(patches.data(), 1, psi_v.data(), ws);
    const double tick_mflop =
        mf(kFusionMacs + kInertiaMacs + fixed_rep_macs(1024)) + 1000 * mf(kCandidateMacs);
    row("shared_tick_cached_psiV", 1000, 1, tick_mflop,
        time_it(
            [&] {
              m.vs_from_vision(psi_v.data(), speeds.data(), 1, rep.data(), ws);
              m.inertia(imu.data(), imu.data() + 1200, 1, rep.data() + 512, ws);
              e.query_fixed(HeadSet::kVsi, rep.data(), tick_history, cmds.data(), 1000, out.data(),
                            qws, fixed);
            },
            o));

    if (!o.quick) {
      // MPPI: 15×51 patch grid cached, 550 samples × 8 steps, speed input varying per query.
      const int np = 765, nq = 4400;
      PatchCache cache(np);
      e.encode_patches(patches.data(), np, 0, cache, ws);
      std::vector<Query> q(nq);
      std::uniform_int_distribution<int> pick(0, np - 1);
      for (int i = 0; i < nq; ++i) {
        q[static_cast<std::size_t>(i)] =
            Query{pick(rng),     cmds[2 * i],       cmds[2 * i + 1],
                  speeds[2 * i], speeds[2 * i + 1], hist_q[static_cast<std::size_t>(i)].history};
      }
      row("mppi_queries(4400 q)", nq, 1, nq * mf(kQueryMacs),
          time_it([&] { e.query_vs(cache, q.data(), nq, out.data(), qws); }, o));
      QueryPool pool(e, 2, 128, {0, 1});  // this thread is pinned to CPU 0, the worker to 1
      row("mppi_queries(4400 q)", nq, 2, nq * mf(kQueryMacs),
          time_it([&] { pool.query_vs(cache, q.data(), nq, out.data()); }, o));
      // Whole cycle: the 51 new patches of the frame into the grid's ring rows, then the
      // queries. Two threads: the patches split between this thread and a helper.
      const double cycle_mflop = 51 * mf(kVisionMacs + 512.0 * 512) + nq * mf(kQueryMacs);
      row("mppi_cycle(51 new, 4400 q)", nq, 1, cycle_mflop,
          time_it(
              [&] {
                e.encode_patches(patches.data(), 51, 0, cache, ws);
                e.query_vs(cache, q.data(), nq, out.data(), qws);
              },
              o));
      Workspace ws2(m, 51);
      row("mppi_cycle(51 new, 4400 q)", nq, 2, cycle_mflop,
          time_it(
              [&] {
                std::thread helper([&] {
                  pin_to(1);
                  e.encode_patches(patches.data() + 26 * static_cast<std::size_t>(kPatchFloats), 25,
                                   26, cache, ws2);
                });
                e.encode_patches(patches.data(), 26, 0, cache, ws);
                helper.join();
                pool.query_vs(cache, q.data(), nq, out.data());
              },
              o));
    }
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "bench_models: %s\n", ex.what());
    return 1;
  }
  return 0;
}
