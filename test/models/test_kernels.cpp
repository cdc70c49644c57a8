// Every vector backend against the scalar reference on random inputs, and the scalar reference
// against direct formulas.
#include <algorithm>
#include <cmath>
#include <vector>

#include "cahsor/models/kernels.hpp"
#include "test_util.hpp"

using namespace cahsor::models;
using cahsor::models::test::max_rel_err;
using cahsor::models::test::random_vec;
using cahsor::models::test::vector_isas;

namespace {

struct GemmCase {
  int m, n, k;
};

struct GemmData {
  std::vector<float> a, w, packed, bias, coef, vecs, add, row_scale, prelu, ps, pt, res;
  std::vector<std::int32_t> rows;
};

GemmData make_gemm(const GemmCase& c, std::mt19937& rng) {
  GemmData d;
  d.a = random_vec(static_cast<std::size_t>(c.m) * c.k, rng);
  d.w = random_vec(static_cast<std::size_t>(c.n) * c.k, rng);  // [n][k], a Linear weight
  d.packed.resize(packed_b_size(c.k, c.n));
  pack_b(d.w.data(), static_cast<std::size_t>(c.k), true, c.k, c.n, d.packed.data());
  d.bias = random_vec(static_cast<std::size_t>(c.n), rng);
  d.coef = random_vec(static_cast<std::size_t>(c.m) * 3, rng);
  d.vecs = random_vec(static_cast<std::size_t>(c.n) * 3, rng);
  d.add = random_vec(static_cast<std::size_t>(5) * c.n, rng);
  d.rows.resize(static_cast<std::size_t>(c.m));
  for (int i = 0; i < c.m; ++i)
    d.rows[static_cast<std::size_t>(i)] = (i * 7 + 3) % 5;
  d.row_scale = random_vec(static_cast<std::size_t>(c.m), rng, 0.5f, 2.0f);
  d.prelu = random_vec(static_cast<std::size_t>(c.n), rng, 0.0f, 0.5f);
  d.ps = random_vec(static_cast<std::size_t>(c.n), rng, 0.5f, 1.5f);
  d.pt = random_vec(static_cast<std::size_t>(c.n), rng);
  d.res = random_vec(static_cast<std::size_t>(c.m) * c.n, rng);
  return d;
}

GemmArgs gemm_args(const GemmCase& c, GemmData& d, int variant, float* out) {
  GemmArgs g;
  g.m = c.m;
  g.n = c.n;
  g.k = c.k;
  g.a = d.a.data();
  g.lda = static_cast<std::size_t>(c.k);
  g.b = d.packed.data();
  g.c = out;
  g.ldc = static_cast<std::size_t>(c.n);
  Epilogue& e = g.ep;
  switch (variant) {
    case 0:
      break;
    case 1:
      e.bias = d.bias.data();
      e.act = Act::kMish;
      e.post_scale = d.ps.data();
      e.post_shift = d.pt.data();
      e.residual = d.res.data();
      e.ld_residual = static_cast<std::size_t>(c.n);
      break;
    case 2:
      e.bias = d.bias.data();
      e.rank = 3;
      e.coef = d.coef.data();
      e.ld_coef = 3;
      e.vecs = d.vecs.data();
      e.ld_vecs = static_cast<std::size_t>(c.n);
      e.add = d.add.data();
      e.add_row = d.rows.data();
      e.ld_add = static_cast<std::size_t>(c.n);
      e.row_scale = d.row_scale.data();
      e.act = Act::kLeakyRelu;
      e.slope = 0.01f;
      break;
    case 3:
      e.bias = d.bias.data();
      e.act = Act::kPrelu;
      e.prelu = d.prelu.data();
      break;
    case 4:  // low-rank term, bias and LeakyReLU only: with k = 0 the rank_rows fast path
      e.bias = d.bias.data();
      e.rank = 3;
      e.coef = d.coef.data();
      e.ld_coef = 3;
      e.vecs = d.vecs.data();
      e.ld_vecs = static_cast<std::size_t>(c.n);
      e.act = Act::kLeakyRelu;
      e.slope = 0.01f;
      break;
    default:  // low-rank term alone (k = 0: rank_rows without bias or activation)
      e.rank = 2;
      e.coef = d.coef.data();
      e.ld_coef = 3;
      e.vecs = d.vecs.data();
      e.ld_vecs = static_cast<std::size_t>(c.n);
      break;
  }
  return g;
}

}  // namespace

