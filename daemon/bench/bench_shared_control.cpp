// The shared-control filter's tick on this machine (issue 14 §5), measured in one run against
// the FLOP bound taken at start-up (models/bench/flop_peak.hpp: FLOP / this core's measured
// peak for the backend in use):
//  - grid: the human's command predicted infeasible, so the tick is the fixed-representation
//    product (a new ψ every tick: the worst case), the human's candidate, every grid candidate,
//    the argmin;
//  - human feasible: the product and one candidate, or with the same ψ as the tick before (the
//    product cached) the history's terms and one candidate: the common tick;
//  - query_fixed alone on the grid's candidates (the model's share of the grid tick).
// Useful FLOP only (bench_models.cpp's counting): what the filter adds around the model (grid,
// limits, argmin) is in the time, not in the FLOP.
//   bench_shared_control --weights FILE [--isa avx512|avx2|neon] [--speed N] [--steer N]
// tools/train/bench_torch.py --filter N times PyTorch on the same work; daemon/bench/
// run_filter_bench.sh runs both and prints the table.
#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "../../models/bench/flop_peak.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/topics.hpp"
#include "cahsor/models/query.hpp"
#include "shared_control_filter.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
namespace m = cahsor::models;

namespace {

struct Timing {
  double median_us = 0, min_us = 0;
};

Timing time_it(const std::function<void()>& fn, int repeats) {
  fn();
  fn();
  std::vector<double> t;
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds{500};
  while (static_cast<int>(t.size()) < repeats ||
         (std::chrono::steady_clock::now() < end && static_cast<int>(t.size()) < 50 * repeats)) {
    const auto a = std::chrono::steady_clock::now();
    fn();
    const auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(b - a).count());
  }
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t.front()};
}

double g_peak = 0.0;

void row(const char* name, int n, double mflop, const Timing& t) {
  const double bound_us = g_peak > 0.0 ? mflop * 1e3 / g_peak : 0.0;
  std::printf("%-34s %6d %11.1f %11.1f %9.3f %9.1f %9.1f %7.2f\n", name, n, t.median_us, t.min_us,
              mflop, mflop / t.min_us * 1e3, bound_us, bound_us > 0 ? t.min_us / bound_us : 0.0);
  std::fflush(stdout);
}

void pin_to(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(cpu, &set);
  (void)pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
}

}  // namespace

