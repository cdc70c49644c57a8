// NEON (AArch64 Advanced SIMD) backend: the vehicle computer's.
#include <arm_neon.h>

#include "../kernels_internal.hpp"

namespace cahsor::models::neon {
namespace {
struct V {
  using R = float32x4_t;
  static constexpr int W = 4;
  static constexpr int kMR = 6;
  static constexpr int kNP = 1;
  static constexpr int kConvCB = 8;
  static constexpr int kConvVB = 2;
  static constexpr Isa kIsa = Isa::kNeon;
  static R zero() { return vdupq_n_f32(0.0f); }
  static R set1(float v) { return vdupq_n_f32(v); }
  static R loadu(const float* p) { return vld1q_f32(p); }
  static void storeu(float* p, R v) { vst1q_f32(p, v); }
  static R add(R a, R b) { return vaddq_f32(a, b); }
  static R sub(R a, R b) { return vsubq_f32(a, b); }
  static R mul(R a, R b) { return vmulq_f32(a, b); }
  static R div(R a, R b) { return vdivq_f32(a, b); }
  static R fma(R a, R b, R c) { return vfmaq_f32(c, a, b); }
  static R max(R a, R b) { return vmaxq_f32(a, b); }
  static R min(R a, R b) { return vminq_f32(a, b); }
  static R round(R a) { return vrndnq_f32(a); }
  // n added to p's exponent field (integer ops).
  static R ldexp(R p, R n) {
    const int32x4_t e = vshlq_n_s32(vcvtnq_s32_f32(n), 23);
    return vreinterpretq_f32_s32(vaddq_s32(vreinterpretq_s32_f32(p), e));
  }
  static R gt_select(R a, R b, R x, R y) { return vbslq_f32(vcgtq_f32(a, b), x, y); }
  static float hsum(R v) { return vaddvq_f32(v); }
  static void deinterleave(R lo, R hi, R& even, R& odd) {
    even = vuzp1q_f32(lo, hi);
    odd = vuzp2q_f32(lo, hi);
  }
  // NEON has no masked loads: through a stack buffer, touching only the first n floats.
  static R load_first(const float* p, int n) {
    float tmp[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    for (int i = 0; i < n; ++i)
      tmp[i] = p[i];
    return vld1q_f32(tmp);
  }
  static void store_first(float* p, R v, int n) {
    float tmp[4];
    vst1q_f32(tmp, v);
    for (int i = 0; i < n; ++i)
      p[i] = tmp[i];
  }
  using M = uint32x4_t;
  static M keep(unsigned bits) {
    const uint32_t lane[4] = {1, 2, 4, 8};
    return vtstq_u32(vdupq_n_u32(bits), vld1q_u32(lane));
  }
  static R load_keep(const float* p, M m) {
    return vreinterpretq_f32_u32(vandq_u32(vreinterpretq_u32_f32(vld1q_f32(p)), m));
  }
};
}  // namespace
}  // namespace cahsor::models::neon

#define CAHSOR_ISA_NS neon
#include "../simd_impl.hpp"