TEST_CASE("mish: one-exp form equals x*tanh(softplus x)", "[kernels]") {
  for (float x = -30.0f; x <= 30.0f; x += 0.01f) {
    const float a = mish_accurate(x), f = mish_fast(x);
    REQUIRE(std::abs(a - f) <= 2e-6f * std::max(std::abs(a), 1e-3f));
  }
  REQUIRE(mish_fast(100.0f) == 100.0f);
  REQUIRE(mish_fast(-100.0f) == Approx(0.0f).margin(1e-30));
}

TEST_CASE("pack_b + scalar gemm equal the plain triple loop", "[kernels]") {
  std::mt19937 rng(1);
  const GemmCase c{7, 37, 19};
  GemmData d = make_gemm(c, rng);
  std::vector<float> out(static_cast<std::size_t>(c.m) * c.n);
  GemmArgs g = gemm_args(c, d, 0, out.data());
  kernels_for(Isa::kScalar).gemm(g);
  for (int i = 0; i < c.m; ++i) {
    for (int j = 0; j < c.n; ++j) {
      double ref = 0.0;
      for (int k = 0; k < c.k; ++k) {
        ref += static_cast<double>(d.a[static_cast<std::size_t>(i * c.k + k)]) *
               static_cast<double>(d.w[static_cast<std::size_t>(j * c.k + k)]);
      }
      REQUIRE(out[static_cast<std::size_t>(i * c.n + j)] == Approx(ref).margin(1e-5));
    }
  }
}

TEST_CASE("gemm: every backend matches scalar (shapes, tails, every epilogue)", "[kernels]") {
  std::mt19937 rng(2);
  const GemmCase cases[] = {{1, 1, 1},      {1, 512, 256}, {3, 17, 5},     {8, 32, 64},
                            {13, 50, 300},  {37, 768, 3},  {100, 64, 256}, {9, 20, 0},
                            {65, 259, 513}, {128, 768, 0}};
  for (Isa isa : vector_isas()) {
    const Kernels& kv = kernels_for(isa);
    for (const auto& c : cases) {
      GemmData d = make_gemm(c, rng);
      for (int variant = 0; variant < 6; ++variant) {
        std::vector<float> ref(static_cast<std::size_t>(c.m) * c.n, -7.0f), got = ref;
        GemmArgs gr = gemm_args(c, d, variant, ref.data());
        GemmArgs gv = gemm_args(c, d, variant, got.data());
        kernels_for(Isa::kScalar).gemm(gr);
        kv.gemm(gv);
        INFO(isa_name(isa) << " m=" << c.m << " n=" << c.n << " k=" << c.k << " variant "
                           << variant);
        // Summation order differs between backends: judge errors against the typical
        // magnitude of a K-term sum of unit-scale products.
        const double floor = std::max(1.0, std::sqrt(static_cast<double>(c.k)));
        REQUIRE(max_rel_err(got.data(), ref.data(), ref.size(), floor) < 2e-5);
      }
    }
  }
}

