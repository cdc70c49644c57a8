// The vector kernels, written once against a small register-traits type V and compiled once per
// backend: each backend's translation unit defines V and CAHSOR_ISA_NS, then includes this file.
// Everything here lives in that backend's namespace so no symbol compiled with one ISA's flags
// can be picked by the linker for another (no std:: templates are instantiated in here either).
//
// V provides: R (register), W (lanes), zero, set1, loadu, storeu, add, sub, mul, div, fma
// (a·b + c), max, min, round (to nearest), gt_select(a, b, x, y)
// (a > b ? x : y), ldexp(p, n) (p·2^n for integral n, p and the result normal), hsum,
// deinterleave(lo, hi, even, odd) (the even and odd lanes of the 2W floats
// lo:hi), load_first / store_first (the first 0 ≤ n < W lanes; no access past them), M (a lane
// mask), keep(bits) (the mask keeping the lanes whose bit is set) and load_keep(p, m) (a load
// with the other lanes zero; p..p+W must be readable), and constants kConvCB × kConvVB (output
// channels × vector registers of positions in the convolution's register tile), kMR (GEMM rows)
// and kNP (GEMM panels per tile).
#ifndef CAHSOR_ISA_NS
#error "define CAHSOR_ISA_NS and the traits type V before including simd_impl.hpp"
#endif

