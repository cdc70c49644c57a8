// Kernel-level PyTorch vectors (test/data/models/kernels.cahw, committed) on every backend.
// Pass rule as for the networks: max|c − g| ≤ 1e-4 · max|g|.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "cahsor/models/kernels.hpp"
#include "cahsor/models/weights.hpp"

using namespace cahsor::models;

namespace {

const WeightFile& file() {
  static const WeightFile f =
      WeightFile::load(std::string(CAHSOR_TEST_DATA) + "/models/kernels.cahw");
  return f;
}
const TensorView& t(const std::string& n) {
  const TensorView* p = file().find("golden." + n);
  if (p == nullptr) FAIL("missing golden." << n);
  return *p;
}
double err(const float* c, const TensorView& g) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < g.count; ++i) {
    num = std::max(num, std::abs(static_cast<double>(c[i]) - static_cast<double>(g.data[i])));
    den = std::max(den, std::abs(static_cast<double>(g.data[i])));
  }
  return std::isnan(num) ? 1e30 : num / std::max(den, 1e-30);
}

// NCHW batch → planar maps (kernels.hpp), one buffer per image.
std::vector<float> to_maps(const float* x, int c, int h, int w) {
  std::vector<float> m(static_cast<std::size_t>(c) * map_plane(h, w), 0.0f);
  for (int ch = 0; ch < c; ++ch) {
    for (int y = 0; y < h; ++y) {
      std::memcpy(&m[ch * map_plane(h, w) + map_at(w, y + 1, 0)],
                  x + (static_cast<std::size_t>(ch) * h + y) * w, sizeof(float) * w);
    }
  }
  return m;
}
void from_maps(const std::vector<float>& m, int c, int h, int w, float* x) {
  for (int ch = 0; ch < c; ++ch) {
    for (int y = 0; y < h; ++y) {
      std::memcpy(x + (static_cast<std::size_t>(ch) * h + y) * w,
                  &m[ch * map_plane(h, w) + map_at(w, y + 1, 0)], sizeof(float) * w);
    }
  }
}

}  // namespace

TEST_CASE("kernel vectors: activations", "[kernels][golden]") {
  for (Isa isa : supported_isas()) {
    const Kernels& k = kernels_for(isa);
    INFO(isa_name(isa));
    for (const char* c : {"mish", "leaky_relu", "prelu"}) {
      const auto& in = t(std::string(c) + ".in");
      std::vector<float> x(in.data, in.data + in.count);
      const Act act = c[0] == 'm' ? Act::kMish : c[0] == 'l' ? Act::kLeakyRelu : Act::kPrelu;
      const float* slope = c[0] == 'p' ? t("prelu.weight").data : nullptr;
      k.activate(x.data(), x.size(), act, 0.01f, slope, 1);
      INFO(c);
      REQUIRE(err(x.data(), t(std::string(c) + ".out")) <= 1e-4);
    }
  }
}