TEST_CASE("gemm: bias-and-LeakyReLU rows and the row dot match the stored rows on every backend",
          "[kernels]") {
  std::mt19937 rng(5);
  // N past one register tile and one N block (768), K past one K block (513), tails everywhere.
  const GemmCase cases[] = {{1, 1, 1},     {3, 17, 5},   {7, 64, 256},  {100, 64, 256},
                            {13, 50, 300}, {6, 768, 40}, {65, 259, 513}};
  for (Isa isa : supported_isas()) {
    const Kernels& kv = kernels_for(isa);
    for (const auto& c : cases) {
      GemmData d = make_gemm(c, rng);
      const auto w = random_vec(static_cast<std::size_t>(c.n), rng);
      for (int variant : {0, 1, 6}) {
        INFO(isa_name(isa) << " m=" << c.m << " n=" << c.n << " k=" << c.k << " variant "
                           << variant);
        // The rows as stored (scalar backend, no dot), and their dot with w in double.
        std::vector<float> rows(static_cast<std::size_t>(c.m) * c.n);
        GemmArgs gr = gemm_args(c, d, variant == 6 ? 0 : variant, rows.data());
        if (variant == 6) {
          gr.ep.bias = d.bias.data();
          gr.ep.act = Act::kLeakyRelu;
          gr.ep.slope = 0.01f;
        }
        kernels_for(Isa::kScalar).gemm(gr);
        std::vector<double> want(static_cast<std::size_t>(c.m), 0.0);
        double scale = 0.0;
        for (int i = 0; i < c.m; ++i) {
          for (int j = 0; j < c.n; ++j) {
            const double v = static_cast<double>(rows[static_cast<std::size_t>(i) * c.n + j]);
            want[static_cast<std::size_t>(i)] +=
                v * static_cast<double>(w[static_cast<std::size_t>(j)]);
            scale = std::max(scale, std::abs(v));
          }
        }
        // The same rows stored by this backend.
        std::vector<float> stored(rows.size(), -7.0f);
        GemmArgs gs = gr;
        gs.c = stored.data();
        kv.gemm(gs);
        const double floor = std::max(1.0, std::sqrt(static_cast<double>(c.k)));
        REQUIRE(max_rel_err(stored.data(), rows.data(), rows.size(), floor) < 2e-5);
        // And as a row dot, two apart in the output (the heads' stride), the gap untouched.
        std::vector<float> scratch(rows.size(), -7.0f),
            dots(static_cast<std::size_t>(c.m) * 2, 9.0f);
        GemmArgs gd = gr;
        gd.c = scratch.data();
        gd.ep.dot_w = w.data();
        gd.ep.dot_out = dots.data();
        gd.ep.ld_dot = 2;
        kv.gemm(gd);
        for (int i = 0; i < c.m; ++i) {
          const double tol =
              2e-5 * std::max(1.0, scale * std::sqrt(static_cast<double>(c.n)) * floor);
          REQUIRE(dots[static_cast<std::size_t>(i) * 2] ==
                  Approx(want[static_cast<std::size_t>(i)]).margin(tol));
          REQUIRE(dots[static_cast<std::size_t>(i) * 2 + 1] == 9.0f);
        }
      }
    }
  }
}

TEST_CASE("gemm: leading dimensions larger than the row", "[kernels]") {
  std::mt19937 rng(3);
  const int m = 10, n = 40, k = 30;
  auto a = random_vec(static_cast<std::size_t>(m) * 50, rng);
  auto w = random_vec(static_cast<std::size_t>(n) * k, rng);
  std::vector<float> packed(packed_b_size(k, n));
  pack_b(w.data(), k, true, k, n, packed.data());
  for (Isa isa : supported_isas()) {
    std::vector<float> c(static_cast<std::size_t>(m) * 64, 123.0f);
    GemmArgs g;
    g.m = m;
    g.n = n;
    g.k = k;
    g.a = a.data();
    g.lda = 50;
    g.b = packed.data();
    g.c = c.data();
    g.ldc = 64;
    kernels_for(isa).gemm(g);
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < 64; ++j) {
        const float v = c[static_cast<std::size_t>(i * 64 + j)];
        if (j >= n) {
          REQUIRE(v == 123.0f);  // columns past n untouched
          continue;
        }
        double ref = 0.0;
        for (int kk = 0; kk < k; ++kk) {
          ref += static_cast<double>(a[static_cast<std::size_t>(i * 50 + kk)]) *
                 static_cast<double>(w[static_cast<std::size_t>(j * k + kk)]);
        }
        REQUIRE(v == Approx(ref).margin(1e-4));
      }
    }
  }
}