namespace cahsor::models::CAHSOR_ISA_NS {
namespace {

using R = V::R;
constexpr int W = V::W;

inline std::size_t zu(int v) {
  return static_cast<std::size_t>(v);
}
inline int imin(int a, int b) {
  return a < b ? a : b;
}

// Partial load/store of the first n < W lanes: never touches memory past n, so it is exact at
// array ends and clean under AddressSanitizer.
inline R load_n(const float* p, int n) {
  return n >= W ? V::loadu(p) : V::load_first(p, n);
}
inline void store_n(float* p, R v, int n) {
  if (n >= W) {
    V::storeu(p, v);
  } else {
    V::store_first(p, v, n);
  }
}

// e^x for x already clamped to [-87, 20]: x = n·ln2 + r, |r| ≤ ln2/2, then a degree-5 minimax
// polynomial for e^r (relative error 2.1e-7 evaluated in float, below the 2.4e-7 of the
// degree-6 Taylor form it replaces) and p·2^n (V::ldexp). One reduction constant is enough
// here: float(ln2) is off by 1.9e-9, so |n| ≤ 126 moves r by at most 2.4e-7.
inline R vexp_clamped(R x) {
  const R n = V::round(V::mul(x, V::set1(1.44269504088896341f)));
  const R r = V::fma(n, V::set1(-0.693147182464599609375f), x);
  R p = V::set1(0.008297654800117016f);
  p = V::fma(p, r, V::set1(0.04191538318991661f));
  p = V::fma(p, r, V::set1(0.16667574644088745f));
  p = V::fma(p, r, V::set1(0.49998894333839417f));
  p = V::fma(p, r, V::set1(0.9999997019767761f));
  p = V::fma(p, r, V::set1(1.0000001192092896f));
  return V::ldexp(p, n);
}

// Mish(x) = x·tanh(softplus x) = x·n/(n+2), n = eˣ(eˣ+2). eˣ is taken at x clamped to
// [−87, 20]: above 20, n/(n+2) = 1 in float already (PyTorch switches softplus to x there), so
// the result is x without a select; below −87 the result is ~1e-36·x either way.
// What bounds the CNN is the FMA pipes (the convolutions and most of this). A divide runs on
// the divider beside them (measured on Zen 5: one 512-bit divide per 2.5 cycles, concurrent
// with 2 FMAs per cycle), and is exact; a reciprocal estimate with a Newton step took 2.5 FMA
// slots. The clamps, rounding and the exponent arithmetic of V::ldexp run on the other pipes.
inline R vmish(R x) {
  const R e = vexp_clamped(V::max(V::min(x, V::set1(20.0f)), V::set1(-87.0f)));
  const R n = V::mul(e, V::add(e, V::set1(2.0f)));
  return V::div(V::mul(x, n), V::add(n, V::set1(2.0f)));
}

// The activation as a template argument where a kernel applies it to a whole register tile:
// decided per register at run time, each one costs a branch chain and a reload of the Mish
// constants, and the compiler cannot interleave the tile's independent evaluations.
template <Act ACT>
inline R vact_t(R v, R slope, R prelu) {
  if constexpr (ACT == Act::kMish) return vmish(v);
  if constexpr (ACT == Act::kLeakyRelu) return V::gt_select(V::zero(), v, V::mul(v, slope), v);
  if constexpr (ACT == Act::kPrelu) return V::gt_select(V::zero(), v, V::mul(v, prelu), v);
  (void)slope;
  (void)prelu;
  return v;
}

inline R vact(R v, Act act, float slope, R prelu) {
  switch (act) {
    case Act::kNone:
      return v;
    case Act::kMish:
      return vact_t<Act::kMish>(v, V::zero(), prelu);
    case Act::kLeakyRelu:
      return vact_t<Act::kLeakyRelu>(v, V::set1(slope), prelu);
    case Act::kPrelu:
      return vact_t<Act::kPrelu>(v, V::zero(), prelu);
  }
  return v;
}

// ------------------------------------------------------------------------------------------
// GEMM: C = epilogue(A · B), B packed in 16-column panels. Blocked over N (256 columns) and K
// (256) so a K-block of the B panels stays in L2 and one tile's B stays in L1; A is read in
// place (rows broadcast lane by lane). Tiles are MR rows × NP panels, sized per backend so the
// accumulators, one B row of the tile and a broadcast fit the register file.
// ------------------------------------------------------------------------------------------
constexpr int kRP = kPanel / W;  // registers per panel
constexpr int kMR = V::kMR;
constexpr int kNP = V::kNP;  // panels per tile: kMR × kNP·kRP accumulators
constexpr int kNC = 256;
constexpr int kKC = 256;

// One row of a tile, out of line (epilogue_span picks the activation's instance once per row):
// inlining it into every tile shape multiplies compile time
// (and code size) for no measurable gain. The Epilogue is copied to locals and the row-invariant
// factors are broadcast once, so the column loop is loads, FMAs and one store per register.
// acc == nullptr: the product is zero (K = 0); the epilogue alone fills the row span.
template <Act ACT>
void epilogue_span_t(const GemmArgs& g, int m, int n0, int nregs, R* acc) {
  const Epilogue e = g.ep;
  const R slope = V::set1(e.slope);
  const std::size_t mi = zu(m);
  const int rank = e.rank < kMaxRank ? e.rank : kMaxRank;
  R coef[kMaxRank];
  const float* vec[kMaxRank];
  for (int r = 0; r < rank; ++r) {
    coef[r] = V::set1(e.coef[mi * e.ld_coef + zu(r)]);
    vec[r] = e.vecs + zu(r) * e.ld_vecs + zu(n0);
  }
  const float* add =
      e.add != nullptr ? e.add + (e.add_row != nullptr ? zu(e.add_row[m]) : mi) * e.ld_add + zu(n0)
                       : nullptr;
  const bool has_rs = e.row_scale != nullptr;
  const R rs = has_rs ? V::set1(e.row_scale[m]) : V::set1(1.0f);
  const float* bias = e.bias != nullptr ? e.bias + n0 : nullptr;
  const float* prelu = e.prelu != nullptr ? e.prelu + n0 : nullptr;
  const float* ps = e.post_scale != nullptr ? e.post_scale + n0 : nullptr;
  const float* pt = e.post_shift != nullptr ? e.post_shift + n0 : nullptr;
  const float* res = e.residual != nullptr ? e.residual + mi * e.ld_residual + zu(n0) : nullptr;
  const int valid = g.n - n0;
  float* crow = g.c + mi * g.ldc + zu(n0);
  for (int j = 0; j < nregs; ++j) {
    const int o = j * W;
    const int nv = valid - o;
    if (nv <= 0) break;
    R v = acc != nullptr ? acc[j] : V::zero();
    for (int r = 0; r < rank; ++r)
      v = V::fma(coef[r], load_n(vec[r] + o, nv), v);
    if (add != nullptr) v = V::add(v, load_n(add + o, nv));
    if (has_rs) v = V::mul(v, rs);
    if (bias != nullptr) v = V::add(v, load_n(bias + o, nv));
    v = vact_t<ACT>(v, slope, prelu != nullptr ? load_n(prelu + o, nv) : V::zero());
    if (ps != nullptr) v = V::mul(v, load_n(ps + o, nv));
    if (pt != nullptr) v = V::add(v, load_n(pt + o, nv));
    if (res != nullptr) v = V::add(v, load_n(res + o, nv));
    if (acc != nullptr) {
      acc[j] = v;
    } else {
      store_n(crow + o, v, nv);
    }
  }
}

__attribute__((noinline)) void epilogue_span(const GemmArgs& g, int m, int n0, int nregs, R* acc) {
  switch (g.ep.act) {
    case Act::kNone:
      epilogue_span_t<Act::kNone>(g, m, n0, nregs, acc);
      return;
    case Act::kMish:
      epilogue_span_t<Act::kMish>(g, m, n0, nregs, acc);
      return;
    case Act::kLeakyRelu:
      epilogue_span_t<Act::kLeakyRelu>(g, m, n0, nregs, acc);
      return;
    case Act::kPrelu:
      epilogue_span_t<Act::kPrelu>(g, m, n0, nregs, acc);
      return;
  }
}

// Besides a low-rank term and a bias, nothing but LeakyReLU (0 ≤ slope ≤ 1, so max(v, s·v))
// or no activation: the epilogues the register fast paths below and rank_rows handle.
inline bool rank_bias_leaky_only(const Epilogue& e) {
  return e.add == nullptr && e.row_scale == nullptr && e.prelu == nullptr &&
         e.post_scale == nullptr && e.post_shift == nullptr && e.residual == nullptr &&
         (e.act == Act::kNone || (e.act == Act::kLeakyRelu && e.slope >= 0.0f && e.slope <= 1.0f));
}

// Only a bias and LeakyReLU (or no activation), the heads' hidden layers: applied in the tile's
// registers. The general row epilogue is out of line and goes through memory; per 6 x 64 tile
// of K = 256 that cost about a tenth of the product's time.
inline bool bias_act_only(const Epilogue& e) {
  return e.rank == 0 && rank_bias_leaky_only(e);
}

template <int NR>
inline void bias_act_regs(const GemmArgs& g, int n0, R* acc, R slope) {
  const bool leaky = g.ep.act == Act::kLeakyRelu;
#pragma GCC unroll 16
  for (int j = 0; j < NR; ++j) {
    const int nv = g.n - (n0 + j * W);
    if (nv <= 0) break;
    R v = acc[j];
    if (g.ep.bias != nullptr) v = V::add(v, load_n(g.ep.bias + n0 + j * W, nv));
    // max(v, s·v) is LeakyReLU for 0 ≤ s ≤ 1 (bias_act_only checked it).
    if (leaky) v = V::max(v, V::mul(v, slope));
    acc[j] = v;
  }
}

// Epilogue.dot_w: this tile's part of row m's dot; the row's first tile writes, the others add
// (a row's tiles run in column order). Lanes past N are zero in acc and in the masked load.
template <int NR>
inline void row_dot(const GemmArgs& g, int m, int n0, const R* acc) {
  R s = V::zero();
#pragma GCC unroll 16
  for (int j = 0; j < NR; ++j) {
    const int nv = g.n - (n0 + j * W);
    if (nv <= 0) break;
    s = V::fma(acc[j], load_n(g.ep.dot_w + n0 + j * W, nv), s);
  }
  const float d = V::hsum(s);
  float& out = g.ep.dot_out[zu(m) * g.ep.ld_dot];
  out = n0 == 0 ? d : out + d;
}

template <int MR, int NP>
void gemm_tile(const GemmArgs& g, int m0, int n0, int k0, int kc, bool first, bool last) {
  constexpr int NR = NP * kRP;
  R acc[MR][NR];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i) {
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j)
      acc[i][j] = V::zero();
  }
  const float* bp[NP];
  for (int p = 0; p < NP; ++p) {
    bp[p] = g.b + (zu(n0 / kPanel + p) * zu(g.k) + zu(k0)) * kPanel;
  }
  const float* a = g.a + zu(m0) * g.lda + zu(k0);
  for (int k = 0; k < kc; ++k) {
    R b[NR];
#pragma GCC unroll 16
    for (int p = 0; p < NP; ++p) {
#pragma GCC unroll 16
      for (int r = 0; r < kRP; ++r)
        b[p * kRP + r] = V::loadu(bp[p] + zu(k) * kPanel + zu(r * W));
    }
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const R av = V::set1(a[zu(i) * g.lda + zu(k)]);
#pragma GCC unroll 16
      for (int j = 0; j < NR; ++j)
        acc[i][j] = V::fma(av, b[j], acc[i][j]);
    }
  }
  const bool in_regs = last && bias_act_only(g.ep);
  const bool dot = last && g.ep.dot_w != nullptr;
  const R slope = V::set1(g.ep.slope);
  for (int i = 0; i < MR; ++i) {
    float* c = g.c + zu(m0 + i) * g.ldc;
    if (!first) {
#pragma GCC unroll 16
      for (int j = 0; j < NR; ++j) {
        const int nv = g.n - (n0 + j * W);
        if (nv > 0) acc[i][j] = V::add(acc[i][j], load_n(c + zu(n0 + j * W), nv));
      }
    }
    if (in_regs) {
      bias_act_regs<NR>(g, n0, acc[i], slope);
    } else if (last) {
      epilogue_span(g, m0 + i, n0, NR, acc[i]);
    }
    if (dot) {
      row_dot<NR>(g, m0 + i, n0, acc[i]);
      continue;
    }
#pragma GCC unroll 16
    for (int j = 0; j < NR; ++j) {
      const int nv = g.n - (n0 + j * W);
      if (nv > 0) store_n(c + zu(n0 + j * W), acc[i][j], nv);
    }
  }
}

