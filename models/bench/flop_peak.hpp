#pragma once
// The FLOP peak of one core for a backend, measured now (the benchmarks' bound: FLOP / peak).
// Independent FMAs in registers, best of many short tries (~0.1 ms each): on a shared machine a
// long try is nearly always preempted, which would lower the peak and flatter every ratio.
// Shared by models/bench/bench_models.cpp and daemon/bench/bench_shared_control.cpp.
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <chrono>

#include "cahsor/models/kernels.hpp"
#include "cahsor/models/networks.hpp"

namespace cahsor::models::bench {

#if defined(__x86_64__)
// 12 independent accumulators cover the FMA latency × throughput of current x86 cores.
// Best of many short tries (~0.1 ms each), the statistic the cases get too (their minimum over
// many calls): on a shared machine a long try is nearly always preempted, which would lower the
// peak and flatter every ratio.
template <typename Body>
inline double peak_of(Body body, double flop_per_iter) {
  double best = 0.0;
  for (int t = 0; t < 2000; ++t) {
    const long iters = 50000;
    const auto a = std::chrono::steady_clock::now();
    body(iters);
    const auto b = std::chrono::steady_clock::now();
    best = std::max(best, flop_per_iter * static_cast<double>(iters) /
                              std::chrono::duration<double>(b - a).count() / 1e9);
  }
  return best;
}

__attribute__((target("avx512f"))) inline void fma_loop_512(long iters) {
  __m512 acc[12];
  for (int i = 0; i < 12; ++i)
    acc[i] = _mm512_set1_ps(1.0f + 1e-3f * static_cast<float>(i));
  const __m512 m = _mm512_set1_ps(0.999999f), c = _mm512_set1_ps(1e-7f);
  for (long k = 0; k < iters; ++k) {
#pragma GCC unroll 12
    for (int i = 0; i < 12; ++i)
      acc[i] = _mm512_fmadd_ps(acc[i], m, c);
  }
  __m512 s = acc[0];
  for (int i = 1; i < 12; ++i)
    s = _mm512_add_ps(s, acc[i]);
  alignas(64) float lanes[16];
  _mm512_store_ps(lanes, s);
  volatile float sink = lanes[0];
  (void)sink;
}

__attribute__((target("avx2,fma"))) inline void fma_loop_256(long iters) {
  __m256 acc[12];
  for (int i = 0; i < 12; ++i)
    acc[i] = _mm256_set1_ps(1.0f + 1e-3f * static_cast<float>(i));
  const __m256 m = _mm256_set1_ps(0.999999f), c = _mm256_set1_ps(1e-7f);
  for (long k = 0; k < iters; ++k) {
#pragma GCC unroll 12
    for (int i = 0; i < 12; ++i)
      acc[i] = _mm256_fmadd_ps(acc[i], m, c);
  }
  __m256 s = acc[0];
  for (int i = 1; i < 12; ++i)
    s = _mm256_add_ps(s, acc[i]);
  alignas(32) float lanes[8];
  _mm256_store_ps(lanes, s);
  volatile float sink = lanes[0];
  (void)sink;
}
#endif

// Measured once per run (see the header comment); 0 where this machine cannot measure it.
inline double measured_peak(Isa isa) {
#if defined(__x86_64__)
  if (isa == Isa::kAvx2) return peak_of(fma_loop_256, 12.0 * 8 * 2);
  if (isa_supported(Isa::kAvx512)) return peak_of(fma_loop_512, 12.0 * 16 * 2);
#else
  (void)isa;
#endif
  return 0.0;
}

// Useful multiply-adds of the shared-control path (models/FORMAT.md §3.6, query.hpp):
// a candidate: rank-2 first layers (v, δ), layer 2, layer 3 (each head's 64 → 1: the stacked
// 192 → 3 is block-diagonal, and its zeros are not useful work);
inline constexpr double kCandidateMacs = 2.0 * 768 + 3 * 256.0 * 64 + 3 * 64.0;
// per fixed representation: the first layers on [ψ ‖ σ·history] and the LayerNorm term.
inline double fixed_rep_macs(int r) {
  return (r + kCmdRaw) * 768.0 + 768.0;
}
// MFLOP of that many multiply-adds.
inline double mf(double macs) {
  return 2.0 * macs / 1e6;
}

}  // namespace cahsor::models::bench