namespace {
std::vector<float> random_map(int c, int h, int w, std::mt19937& rng) {
  std::vector<float> m(static_cast<std::size_t>(c) * map_plane(h, w), 0.0f);
  std::uniform_real_distribution<float> d(-1.0f, 1.0f);
  for (int ch = 0; ch < c; ++ch) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x)
        m[static_cast<std::size_t>(ch) * map_plane(h, w) + map_at(w, y + 1, x)] = d(rng);
    }
  }
  return m;
}

// Compares interiors and requires the padding rows of every plane to be exactly zero.
double compare_maps(const std::vector<float>& got, const std::vector<float>& ref, int c, int h,
                    int w) {
  const std::size_t plane = map_plane(h, w);
  double worst = 0.0;
  for (int ch = 0; ch < c; ++ch) {
    for (int r = 0; r < h + 2; ++r) {
      for (int q = 0; q < w; ++q) {
        const std::size_t i = static_cast<std::size_t>(ch) * plane + map_at(w, r, q);
        if (r == 0 || r == h + 1) {
          if (got[i] != 0.0f) return INFINITY;
          continue;
        }
        worst = std::max(worst, max_rel_err(&got[i], &ref[i], 1, 1.0));
      }
    }
  }
  return worst;
}
}  // namespace

TEST_CASE("conv3x3: scalar equals the textbook loop with zero padding", "[kernels]") {
  std::mt19937 rng(4);
  const int cin = 2, cout = 3, h = 5, w = 4;
  auto in = random_map(cin, h, w, rng);
  auto wt = random_vec(static_cast<std::size_t>(cout) * cin * 9, rng);
  std::vector<float> out(static_cast<std::size_t>(cout) * map_plane(h, w), 5.0f);
  Conv3x3Args a;
  a.in = in.data();
  a.cin = cin;
  a.h = h;
  a.w = w;
  a.weight = wt.data();
  a.cout = cout;
  a.act = Act::kNone;
  a.out = out.data();
  kernels_for(Isa::kScalar).conv3x3(a);
  const std::size_t plane = map_plane(h, w);
  auto at = [&](int ch, int y, int x) -> float {
    if (y < 0 || x < 0 || y >= h || x >= w) return 0.0f;
    return in[static_cast<std::size_t>(ch) * plane + map_at(w, y + 1, x)];
  };
  for (int co = 0; co < cout; ++co) {
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        double ref = 0.0;
        for (int ci = 0; ci < cin; ++ci) {
          for (int ky = 0; ky < 3; ++ky) {
            for (int kx = 0; kx < 3; ++kx) {
              ref += static_cast<double>(
                         wt[static_cast<std::size_t>(((co * cin + ci) * 3 + ky) * 3 + kx)]) *
                     static_cast<double>(at(ci, y + ky - 1, x + kx - 1));
            }
          }
        }
        REQUIRE(out[static_cast<std::size_t>(co) * plane + map_at(w, y + 1, x)] ==
                Approx(ref).margin(1e-5));
      }
    }
  }
}

TEST_CASE("conv3x3: every backend matches scalar (CNN shapes, residual, BN epilogue)",
          "[kernels]") {
  std::mt19937 rng(5);
  struct C {
    int cin, cout, h, w;
  };
  const C cases[] = {{3, 8, 64, 64}, {8, 8, 32, 32}, {8, 16, 32, 32}, {16, 32, 16, 16},
                     {32, 32, 8, 8}, {5, 6, 3, 7},   {64, 64, 2, 2}};
  for (Isa isa : vector_isas()) {
    for (const auto& c : cases) {
      auto in = random_map(c.cin, c.h, c.w, rng);
      auto res = random_map(c.cout, c.h, c.w, rng);
      auto wt = random_vec(static_cast<std::size_t>(c.cout) * c.cin * 9, rng, -0.3f, 0.3f);
      auto s = random_vec(static_cast<std::size_t>(c.cout), rng, 0.5f, 1.5f);
      auto t = random_vec(static_cast<std::size_t>(c.cout), rng);
      for (int with_res = 0; with_res < 2; ++with_res) {
        std::vector<float> ref(static_cast<std::size_t>(c.cout) * map_plane(c.h, c.w), 0.0f);
        std::vector<float> got(ref.size(), 9.0f);  // garbage everywhere, border included
        Conv3x3Args a;
        a.in = in.data();
        a.cin = c.cin;
        a.h = c.h;
        a.w = c.w;
        a.weight = wt.data();
        a.cout = c.cout;
        a.act = Act::kMish;
        a.post_scale = s.data();
        a.post_shift = t.data();
        a.residual = with_res != 0 ? res.data() : nullptr;
        a.out = ref.data();
        kernels_for(Isa::kScalar).conv3x3(a);
        a.out = got.data();
        kernels_for(isa).conv3x3(a);
        INFO(isa_name(isa) << " " << c.cin << "->" << c.cout << " " << c.h << "x" << c.w);
        REQUIRE(compare_maps(got, ref, c.cout, c.h, c.w) < 2e-5);
      }
    }
  }
}