// The last tile of a row block may span fewer than kNP panels: pick the tile that fits.
template <int MR, int NP>
void gemm_tail(const GemmArgs& g, int panels, int m0, int n0, int k0, int kc, bool first,
               bool last) {
  if constexpr (NP > 1) {
    if (panels < NP) {
      gemm_tail<MR, NP - 1>(g, panels, m0, n0, k0, kc, first, last);
      return;
    }
  }
  gemm_tile<MR, NP>(g, m0, n0, k0, kc, first, last);
}

template <int MR>
void gemm_rows(const GemmArgs& g, int m0, int n_begin, int n_end, int k0, int kc, bool first,
               bool last) {
  for (int n0 = n_begin; n0 < n_end; n0 += kNP * kPanel) {
    const int panels = (n_end - n0 + kPanel - 1) / kPanel;
    gemm_tail<MR, kNP>(g, panels < kNP ? panels : kNP, m0, n0, k0, kc, first, last);
  }
}

template <int MR>
void gemm_dispatch(const GemmArgs& g, int mr, int m0, int nb, int ne, int k0, int kc, bool first,
                   bool last) {
  if constexpr (MR > 1) {
    if (mr < MR) {
      gemm_dispatch<MR - 1>(g, mr, m0, nb, ne, k0, kc, first, last);
      return;
    }
  }
  gemm_rows<MR>(g, m0, nb, ne, k0, kc, first, last);
}

