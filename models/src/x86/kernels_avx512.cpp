// AVX-512F/DQ/BW/VL backend (compiled with those flags only; chosen at run time from CPUID).
// GCC 12 warns inside its own avx512fintrin.h (_mm512_undefined_* self-initialisation, GCC bug
// 105593) when the sanitizers are on; the warning is about the header, not this code.
#if !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <immintrin.h>

#include "../kernels_internal.hpp"

namespace cahsor::models::avx512 {
namespace {
struct V {
  using R = __m512;
  static constexpr int W = 16;
  static constexpr int kMR = 6;
  static constexpr int kNP = 4;
  static constexpr int kConvCB = 8;
  static constexpr int kConvVB = 2;
  static constexpr Isa kIsa = Isa::kAvx512;
  static R zero() { return _mm512_setzero_ps(); }
  static R set1(float v) { return _mm512_set1_ps(v); }
  static R loadu(const float* p) { return _mm512_loadu_ps(p); }
  static void storeu(float* p, R v) { _mm512_storeu_ps(p, v); }
  static R add(R a, R b) { return _mm512_add_ps(a, b); }
  static R sub(R a, R b) { return _mm512_sub_ps(a, b); }
  static R mul(R a, R b) { return _mm512_mul_ps(a, b); }
  static R div(R a, R b) { return _mm512_div_ps(a, b); }
  static R fma(R a, R b, R c) { return _mm512_fmadd_ps(a, b, c); }
  static R max(R a, R b) { return _mm512_max_ps(a, b); }
  static R min(R a, R b) { return _mm512_min_ps(a, b); }
  static R round(R a) {
    return _mm512_roundscale_ps(a, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  }
  // n added to p's exponent field: integer ops, off the FMA pipes (vscalefps is on them).
  static R ldexp(R p, R n) {
    const __m512i e = _mm512_slli_epi32(_mm512_cvtps_epi32(n), 23);
    return _mm512_castsi512_ps(_mm512_add_epi32(_mm512_castps_si512(p), e));
  }
  static R gt_select(R a, R b, R x, R y) {
    return _mm512_mask_blend_ps(_mm512_cmp_ps_mask(a, b, _CMP_GT_OQ), y, x);
  }
  static float hsum(R v) { return _mm512_reduce_add_ps(v); }
  static void deinterleave(R lo, R hi, R& even, R& odd) {
    const __m512i ie = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    const __m512i io = _mm512_setr_epi32(1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31);
    even = _mm512_permutex2var_ps(lo, ie, hi);
    odd = _mm512_permutex2var_ps(lo, io, hi);
  }
  // Masked lanes are neither read nor written (no fault, no sanitizer report).
  static R load_first(const float* p, int n) {
    return _mm512_maskz_loadu_ps(static_cast<__mmask16>((1u << n) - 1), p);
  }
  static void store_first(float* p, R v, int n) {
    _mm512_mask_storeu_ps(p, static_cast<__mmask16>((1u << n) - 1), v);
  }
  using M = __mmask16;
  static M keep(unsigned bits) { return static_cast<__mmask16>(bits); }
  static R load_keep(const float* p, M m) { return _mm512_maskz_loadu_ps(m, p); }
};
}  // namespace
}  // namespace cahsor::models::avx512

#define CAHSOR_ISA_NS avx512
#include "../simd_impl.hpp"