TEST_CASE(
    "conv3x3 with fused pooling: scalar equals conv then the 2x2 pooling by definition, "
    "every backend matches scalar",
    "[kernels]") {
  std::mt19937 rng(15);
  struct C {
    int cin, cout, h, w;
    Pool pool;
    Act act;
  };
  // The network's three (64, 32 and 16 wide), widths that are no multiple of a vector (10, 14,
  // 40: partial and empty vectors past a row's end), a 2×2 map and a channel tail.
  const C cases[] = {
      {3, 8, 64, 64, Pool::kMax, Act::kMish},   {8, 16, 32, 32, Pool::kMax, Act::kMish},
      {16, 32, 16, 16, Pool::kAvg, Act::kMish}, {5, 6, 4, 10, Pool::kAvg, Act::kNone},
      {4, 3, 6, 14, Pool::kMax, Act::kMish},    {2, 9, 8, 40, Pool::kMax, Act::kNone},
      {64, 64, 2, 2, Pool::kAvg, Act::kMish}};
  for (const auto& c : cases) {
    auto in = random_map(c.cin, c.h, c.w, rng);
    auto res = random_map(c.cout, c.h, c.w, rng);
    auto wt = random_vec(static_cast<std::size_t>(c.cout) * c.cin * 9, rng, -0.3f, 0.3f);
    auto s = random_vec(static_cast<std::size_t>(c.cout), rng, 0.5f, 1.5f);
    auto t = random_vec(static_cast<std::size_t>(c.cout), rng);
    const int ho = c.h / 2, wo = c.w / 2;
    for (int with_res = 0; with_res < 2; ++with_res) {
      INFO(c.cin << "->" << c.cout << " " << c.h << "x" << c.w << " residual " << with_res);
      Conv3x3Args a;
      a.in = in.data();
      a.cin = c.cin;
      a.h = c.h;
      a.w = c.w;
      a.weight = wt.data();
      a.cout = c.cout;
      a.act = c.act;
      a.post_scale = s.data();
      a.post_shift = t.data();
      a.residual = with_res != 0 ? res.data() : nullptr;
      // Unfused: the full map, then the pooling by definition (max of the four, or their mean).
      std::vector<float> full(static_cast<std::size_t>(c.cout) * map_plane(c.h, c.w), 0.0f);
      a.out = full.data();
      kernels_for(Isa::kScalar).conv3x3(a);
      std::vector<float> unfused(static_cast<std::size_t>(c.cout) * map_plane(ho, wo), 0.0f);
      for (int ch = 0; ch < c.cout; ++ch) {
        const float* f = &full[static_cast<std::size_t>(ch) * map_plane(c.h, c.w)];
        for (int y = 0; y < ho; ++y) {
          for (int x = 0; x < wo; ++x) {
            const float* q = f + map_at(c.w, 2 * y + 1, 2 * x);
            const float v00 = q[0], v01 = q[1], v10 = q[c.w], v11 = q[c.w + 1];
            unfused[static_cast<std::size_t>(ch) * map_plane(ho, wo) + map_at(wo, y + 1, x)] =
                c.pool == Pool::kMax ? std::max({v00, v01, v10, v11})
                                     : ((v00 + v10) + (v01 + v11)) * 0.25f;
          }
        }
      }
      std::vector<float> ref(unfused.size(), 7.0f);  // garbage everywhere, padding rows included
      a.pool = c.pool;
      a.out = ref.data();
      kernels_for(Isa::kScalar).conv3x3(a);
      REQUIRE(compare_maps(ref, unfused, c.cout, ho, wo) == 0.0);
      for (Isa isa : vector_isas()) {
        INFO(isa_name(isa));
        std::vector<float> got(ref.size(), 9.0f);
        a.out = got.data();
        kernels_for(isa).conv3x3(a);
        REQUIRE(compare_maps(got, ref, c.cout, ho, wo) < 2e-5);
      }
    }
  }
}