// Rows in blocks of kMC so a block's A rows (≤ kMC × K) and C tile (kMC × kNC) stay in L2
// while the B block streams through; large M is otherwise bound by re-reading C and A.
constexpr int kMC = 96;

// K = 0 with only a low-rank term, a bias and LeakyReLU (or no activation): the shared-control
// heads' first layers, 768 columns per candidate as a rank-4 product. The general epilogue
// tests every optional term per register and spills the row through memory; here the rank and
// the activation are compile-time, the row's coefficients stay in registers and each output
// register is RANK FMAs, two activation ops and a store.
template <int RANK, bool LEAKY>
R rank_row_reg(const R* coef, const float* const* vec, const float* bias, int j, int nv, R slope) {
  R v = bias != nullptr ? load_n(bias + j, nv) : V::zero();
#pragma GCC unroll 4
  for (int r = 0; r < RANK; ++r)
    v = V::fma(coef[r], load_n(vec[r] + j, nv), v);
  // max(v, s·v) is LeakyReLU for 0 ≤ s ≤ 1 (checked by the caller).
  if constexpr (LEAKY) v = V::max(v, V::mul(v, slope));
  return v;
}

template <int RANK, bool LEAKY>
void rank_rows(const GemmArgs& g) {
  const Epilogue& e = g.ep;
  const R slope = V::set1(e.slope);
  const int n = g.n, nfull = g.n - g.n % W;
  const float* bias = e.bias;
  const float* vec[RANK > 0 ? RANK : 1] = {};
  for (int r = 0; r < RANK; ++r)
    vec[r] = e.vecs + zu(r) * e.ld_vecs;
  for (int m = 0; m < g.m; ++m) {
    R coef[RANK > 0 ? RANK : 1];
#pragma GCC unroll 4
    for (int r = 0; r < RANK; ++r)
      coef[r] = V::set1(e.coef[zu(m) * e.ld_coef + zu(r)]);
    float* crow = g.c + zu(m) * g.ldc;
    for (int j = 0; j < nfull; j += W)
      V::storeu(crow + j, rank_row_reg<RANK, LEAKY>(coef, vec, bias, j, W, slope));
    if (nfull < n) {
      store_n(crow + nfull, rank_row_reg<RANK, LEAKY>(coef, vec, bias, nfull, n - nfull, slope),
              n - nfull);
    }
  }
}

template <int RANK>
bool rank_rows_dispatch(const GemmArgs& g) {
  const Epilogue& e = g.ep;
  if (e.rank != RANK) {
    if constexpr (RANK > 0) return rank_rows_dispatch<RANK - 1>(g);
    return false;
  }
  if (!rank_bias_leaky_only(e)) return false;
  if (e.act == Act::kNone) {
    rank_rows<RANK, false>(g);
  } else {
    rank_rows<RANK, true>(g);
  }
  return true;
}

void gemm(const GemmArgs& g) {
  if (g.m <= 0 || g.n <= 0) return;
  if (g.k == 0) {
    if (rank_rows_dispatch<kMaxRank>(g)) return;
    // Any other epilogue without a product: run it over whole rows instead of per tile, so the
    // per-row setup is paid once.
    const int nregs = (g.n + W - 1) / W;
    for (int m = 0; m < g.m; ++m)
      epilogue_span(g, m, 0, nregs, nullptr);
    return;
  }
  for (int mb = 0; mb < g.m; mb += kMC) {
    const int me = imin(g.m, mb + kMC);
    for (int nb = 0; nb < g.n; nb += kNC) {
      const int ne = imin(g.n, nb + kNC);
      int k0 = 0;
      do {
        // A short remainder joins the block before it (K = 512 + 8 for the query path's heads):
        // a block of its own would cost a full reload and store of the C tile for a few FMAs.
        int kc = imin(kKC, g.k - k0);
        if (g.k - k0 - kc <= kKC / 8) kc = g.k - k0;
        const bool first = k0 == 0;
        const bool last = k0 + kc >= g.k;
        for (int m0 = mb; m0 < me; m0 += kMR) {
          gemm_dispatch<kMR>(g, imin(kMR, me - m0), m0, nb, ne, k0, kc, first, last);
        }
        k0 += kc;
      } while (k0 < g.k);
    }
  }
}

// ------------------------------------------------------------------------------------------
// 3×3 convolution on planar maps whose rows are exactly w wide (kernels.hpp). In the flattened
// plane a 3×3 tap is a constant offset, so the convolution is nine shifted multiply-adds over
// the one contiguous range of interior pixels. A left tap of a row's first pixel (and a right
// tap of its last) lands on the neighbouring row: those lanes are loaded as zero (V::load_keep),
// which is the zero padding, so no position is spent on padding columns.
// Register tile: kCB output channels × kVB vectors of positions; the range's last piece takes
// single vectors. Tiles whose vectors hold no row end skip the masks.
// ------------------------------------------------------------------------------------------
constexpr int kCB = V::kConvCB;
constexpr int kVB = V::kConvVB;
constexpr unsigned kAllLanes = (1u << W) - 1;