int main(int argc, char** argv) {
  std::string weights, isa_arg;
  int speed = 41, steer = 25, repeats = 50;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--weights")
      weights = argv[i + 1];
    else if (a == "--speed")
      speed = std::atoi(argv[i + 1]);
    else if (a == "--steer")
      steer = std::atoi(argv[i + 1]);
    else if (a == "--isa")
      isa_arg = argv[i + 1];
    else if (a == "--repeats")
      repeats = std::atoi(argv[i + 1]);
  }
  if (weights.empty()) {
    std::fprintf(
        stderr,
        "usage: bench_shared_control --weights FILE [--isa NAME] [--speed N] [--steer N]\n");
    return 2;
  }
  pin_to(0);
  const m::Isa isa =
      isa_arg.empty() ? m::default_isa() : m::parse_isa(isa_arg).value_or(m::Isa::kScalar);
  if (!m::isa_supported(isa)) {
    std::fprintf(stderr, "bench_shared_control: backend %s not available here\n", isa_arg.c_str());
    return 2;
  }
  const m::Model model = m::Model::load(weights, m::kernels_for(isa));
  g_peak = m::bench::measured_peak(isa);

  RepresentationTopic rep;
  std::mt19937 rng(3);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int half = 0; half < 2; ++half) {
    float* p = rep.psi + half * m::kRep;
    double n2 = 0;
    for (int i = 0; i < m::kRep; ++i) {
      p[i] = g(rng);
      n2 += static_cast<double>(p[i]) * static_cast<double>(p[i]);
    }
    for (int i = 0; i < m::kRep; ++i)
      p[i] = static_cast<float>(static_cast<double>(p[i]) / std::sqrt(n2));
  }
  const ManualClock clock;
  // ψVS's age is its prediction time vs_t (representation.hpp), ψI's its IMU window's stamp.
  rep.vs_stamp = rep.vs_t = rep.i_stamp = clock.now();
  rep.novelty_vsi = 1.0f;

  SharedControlConfig cfg;
  cfg.speed_candidates = speed;
  cfg.steer_candidates = steer;
  cfg.novelty_thresholds = {50.0f, 25.0f, 50.0f};
  cfg.limits = {1e-7f, 1e-7f, 1e-7f};  // nothing feasible: the whole grid every tick
  SharedControlFilter grid(model, cfg, clock);
  cfg.limits = {1e9f, 1e9f, 1e9f};  // everything feasible: the human's command alone
  SharedControlFilter easy(model, cfg, clock);
  for (SharedControlFilter* f : {&grid, &easy}) {
    f->reset(Command{2.0, 0.1});
  }
  FilterContext ctx;
  ctx.now = clock.now();
  ctx.speed_cap_mps = 3.0;
  ctx.representation = Representation::kVsi;
  ctx.representation_data = &rep;
  ClampReasons reasons;
  const int n = grid.candidates();

  std::printf("# shared-control filter bench: backend %s, weights %s, %d x %d = %d candidates\n",
              m::isa_name(isa), weights.c_str(), speed, steer, n);
  std::printf("# bound = useful FLOP / %.1f GFLOP/s (this core's %s peak, measured now)\n", g_peak,
              m::isa_name(isa));
  std::printf("%-34s %6s %11s %11s %9s %9s %9s %7s\n", "case", "cand", "median_us", "min_us",
              "MFLOP", "GFLOP/s", "bound_us", "x_bound");
  const double fixed = m::bench::mf(m::bench::fixed_rep_macs(2 * m::kRep));
  const double per = m::bench::mf(m::bench::kCandidateMacs);
  const double hist = m::bench::mf((m::kCmdRaw - 2) * 768.0);  // set_history
  const Command u{2.2, 0.05};
  // A new ψ every tick (the worst case: the product over ψ is recomputed, as the FLOP count
  // says); perception's rate makes it one tick in two to five.
  row("filter_tick(VSI, grid, new psi)", n + 1, fixed + (n + 1) * per,
      time_it(
          [&] {
            ++rep.seq;
            reasons.clear();
            grid.filter(u, ctx, reasons);
          },
          repeats));
  row("filter_tick(VSI, human ok, new psi)", 1, fixed + per,
      time_it(
          [&] {
            ++rep.seq;
            reasons.clear();
            easy.filter(u, ctx, reasons);
          },
          repeats));
  row("filter_tick(VSI, human ok, same psi)", 1, hist + per,
      time_it(
          [&] {
            reasons.clear();
            easy.filter(u, ctx, reasons);
          },
          repeats));
  // Allocations of the filter alone (the timing above keeps its own vector).
  std::uint64_t allocs = thread_allocations();
  for (int i = 0; i < 20; ++i) {
    reasons.clear();
    grid.filter(u, ctx, reasons);
    easy.filter(u, ctx, reasons);
  }
  allocs = thread_allocations() - allocs;
  const m::QueryEngine e(model);
  m::QueryWorkspace ws(128);
  m::FixedRep fr;
  std::vector<float> out(static_cast<std::size_t>(n) * 3);
  row("query_fixed(VSI) on the grid", n, fixed + n * per,
      time_it(
          [&] {
            e.query_fixed(m::HeadSet::kVsi, rep.psi, grid.history(), grid.candidate_grid(), n,
                          out.data(), ws, fr);
          },
          repeats));
  std::printf(
      "# outcome of the grid tick: %s, %d candidates; allocations in the filter ticks: %llu\n",
      to_string(grid.decision().outcome), grid.decision().candidates,
      static_cast<unsigned long long>(allocs));
  // A filter that passed the command through measured nothing: the figures above are void.
  if (grid.decision().candidates < n || easy.decision().outcome == FilterOutcome::kBypass) {
    std::fprintf(stderr,
                 "bench_shared_control: the filter did not evaluate its candidates (%s: "
                 "%s); the figures measure nothing\n",
                 to_string(grid.decision().outcome), grid.decision().reason.text.data());
    return 1;
  }
  return 0;
}