TEST_CASE("activations, LayerNorm, L2 norm, row sums: every backend matches scalar", "[kernels]") {
  std::mt19937 rng(7);
  const Kernels& ks = kernels_for(Isa::kScalar);
  for (Isa isa : vector_isas()) {
    const Kernels& kv = kernels_for(isa);
    for (int n : {1, 5, 16, 37, 514, 1026}) {
      auto x = random_vec(static_cast<std::size_t>(n) * 3, rng, -25.0f, 25.0f);
      auto slopes = random_vec(static_cast<std::size_t>(n), rng, 0.0f, 0.3f);
      for (Act act : {Act::kNone, Act::kMish, Act::kLeakyRelu, Act::kPrelu}) {
        for (std::size_t pn : {std::size_t{1}, static_cast<std::size_t>(n)}) {
          auto r = x, g = x;
          ks.activate(r.data(), r.size(), act, 0.02f, slopes.data(), pn);
          kv.activate(g.data(), g.size(), act, 0.02f, slopes.data(), pn);
          INFO(isa_name(isa) << " n=" << n << " act " << static_cast<int>(act));
          REQUIRE(max_rel_err(g.data(), r.data(), r.size(), 1e-3) < 2e-6);
        }
      }
      auto gamma = random_vec(static_cast<std::size_t>(n), rng);
      auto beta = random_vec(static_cast<std::size_t>(n), rng);
      std::vector<float> r(x.size()), g(x.size());
      ks.layernorm(x.data(), n, 3, n, gamma.data(), beta.data(), 1e-5f, r.data(), n);
      kv.layernorm(x.data(), n, 3, n, gamma.data(), beta.data(), 1e-5f, g.data(), n);
      REQUIRE(max_rel_err(g.data(), r.data(), r.size(), 1.0) < 1e-5);
      ks.l2_normalize(x.data(), n, 3, n, 1e-12f, r.data(), n);
      kv.l2_normalize(x.data(), n, 3, n, 1e-12f, g.data(), n);
      REQUIRE(max_rel_err(g.data(), r.data(), r.size(), 1e-3) < 1e-5);
      float s1[3], q1[3], s2[3], q2[3];
      ks.row_sums(x.data(), n, 3, n, s1, q1);
      kv.row_sums(x.data(), n, 3, n, s2, q2);
      REQUIRE(max_rel_err(s2, s1, 3, 10.0 * std::sqrt(n)) < 1e-5);
      REQUIRE(max_rel_err(q2, q1, 3, 1.0) < 1e-5);
    }
  }
}

TEST_CASE("isa: names round-trip and the override is validated", "[kernels]") {
  for (Isa i : {Isa::kScalar, Isa::kAvx2, Isa::kAvx512, Isa::kNeon}) {
    REQUIRE(parse_isa(isa_name(i)) == i);
  }
  REQUIRE_FALSE(parse_isa("sse9"));
  REQUIRE(isa_supported(Isa::kScalar));
  REQUIRE(kernels_for(Isa::kScalar).isa == Isa::kScalar);
  for (Isa i : supported_isas())
    REQUIRE(kernels_for(i).isa == i);
}