struct ConvGeom {
  std::size_t plane;
  int w;
  std::ptrdiff_t off[9];
};

// (c + step) mod w for 0 ≤ c < w. Tiles step through the range in order, so the column of each
// vector's first lane is carried along instead of divided out of its position.
inline int advance_column(int c, int step, int w) {
  c += step;
  while (c >= w)
    c -= w;
  return c;
}

// The lanes of a vector whose first lane is in column c0 that are not in column col.
inline unsigned lanes_off_column(int c0, int w, int col) {
  unsigned drop = 0;
  for (int i = col >= c0 ? col - c0 : col - c0 + w; i < W; i += w)
    drop |= 1u << i;
  return kAllLanes & ~drop;
}

// A tile's row ends: the lanes of each of its N vectors that a left or a right tap keeps.
template <int N>
struct RowEnds {
  unsigned keep_l[N], keep_r[N];
  bool any = false;  // some lane is masked: the tile takes its masked instance
  // Vector v's first lane is in column c0. A vector wholly past the row's end (c0 ≥ w) is
  // computed and not stored, so it needs no mask.
  void set(int v, int c0, int w) {
    keep_l[v] = c0 < w ? lanes_off_column(c0, w, 0) : kAllLanes;
    keep_r[v] = c0 < w ? lanes_off_column(c0, w, w - 1) : kAllLanes;
    any = any || keep_l[v] != kAllLanes || keep_r[v] != kAllLanes;
  }
};

// The input load of tap column kx (0 left, 1 centre, 2 right) for a tile's vector v. With EDGE
// the lanes whose tap falls past a row's end load zero, which is the padding.
template <int N, bool EDGE>
struct TapLoader {
  typename V::M ml[N], mr[N];
  explicit TapLoader(const RowEnds<N>& re) {
    if constexpr (EDGE) {
      for (int v = 0; v < N; ++v) {
        ml[v] = V::keep(re.keep_l[v]);
        mr[v] = V::keep(re.keep_r[v]);
      }
    } else {
      (void)re;
    }
  }
  R operator()(const float* src, int kx, int v) const {
    if constexpr (EDGE) {
      if (kx == 0) return V::load_keep(src, ml[v]);
      if (kx == 2) return V::load_keep(src, mr[v]);
    }
    return V::loadu(src);
  }
};

// Output channel co's epilogue before any residual: act(acc) · post_scale + post_shift, with
// the scale s and shift t broadcast once per channel (channel_affine).
inline void channel_affine(const Conv3x3Args& a, int co, R& s, R& t) {
  s = a.post_scale != nullptr ? V::set1(a.post_scale[co]) : V::set1(1.0f);
  t = a.post_shift != nullptr ? V::set1(a.post_shift[co]) : V::zero();
}
template <bool MISH>
inline R conv_epilogue(const Conv3x3Args& a, R acc, R s, R t) {
  const R act =
      MISH ? vact_t<Act::kMish>(acc, V::zero(), V::zero()) : vact(acc, a.act, 0.0f, V::zero());
  return V::fma(act, s, t);
}

template <int CB, int VB, bool MISH, bool EDGE>
void conv_tile(const Conv3x3Args& a, const ConvGeom& gm, const float* wl, int co0,
               std::ptrdiff_t pos, const RowEnds<VB>& ends) {
  R acc[CB][VB];
#pragma GCC unroll 16
  for (int c = 0; c < CB; ++c) {
#pragma GCC unroll 16
    for (int v = 0; v < VB; ++v)
      acc[c][v] = V::zero();
  }
  const TapLoader<VB, EDGE> load(ends);
  for (int ci = 0; ci < a.cin; ++ci) {
    const float* ip = a.in + zu(ci) * gm.plane + kMapLead + pos;
    const float* wt = wl + ci * 9 * CB;
#pragma GCC unroll 16
    for (int t = 0; t < 9; ++t) {
      R x[VB];
#pragma GCC unroll 16
      for (int v = 0; v < VB; ++v)
        x[v] = load(ip + gm.off[t] + v * W, t % 3, v);
#pragma GCC unroll 16
      for (int c = 0; c < CB; ++c) {
        const R wv = V::set1(wt[t * CB + c]);
#pragma GCC unroll 16
        for (int v = 0; v < VB; ++v)
          acc[c][v] = V::fma(wv, x[v], acc[c][v]);
      }
    }
  }
#pragma GCC unroll 16
  for (int c = 0; c < CB; ++c) {
    const int co = co0 + c;
    R s, t;
    channel_affine(a, co, s, t);
    float* op = a.out + zu(co) * gm.plane + kMapLead + pos;
    const float* rp =
        a.residual != nullptr ? a.residual + zu(co) * gm.plane + kMapLead + pos : nullptr;
#pragma GCC unroll 16
    for (int v = 0; v < VB; ++v) {
      R y = conv_epilogue<MISH>(a, acc[c][v], s, t);
      if (rp != nullptr) y = V::add(y, V::loadu(rp + v * W));
      V::storeu(op + v * W, y);
    }
  }
}

