#pragma once
// The hand-written inference kernels. One table of function pointers per backend (scalar reference,
// AVX2+FMA, AVX-512, NEON); every backend computes the same thing and is tested against scalar.
//
// Layouts shared by every backend (so weights are packed once, whatever backend runs them):
// - Matrices are row-major with an explicit leading dimension.
// - GEMM right-hand sides are packed by pack_b(): panels of kPanel = 16 columns, each panel a
//   contiguous [K][16] block, columns padded with zeros to a multiple of 16.
// - Feature maps are planar, rows exactly w wide, with one zero row above and one below: map c,
//   padded row r (0..h+1), column q (0..w−1) lives at data[c * plane + map_at(w, r, q)], plane =
//   map_plane(h, w). Rows 0 and h+1 are zero on input and output of every kernel. There are no
//   padding columns: a 3×3 tap past either end of a row reads zero because the kernels mask it,
//   so every vector of positions is a real pixel (no work on padding, no border to re-zero).
//   The lead before and the slack after each plane's rows are scratch that kernels may read.
#include <cstddef>
#include <cstdint>

#include "cahsor/models/isa.hpp"

namespace cahsor::models {

inline constexpr int kPanel = 16;
// Scratch before row 0 of each plane (a masked left tap of pixel (1, 0) points one float before
// row 0; the lead keeps that address inside the plane, and row 0 64-byte aligned).
inline constexpr std::size_t kMapLead = 16;
// Scratch after each plane's last row: lets vector kernels run whole chunks past the last pixel
// (covers a 64-float chunk plus one row of reads for w <= 64).
inline constexpr std::size_t kMapSlack = 160;

inline constexpr std::size_t round_up(std::size_t n, std::size_t m) {
  return (n + m - 1) / m * m;
}
inline constexpr std::size_t map_plane(int h, int w) {
  return round_up(
      kMapLead + static_cast<std::size_t>(h + 2) * static_cast<std::size_t>(w) + kMapSlack, 16);
}
// Offset of padded row r (0..h+1), column q (0..w−1) inside a plane of width w.
inline constexpr std::size_t map_at(int w, int r, int q) {
  return kMapLead + static_cast<std::size_t>(r) * static_cast<std::size_t>(w) +
         static_cast<std::size_t>(q);
}
inline constexpr std::size_t packed_b_size(int k, int n) {
  return static_cast<std::size_t>(k) * round_up(static_cast<std::size_t>(n), kPanel);
}

enum class Act : std::uint8_t { kNone, kMish, kLeakyRelu, kPrelu };

// out[m][n] = act((acc + Σ_r coef[m][r]·vecs[r][n] + add[row(m)][n]) · row_scale[m] + bias[n])
//             · post_scale[n] + post_shift[n] + residual[m][n]
// where acc = Σ_k A[m][k]·B[k][n] and every term whose pointer is null is left out.
// The low-rank term and the gathered add are what the factorised query path needs (LayerNorm
// folded through Σ and Σ², per-patch precomputed rows); post_scale/shift is a folded BatchNorm
// that follows the activation (the CAHSOR order Conv → Mish → BN).
inline constexpr int kMaxRank = 4;

struct Epilogue {
  const float* bias = nullptr;
  int rank = 0;                 // ≤ kMaxRank
  const float* coef = nullptr;  // [M][ld_coef], first `rank` used
  std::size_t ld_coef = 0;
  const float* vecs = nullptr;  // [rank][ld_vecs]
  std::size_t ld_vecs = 0;
  const float* add = nullptr;  // rows gathered by add_row (or row m when add_row is null)
  const std::int32_t* add_row = nullptr;
  std::size_t ld_add = 0;
  const float* row_scale = nullptr;  // [M]
  Act act = Act::kNone;
  float slope = 0.01f;           // LeakyReLU negative slope
  const float* prelu = nullptr;  // [N] PReLU slopes
  const float* post_scale = nullptr;
  const float* post_shift = nullptr;
  const float* residual = nullptr;  // [M][ld_residual]
  std::size_t ld_residual = 0;
  // Row dot (K > 0 only): dot_out[m · ld_dot] = Σ_j dot_w[j] · (the epilogued row m)[j] over all
  // N columns, and C is only scratch for partial K-blocks (its contents after are unspecified).
  // A layer whose single output follows a wide one (the heads' 64 → 1) is then done in the
  // registers that hold the wide row, instead of as a GEMM one column wide.
  const float* dot_w = nullptr;  // [N]
  float* dot_out = nullptr;
  std::size_t ld_dot = 0;
};

struct GemmArgs {
  int m = 0, n = 0, k = 0;
  const float* a = nullptr;  // [M][lda]
  std::size_t lda = 0;
  const float* b = nullptr;  // pack_b layout, K × N
  float* c = nullptr;        // [M][ldc]
  std::size_t ldc = 0;
  Epilogue ep;
};

inline constexpr int kConvMaxCin = 64;

enum class Pool : std::uint8_t { kNone, kMax, kAvg };

// 3×3, stride 1, padding 1 on planar maps (cin ≤ kConvMaxCin, w ≤ 64), then the
// per-channel epilogue:
// out = act(conv) · post_scale[c] + post_shift[c] (+ residual map, same geometry as the input),
// then, when pool is kMax or kAvg (h, w even), 2×2 stride-2 pooling of that, so out is a map of
// (h/2, w/2). Fused, the full-size map is never written or read back.
struct Conv3x3Args {
  const float* in = nullptr;
  int cin = 0, h = 0, w = 0;
  const float* weight = nullptr;  // [cout][cin][3][3] (PyTorch OIHW)
  int cout = 0;
  Act act = Act::kMish;
  const float* post_scale = nullptr;
  const float* post_shift = nullptr;
  const float* residual = nullptr;
  Pool pool = Pool::kNone;
  float* out = nullptr;
};

struct Kernels {
  Isa isa;
  void (*gemm)(const GemmArgs& args);
  void (*conv3x3)(const Conv3x3Args& args);
  // x[i] = act(x[i]) for i < n (PReLU slopes indexed by i % prelu_n).
  void (*activate)(float* x, std::size_t n, Act act, float slope, const float* prelu,
                   std::size_t prelu_n);
  // Row-wise LayerNorm over n columns: y = (x − μ)/sqrt(σ² + eps)·gamma + beta (biased σ²).
  void (*layernorm)(const float* x, std::size_t ldx, int rows, int n, const float* gamma,
                    const float* beta, float eps, float* y, std::size_t ldy);
  // Row-wise y = x / max(‖x‖₂, eps) (torch.nn.functional.normalize); returns nothing.
  void (*l2_normalize)(const float* x, std::size_t ldx, int rows, int n, float eps, float* y,
                       std::size_t ldy);
  // sums[r] = Σ x[r][·], sumsq[r] = Σ x[r][·]²
  void (*row_sums)(const float* x, std::size_t ldx, int rows, int n, float* sums, float* sumsq);
};

// The table for one backend; throws std::runtime_error when `isa` is not supported here.
const Kernels& kernels_for(Isa isa);
// kernels_for(default_isa()), decided once.
const Kernels& default_kernels();

// Pack W given as B[k][n] = src[k * ld_src + n] (transposed = false) or B[k][n] = src[n * ld_src +
// k] (transposed = true: a PyTorch Linear weight [out][in]) into dst of packed_b_size(k, n).
void pack_b(const float* src, std::size_t ld_src, bool transposed, int k, int n, float* dst);

// Scalar Mish, two ways: accurate x·tanh(log1p(eˣ)), and the one-exp form x·n/(n+2) with
// n = eˣ(eˣ+2) (x > 20 → x) that the vector backends evaluate.
float mish_accurate(float x);
float mish_fast(float x);

}  // namespace cahsor::models