TEST_CASE("kernel vectors: conv3x3, conv→mish→BN, max and average pooling", "[kernels][golden]") {
  for (Isa isa : supported_isas()) {
    const Kernels& k = kernels_for(isa);
    INFO(isa_name(isa));
    for (const char* c : {"conv3x3", "cbm"}) {
      const std::string n = c;
      const auto& in = t(n + ".in");
      const auto& out = t(n + ".out");
      const int b = static_cast<int>(in.shape[0]), ci = static_cast<int>(in.shape[1]);
      const int h = static_cast<int>(in.shape[2]), w = static_cast<int>(in.shape[3]);
      const int co = static_cast<int>(out.shape[1]);
      std::vector<float> got(out.count);
      for (int i = 0; i < b; ++i) {
        auto m = to_maps(in.data + static_cast<std::size_t>(i) * ci * h * w, ci, h, w);
        std::vector<float> o(static_cast<std::size_t>(co) * map_plane(h, w));
        Conv3x3Args a;
        a.in = m.data();
        a.cin = ci;
        a.h = h;
        a.w = w;
        a.weight = t(n + ".weight").data;
        a.cout = co;
        a.act = n == "cbm" ? Act::kMish : Act::kNone;
        a.post_scale = n == "cbm" ? t("cbm.scale").data : nullptr;
        a.post_shift = n == "cbm" ? t("cbm.shift").data : nullptr;
        a.out = o.data();
        k.conv3x3(a);
        from_maps(o, co, h, w, got.data() + static_cast<std::size_t>(i) * co * h * w);
      }
      INFO(c);
      REQUIRE(err(got.data(), out) <= 1e-4);
    }
    // PyTorch's pooling vectors through the fused pooling of an identity convolution (centre tap
    // 1 from the same channel, every other weight 0, no activation): the convolution passes the
    // map through exactly, so what is compared is the pooling.
    for (const char* c : {"maxpool", "avgpool"}) {
      const std::string n = c;
      const auto& in = t(n + ".in");
      const int b = static_cast<int>(in.shape[0]), ch = static_cast<int>(in.shape[1]);
      const int h = static_cast<int>(in.shape[2]), w = static_cast<int>(in.shape[3]);
      std::vector<float> identity(static_cast<std::size_t>(ch) * ch * 9, 0.0f);
      for (int j = 0; j < ch; ++j)
        identity[(static_cast<std::size_t>(j) * ch + j) * 9 + 4] = 1.0f;
      std::vector<float> got(t(n + ".out").count);
      for (int i = 0; i < b; ++i) {
        auto m = to_maps(in.data + static_cast<std::size_t>(i) * ch * h * w, ch, h, w);
        std::vector<float> o(static_cast<std::size_t>(ch) * map_plane(h / 2, w / 2));
        Conv3x3Args a;
        a.in = m.data();
        a.cin = ch;
        a.h = h;
        a.w = w;
        a.weight = identity.data();
        a.cout = ch;
        a.act = Act::kNone;
        a.pool = n == "maxpool" ? Pool::kMax : Pool::kAvg;
        a.out = o.data();
        k.conv3x3(a);
        from_maps(o, ch, h / 2, w / 2,
                  got.data() + static_cast<std::size_t>(i) * ch * (h / 2) * (w / 2));
      }
      INFO(c);
      REQUIRE(err(got.data(), t(n + ".out")) <= 1e-4);
    }
  }
}

TEST_CASE("kernel vectors: linear, LayerNorm, L2 normalisation", "[kernels][golden]") {
  for (Isa isa : supported_isas()) {
    const Kernels& k = kernels_for(isa);
    INFO(isa_name(isa));
    {
      const auto& in = t("linear.in");
      const auto& w = t("linear.weight");
      const int m = static_cast<int>(in.shape[0]), kk = static_cast<int>(in.shape[1]);
      const int n = static_cast<int>(w.shape[0]);
      std::vector<float> packed(packed_b_size(kk, n)), out(static_cast<std::size_t>(m) * n);
      pack_b(w.data, kk, true, kk, n, packed.data());
      GemmArgs g;
      g.m = m;
      g.n = n;
      g.k = kk;
      g.a = in.data;
      g.lda = kk;
      g.b = packed.data();
      g.c = out.data();
      g.ldc = n;
      g.ep.bias = t("linear.bias").data;
      k.gemm(g);
      REQUIRE(err(out.data(), t("linear.out")) <= 1e-4);
    }
    {
      const auto& in = t("layer_norm.in");
      const int r = static_cast<int>(in.shape[0]), n = static_cast<int>(in.shape[1]);
      std::vector<float> out(in.count);
      k.layernorm(in.data, n, r, n, t("layer_norm.weight").data, t("layer_norm.bias").data, 1e-5f,
                  out.data(), n);
      REQUIRE(err(out.data(), t("layer_norm.out")) <= 1e-4);
    }
    {
      const auto& in = t("l2_normalize.in");
      const int r = static_cast<int>(in.shape[0]), n = static_cast<int>(in.shape[1]);
      std::vector<float> out(in.count, 7.0f);
      k.l2_normalize(in.data, n, r, n, 1e-12f, out.data(), n);
      REQUIRE(err(out.data(), t("l2_normalize.out")) <= 1e-4);
      for (int j = 0; j < n; ++j)
        REQUIRE(out[static_cast<std::size_t>(j)] == 0.0f);  // zero row
    }
  }
}