// The tile at pos, whose first lane is in column c0; returns the column after the tile.
template <int CB, int VB, bool MISH>
int conv_tile_at(const Conv3x3Args& a, const ConvGeom& gm, const float* wl, int co0,
                 std::ptrdiff_t pos, int c0) {
  RowEnds<VB> ends;
  for (int v = 0; v < VB; ++v) {
    ends.set(v, c0, gm.w);
    c0 = advance_column(c0, W, gm.w);
  }
  if (ends.any) {
    conv_tile<CB, VB, MISH, true>(a, gm, wl, co0, pos, ends);
  } else {
    conv_tile<CB, VB, MISH, false>(a, gm, wl, co0, pos, ends);
  }
  return c0;
}

// A block's weights interleaved [ci][tap][c]: every broadcast comes off one pointer.
template <int CB>
void interleave_weights(const Conv3x3Args& a, int co0, float* wl) {
  for (int ci = 0; ci < a.cin; ++ci) {
    for (int t = 0; t < 9; ++t) {
      for (int c = 0; c < CB; ++c) {
        wl[(ci * 9 + t) * CB + c] = a.weight[(zu(co0 + c) * zu(a.cin) + zu(ci)) * 9 + zu(t)];
      }
    }
  }
}

// Mish (the CNN's activation) gets its own instances; anything else is decided per register.
template <int CB, bool MISH>
void conv_block(const Conv3x3Args& a, const ConvGeom& gm, int co0) {
  const std::ptrdiff_t start = gm.w;                                       // row 1, column 0
  const std::ptrdiff_t end = static_cast<std::ptrdiff_t>(a.h + 1) * gm.w;  // row h+1
  alignas(64) float wl[kConvMaxCin * 9 * CB];
  interleave_weights<CB>(a, co0, wl);
  std::ptrdiff_t pos = start;
  int c0 = 0;
  for (; end - pos > (kVB - 1) * W; pos += kVB * W)
    c0 = conv_tile_at<CB, kVB, MISH>(a, gm, wl, co0, pos, c0);
  for (; pos < end; pos += W)
    c0 = conv_tile_at<CB, 1, MISH>(a, gm, wl, co0, pos, c0);
}

inline void zero_floats(float* p, int n) {
  int i = 0;
  for (; i + W <= n; i += W) {
    V::storeu(p + i, V::zero());
    // Keeps the compiler from turning the loop into a memset call, which costs more than
    // these few stores (measured: 1.7 % of a vision encoder call).
    asm volatile("" ::: "memory");
  }
  if (i < n) V::store_first(p + i, V::zero(), n - i);
}

// Rows 0 and h+1 of a plane: the zero rows the taps read above and below the map.
inline void zero_pad_rows(float* plane, int h, int w) {
  zero_floats(plane + map_at(w, 0, 0), w);
  zero_floats(plane + map_at(w, h + 1, 0), w);
}

// ------------------------------------------------------------------------------------------
// Convolution with 2×2 pooling fused into the epilogue. A tile is CB output channels × the two
// image rows 2·yo and 2·yo + 1 × VBH vectors of columns from column c (even). After the
// epilogue the two rows are combined lane by lane, then column pairs (one deinterleave per two
// vectors), which gives VBH·W/2 pixels of output row yo; lanes past the row's end are computed
// and not stored. The register count is the plain tile's: kCB·kVB = CB·2·VBH accumulators.
// ------------------------------------------------------------------------------------------
template <int CB, int VBH, bool MISH, bool EDGE>
void conv_pool_tile(const Conv3x3Args& a, const ConvGeom& gm, const float* wl, int co0, int yo,
                    int col, const RowEnds<VBH>& ends) {
  R acc[CB][2][VBH];
#pragma GCC unroll 16
  for (int c = 0; c < CB; ++c) {
#pragma GCC unroll 2
    for (int r = 0; r < 2; ++r) {
#pragma GCC unroll 4
      for (int v = 0; v < VBH; ++v)
        acc[c][r][v] = V::zero();
    }
  }
  const TapLoader<VBH, EDGE> load(ends);
  const std::ptrdiff_t w = gm.w;
  // Image row 2·yo + r is padded row 2·yo + 1 + r; its tap row ky reads padded row 2·yo + r + ky.
  const std::ptrdiff_t base = kMapLead + 2 * yo * w + col;
  for (int ci = 0; ci < a.cin; ++ci) {
    const float* ip = a.in + zu(ci) * gm.plane + base;
    const float* wt = wl + ci * 9 * CB;
#pragma GCC unroll 3
    for (int ky = 0; ky < 3; ++ky) {
#pragma GCC unroll 3
      for (int kx = 0; kx < 3; ++kx) {
        R x[2][VBH];
#pragma GCC unroll 2
        for (int r = 0; r < 2; ++r) {
#pragma GCC unroll 4
          for (int v = 0; v < VBH; ++v)
            x[r][v] = load(ip + (ky + r) * w + kx - 1 + v * W, kx, v);
        }
#pragma GCC unroll 16
        for (int c = 0; c < CB; ++c) {
          const R wv = V::set1(wt[(ky * 3 + kx) * CB + c]);
#pragma GCC unroll 2
          for (int r = 0; r < 2; ++r) {
#pragma GCC unroll 4
            for (int v = 0; v < VBH; ++v)
              acc[c][r][v] = V::fma(wv, x[r][v], acc[c][r][v]);
          }
        }
      }
    }
  }
  const bool is_max = a.pool == Pool::kMax;
  const int wo = gm.w / 2;
  const std::size_t out_plane = map_plane(a.h / 2, wo);
  const int valid = imin(VBH * W / 2, wo - col / 2);
#pragma GCC unroll 16
  for (int c = 0; c < CB; ++c) {
    const int co = co0 + c;
    R s, t;
    channel_affine(a, co, s, t);
    const float* rp = a.residual != nullptr
                          ? a.residual + zu(co) * gm.plane + base + w  // padded row 2·yo + 1
                          : nullptr;
    R m[VBH];
#pragma GCC unroll 4
    for (int v = 0; v < VBH; ++v) {
      R y[2];
#pragma GCC unroll 2
      for (int r = 0; r < 2; ++r) {
        y[r] = conv_epilogue<MISH>(a, acc[c][r][v], s, t);
        if (rp != nullptr) y[r] = V::add(y[r], V::loadu(rp + r * w + v * W));
      }
      m[v] = is_max ? V::max(y[0], y[1]) : V::add(y[0], y[1]);
    }
    R e, d;
    V::deinterleave(m[0], m[VBH - 1], e, d);
    const R p = is_max ? V::max(e, d) : V::mul(V::add(e, d), V::set1(0.25f));
    store_n(a.out + zu(co) * out_plane + map_at(wo, yo + 1, col / 2), p, valid);
  }
}

