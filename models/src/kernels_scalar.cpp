// Scalar reference kernels: plain loops, double-free, no tricks. Every vector backend is tested
// against these; they are also the fallback on a CPU without a supported vector unit.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "cahsor/models/kernels.hpp"
#include "kernels_internal.hpp"

namespace cahsor::models {

float mish_accurate(float x) {
  return x * std::tanh(std::log1p(std::exp(x)));
}

float mish_fast(float x) {
  if (x > 20.0f) return x;
  const float e = std::exp(x);
  const float n = e * (e + 2.0f);
  return x * n / (n + 2.0f);
}

void pack_b(const float* src, std::size_t ld_src, bool transposed, int k, int n, float* dst) {
  const int panels = static_cast<int>(round_up(static_cast<std::size_t>(n), kPanel)) / kPanel;
  for (int p = 0; p < panels; ++p) {
    float* out = dst + static_cast<std::size_t>(p) * static_cast<std::size_t>(k) * kPanel;
    for (int kk = 0; kk < k; ++kk) {
      for (int j = 0; j < kPanel; ++j) {
        const int col = p * kPanel + j;
        float v = 0.0f;
        if (col < n) {
          v = transposed ? src[static_cast<std::size_t>(col) * ld_src + kk]
                         : src[static_cast<std::size_t>(kk) * ld_src + col];
        }
        out[static_cast<std::size_t>(kk) * kPanel + j] = v;
      }
    }
  }
}

namespace scalar {
namespace {

float act1(float v, Act act, float slope, float prelu) {
  switch (act) {
    case Act::kNone:
      return v;
    case Act::kMish:
      return mish_accurate(v);
    case Act::kLeakyRelu:
      return v >= 0.0f ? v : v * slope;
    case Act::kPrelu:
      return v >= 0.0f ? v : v * prelu;
  }
  return v;
}

float packed_at(const float* b, int k, int kk, int col) {
  const int p = col / kPanel;
  return b[(static_cast<std::size_t>(p) * static_cast<std::size_t>(k) + kk) * kPanel +
           col % kPanel];
}

void gemm(const GemmArgs& g) {
  const Epilogue& e = g.ep;
  for (int i = 0; i < g.m; ++i) {
    const auto mi = static_cast<std::size_t>(i);
    for (int j = 0; j < g.n; ++j) {
      const auto nj = static_cast<std::size_t>(j);
      float acc = 0.0f;
      for (int kk = 0; kk < g.k; ++kk) {
        acc += g.a[mi * g.lda + static_cast<std::size_t>(kk)] * packed_at(g.b, g.k, kk, j);
      }
      for (int r = 0; r < e.rank; ++r) {
        acc += e.coef[mi * e.ld_coef + static_cast<std::size_t>(r)] *
               e.vecs[static_cast<std::size_t>(r) * e.ld_vecs + nj];
      }
      if (e.add != nullptr) {
        const std::size_t row = e.add_row != nullptr ? static_cast<std::size_t>(e.add_row[i]) : mi;
        acc += e.add[row * e.ld_add + nj];
      }
      if (e.row_scale != nullptr) acc *= e.row_scale[i];
      if (e.bias != nullptr) acc += e.bias[j];
      float v = act1(acc, e.act, e.slope, e.prelu != nullptr ? e.prelu[j] : 0.0f);
      if (e.post_scale != nullptr) v *= e.post_scale[j];
      if (e.post_shift != nullptr) v += e.post_shift[j];
      if (e.residual != nullptr) v += e.residual[mi * e.ld_residual + nj];
      if (e.dot_w != nullptr) {
        float& d = e.dot_out[mi * e.ld_dot];
        d = (j == 0 ? 0.0f : d) + e.dot_w[j] * v;
      } else {
        g.c[mi * g.ldc + nj] = v;
      }
    }
  }
}

// The epilogued convolution at image pixel (y, x) of output channel co (before any pooling).
float conv_at(const Conv3x3Args& a, std::size_t plane, int co, int y, int x) {
  float acc = 0.0f;
  for (int ci = 0; ci < a.cin; ++ci) {
    const float* in = a.in + static_cast<std::size_t>(ci) * plane;
    const float* wt = a.weight + (static_cast<std::size_t>(co) * a.cin + ci) * 9;
    for (int ky = 0; ky < 3; ++ky) {
      for (int kx = 0; kx < 3; ++kx) {
        // Output (y, x) sits in padded row y+1; tap (ky, kx) reads padded row y+ky (the zero
        // rows above and below the map) and column x+kx−1, zero past either end.
        const int q = x + kx - 1;
        if (q < 0 || q >= a.w) continue;
        acc += wt[ky * 3 + kx] * in[map_at(a.w, y + ky, q)];
      }
    }
  }
  float v = act1(acc, a.act, 0.0f, 0.0f);
  if (a.post_scale != nullptr) v *= a.post_scale[co];
  if (a.post_shift != nullptr) v += a.post_shift[co];
  if (a.residual != nullptr) {
    v += a.residual[static_cast<std::size_t>(co) * plane + map_at(a.w, y + 1, x)];
  }
  return v;
}

// The 2×2 pooling of v00 v01 (upper row) and v10 v11, in the order the vector kernels use.
float pool4(Pool kind, float v00, float v01, float v10, float v11) {
  return kind == Pool::kMax ? std::max(std::max(v00, v01), std::max(v10, v11))
                            : ((v00 + v10) + (v01 + v11)) * 0.25f;
}

void conv3x3(const Conv3x3Args& a) {
  const std::size_t plane = map_plane(a.h, a.w);
  const bool pooled = a.pool != Pool::kNone;
  const int ho = pooled ? a.h / 2 : a.h, wo = pooled ? a.w / 2 : a.w;
  const std::size_t out_plane = map_plane(ho, wo);
  for (int co = 0; co < a.cout; ++co) {
    float* out = a.out + static_cast<std::size_t>(co) * out_plane;
    for (int y = 0; y < ho; ++y) {
      for (int x = 0; x < wo; ++x) {
        out[map_at(wo, y + 1, x)] = pooled ? pool4(a.pool, conv_at(a, plane, co, 2 * y, 2 * x),
                                                   conv_at(a, plane, co, 2 * y, 2 * x + 1),
                                                   conv_at(a, plane, co, 2 * y + 1, 2 * x),
                                                   conv_at(a, plane, co, 2 * y + 1, 2 * x + 1))
                                           : conv_at(a, plane, co, y, x);
      }
    }
    internal::zero_pad_rows(out, ho, wo);
  }
}

void activate(float* x, std::size_t n, Act act, float slope, const float* prelu,
              std::size_t prelu_n) {
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = act1(x[i], act, slope, prelu != nullptr ? prelu[i % prelu_n] : 0.0f);
  }
}

void layernorm(const float* x, std::size_t ldx, int rows, int n, const float* gamma,
               const float* beta, float eps, float* y, std::size_t ldy) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    float* yr = y + static_cast<std::size_t>(r) * ldy;
    float mean = 0.0f;
    for (int i = 0; i < n; ++i)
      mean += xr[i];
    mean /= static_cast<float>(n);
    float var = 0.0f;
    for (int i = 0; i < n; ++i)
      var += (xr[i] - mean) * (xr[i] - mean);
    var /= static_cast<float>(n);
    const float inv = 1.0f / std::sqrt(var + eps);
    for (int i = 0; i < n; ++i)
      yr[i] = (xr[i] - mean) * inv * gamma[i] + beta[i];
  }
}

void l2_normalize(const float* x, std::size_t ldx, int rows, int n, float eps, float* y,
                  std::size_t ldy) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    float* yr = y + static_cast<std::size_t>(r) * ldy;
    float ss = 0.0f;
    for (int i = 0; i < n; ++i)
      ss += xr[i] * xr[i];
    const float inv = 1.0f / std::max(std::sqrt(ss), eps);
    for (int i = 0; i < n; ++i)
      yr[i] = xr[i] * inv;
  }
}

void row_sums(const float* x, std::size_t ldx, int rows, int n, float* sums, float* sumsq) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + static_cast<std::size_t>(r) * ldx;
    float s = 0.0f, q = 0.0f;
    for (int i = 0; i < n; ++i) {
      s += xr[i];
      q += xr[i] * xr[i];
    }
    sums[r] = s;
    sumsq[r] = q;
  }
}

}  // namespace

const Kernels kTable{Isa::kScalar, gemm, conv3x3, activate, layernorm, l2_normalize, row_sums};

}  // namespace scalar
}  // namespace cahsor::models