template <int CB, int VBH, bool MISH>
void conv_pool_block(const Conv3x3Args& a, const ConvGeom& gm, int co0) {
  alignas(64) float wl[kConvMaxCin * 9 * CB];
  interleave_weights<CB>(a, co0, wl);
  for (int yo = 0; yo < a.h / 2; ++yo) {
    for (int col = 0; col < gm.w; col += VBH * W) {
      RowEnds<VBH> ends;
      for (int v = 0; v < VBH; ++v)
        ends.set(v, col + v * W, gm.w);
      if (ends.any) {
        conv_pool_tile<CB, VBH, MISH, true>(a, gm, wl, co0, yo, col, ends);
      } else {
        conv_pool_tile<CB, VBH, MISH, false>(a, gm, wl, co0, yo, col, ends);
      }
    }
  }
}

template <int CB, int VBH>
void conv_pool(const Conv3x3Args& a, const ConvGeom& gm) {
  const bool mish = a.act == Act::kMish;
  int co = 0;
  for (; co + CB <= a.cout; co += CB)
    mish ? conv_pool_block<CB, VBH, true>(a, gm, co) : conv_pool_block<CB, VBH, false>(a, gm, co);
  for (; co < a.cout; ++co)
    mish ? conv_pool_block<1, VBH, true>(a, gm, co) : conv_pool_block<1, VBH, false>(a, gm, co);
}

void conv3x3(const Conv3x3Args& a) {
  ConvGeom gm;
  gm.plane = map_plane(a.h, a.w);
  gm.w = a.w;
  const std::ptrdiff_t w = a.w;
  const std::ptrdiff_t off[9] = {-w - 1, -w, -w + 1, -1, 0, 1, w - 1, w, w + 1};
  for (int t = 0; t < 9; ++t)
    gm.off[t] = off[t];
  if (a.pool != Pool::kNone) {
    // Two vectors per row where the row holds them, else one (then half the lanes pool).
    constexpr int kAcc = kCB * kVB;
    if (a.w >= 2 * W) {
      conv_pool<kAcc / 4, 2>(a, gm);
    } else {
      conv_pool<kAcc / 2, 1>(a, gm);
    }
    const std::size_t out_plane = map_plane(a.h / 2, a.w / 2);
    for (int c = 0; c < a.cout; ++c)
      zero_pad_rows(a.out + zu(c) * out_plane, a.h / 2, a.w / 2);
    return;
  }
  const bool mish = a.act == Act::kMish;
  int co = 0;
  for (; co + kCB <= a.cout; co += kCB)
    mish ? conv_block<kCB, true>(a, gm, co) : conv_block<kCB, false>(a, gm, co);
  for (; co < a.cout; ++co)
    mish ? conv_block<1, true>(a, gm, co) : conv_block<1, false>(a, gm, co);
  // The last vector of the range may have run on into row h+1.
  for (int c = 0; c < a.cout; ++c)
    zero_pad_rows(a.out + zu(c) * gm.plane, a.h, a.w);
}

void activate_range(float* x, int n, Act act, float slope, const float* prelu) {
  int i = 0;
  for (; i + W <= n; i += W) {
    V::storeu(x + i, vact(V::loadu(x + i), act, slope,
                          prelu != nullptr ? V::loadu(prelu + i) : V::zero()));
  }
  if (i < n) {
    store_n(x + i,
            vact(load_n(x + i, n - i), act, slope,
                 prelu != nullptr ? load_n(prelu + i, n - i) : V::zero()),
            n - i);
  }
}

void activate(float* x, std::size_t n, Act act, float slope, const float* prelu,
              std::size_t prelu_n) {
  if (act == Act::kPrelu && prelu_n > 1) {
    // Slopes repeat every prelu_n elements: walk the array in segments of that length.
    for (std::size_t s = 0; s < n; s += prelu_n) {
      const std::size_t len = n - s < prelu_n ? n - s : prelu_n;
      activate_range(x + s, static_cast<int>(len), act, slope, prelu);
    }
    return;
  }
  const float one_slope = (act == Act::kPrelu && prelu != nullptr) ? prelu[0] : slope;
  const Act a = act == Act::kPrelu ? Act::kLeakyRelu : act;
  constexpr std::size_t kChunk = 1u << 20;
  for (std::size_t s = 0; s < n; s += kChunk) {
    const std::size_t len = n - s < kChunk ? n - s : kChunk;
    activate_range(x + s, static_cast<int>(len), a, one_slope, nullptr);
  }
}

inline float sum_row(const float* x, int n) {
  R acc = V::zero();
  int i = 0;
  for (; i + W <= n; i += W)
    acc = V::add(acc, V::loadu(x + i));
  if (i < n) acc = V::add(acc, load_n(x + i, n - i));
  return V::hsum(acc);
}

inline float sumsq_row(const float* x, int n, float shift) {
  R acc = V::zero();
  const R sh = V::set1(shift);
  int i = 0;
  for (; i + W <= n; i += W) {
    const R d = V::sub(V::loadu(x + i), sh);
    acc = V::fma(d, d, acc);
  }
  if (i < n) {
    // Lanes past n load 0; subtracting the shift there would add shift², so mask them back.
    alignas(64) float tmp[W] = {};
    for (int j = 0; j < n - i; ++j)
      tmp[j] = x[i + j] - shift;
    const R d = V::loadu(tmp);
    acc = V::fma(d, d, acc);
  }
  return V::hsum(acc);
}

void layernorm(const float* x, std::size_t ldx, int rows, int n, const float* gamma,
               const float* beta, float eps, float* y, std::size_t ldy) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + zu(r) * ldx;
    float* yr = y + zu(r) * ldy;
    const float mean = sum_row(xr, n) / static_cast<float>(n);
    const float var = sumsq_row(xr, n, mean) / static_cast<float>(n);
    const R inv = V::set1(1.0f / __builtin_sqrtf(var + eps));
    const R mu = V::set1(mean);
    int i = 0;
    for (; i + W <= n; i += W) {
      const R v = V::mul(V::sub(V::loadu(xr + i), mu), inv);
      V::storeu(yr + i, V::fma(v, V::loadu(gamma + i), V::loadu(beta + i)));
    }
    if (i < n) {
      const int t = n - i;
      const R v = V::mul(V::sub(load_n(xr + i, t), mu), inv);
      store_n(yr + i, V::fma(v, load_n(gamma + i, t), load_n(beta + i, t)), t);
    }
  }
}

void l2_normalize(const float* x, std::size_t ldx, int rows, int n, float eps, float* y,
                  std::size_t ldy) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + zu(r) * ldx;
    float* yr = y + zu(r) * ldy;
    const float norm = __builtin_sqrtf(sumsq_row(xr, n, 0.0f));
    const R inv = V::set1(1.0f / (norm > eps ? norm : eps));
    int i = 0;
    for (; i + W <= n; i += W)
      V::storeu(yr + i, V::mul(V::loadu(xr + i), inv));
    if (i < n) store_n(yr + i, V::mul(load_n(xr + i, n - i), inv), n - i);
  }
}

// Σ and Σ² in one pass with four independent chains each: the input check of a batch of patches
// (kernels.hpp) streams megabytes through here, so one read and no add-latency chain matter.
void row_sums(const float* x, std::size_t ldx, int rows, int n, float* sums, float* sumsq) {
  for (int r = 0; r < rows; ++r) {
    const float* xr = x + zu(r) * ldx;
    R s[4] = {V::zero(), V::zero(), V::zero(), V::zero()};
    R q[4] = {V::zero(), V::zero(), V::zero(), V::zero()};
    int i = 0;
    for (; i + 4 * W <= n; i += 4 * W) {
#pragma GCC unroll 4
      for (int j = 0; j < 4; ++j) {
        const R v = V::loadu(xr + i + j * W);
        s[j] = V::add(s[j], v);
        q[j] = V::fma(v, v, q[j]);
      }
    }
    for (; i < n; i += W) {
      const R v = load_n(xr + i, n - i);  // lanes past n load 0
      s[0] = V::add(s[0], v);
      q[0] = V::fma(v, v, q[0]);
    }
    sums[r] = V::hsum(V::add(V::add(s[0], s[1]), V::add(s[2], s[3])));
    sumsq[r] = V::hsum(V::add(V::add(q[0], q[1]), V::add(q[2], q[3])));
  }
}

}  // namespace

const Kernels kTable{V::kIsa, gemm, conv3x3, activate, layernorm, l2_normalize, row_sums};

}  // namespace cahsor::models::CAHSOR_ISA_NS
