#include "cahsor/models/networks.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

namespace cahsor::models {

namespace {

using U = std::initializer_list<std::uint32_t>;
constexpr const char* kHeadNames[kHeadCount] = {"sliding", "roll", "bumpiness"};
constexpr const char* kConvNames[9] = {
    "vs.vision.block1.conv", "vs.vision.skip1.conv1", "vs.vision.skip1.conv2",
    "vs.vision.block2.conv", "vs.vision.skip2.conv1", "vs.vision.skip2.conv2",
    "vs.vision.block3.conv", "vs.vision.skip3.conv1", "vs.vision.skip3.conv2"};
constexpr const char* kBnNames[9] = {
    "vs.vision.block1.bn", "vs.vision.skip1.bn1", "vs.vision.skip1.bn2",
    "vs.vision.block2.bn", "vs.vision.skip2.bn1", "vs.vision.skip2.bn2",
    "vs.vision.block3.bn", "vs.vision.skip3.bn1", "vs.vision.skip3.bn2"};
constexpr int kConvIn[9] = {3, 8, 8, 8, 16, 16, 16, 32, 32};
constexpr int kConvOut[9] = {8, 8, 8, 16, 16, 16, 32, 32, 32};

std::size_t zu(int v) {
  return static_cast<std::size_t>(v);
}

AlignedFloats copy_of(const TensorView& t) {
  AlignedFloats a(t.count);
  std::memcpy(a.data(), t.data, t.count * sizeof(float));
  return a;
}

PackedLinear pack_linear(const WeightFile& f, const std::string& prefix, int in, int out) {
  const auto& w =
      f.get(prefix + ".weight", U{static_cast<std::uint32_t>(out), static_cast<std::uint32_t>(in)});
  const auto& b = f.get(prefix + ".bias", U{static_cast<std::uint32_t>(out)});
  PackedLinear l;
  l.in = in;
  l.out = out;
  l.w = AlignedFloats(packed_b_size(in, out));
  pack_b(w.data, zu(in), true, in, out, l.w.data());
  l.b = copy_of(b);
  return l;
}

PackedLinear pack_matrix(const std::vector<float>& w_out_in, const std::vector<float>& bias, int in,
                         int out) {
  PackedLinear l;
  l.in = in;
  l.out = out;
  l.w = AlignedFloats(packed_b_size(in, out));
  pack_b(w_out_in.data(), zu(in), true, in, out, l.w.data());
  l.b = AlignedFloats(zu(out));
  for (int i = 0; i < out; ++i)
    l.b[zu(i)] = bias.empty() ? 0.0f : bias[zu(i)];
  return l;
}

void check_positive(const WeightFile& f, const TensorView& t) {
  for (std::size_t i = 0; i < t.count; ++i) {
    if (!(t.data[i] > 0.0f) || !std::isfinite(t.data[i])) {
      throw WeightFileError(f.path() + ": tensor '" + t.name + "' element " + std::to_string(i) +
                            " must be a positive standard deviation");
    }
  }
}

// Every network tensor of format version 2 with its shape, in file order (FORMAT.md §3.1-3.6).
std::vector<std::pair<std::string, std::vector<std::uint32_t>>> expected_tensors() {
  std::vector<std::pair<std::string, std::vector<std::uint32_t>>> e;
  auto add = [&](std::string n, std::vector<std::uint32_t> s) {
    e.emplace_back(std::move(n), std::move(s));
  };
  auto lin = [&](const std::string& p, std::uint32_t in, std::uint32_t out) {
    add(p + ".weight", {out, in});
    add(p + ".bias", {out});
  };
  for (int i = 0; i < 9; ++i) {
    add(std::string(kConvNames[i]) + ".weight",
        {static_cast<std::uint32_t>(kConvOut[i]), static_cast<std::uint32_t>(kConvIn[i]), 3, 3});
    add(std::string(kBnNames[i]) + ".scale", {static_cast<std::uint32_t>(kConvOut[i])});
    add(std::string(kBnNames[i]) + ".shift", {static_cast<std::uint32_t>(kConvOut[i])});
  }
  add("vs.vision.block4.conv.weight", {64, 32, 5, 5});
  add("vs.vision.block4.bn.scale", {64});
  add("vs.vision.block4.bn.shift", {64});
  for (int j = 1; j <= 2; ++j) {
    add("vs.vision.skip4.conv" + std::to_string(j) + ".weight", {64, 64, 3, 3});
    add("vs.vision.skip4.bn" + std::to_string(j) + ".scale", {64});
    add("vs.vision.skip4.bn" + std::to_string(j) + ".shift", {64});
  }
  lin("vs.vision.fc", 256, 512);
  add("vs.speed.input_mean", {2});
  add("vs.speed.input_std", {2});
  lin("vs.speed.fc1", 2, 128);
  lin("vs.speed.fc2", 128, 512);
  lin("vs.fc1", 1024, 512);
  lin("vs.fc2", 512, 512);
  for (const char* s : {"accel", "gyro"}) {
    add(std::string("inertia.") + s + "_mean", {3});
    add(std::string("inertia.") + s + "_std", {3});
  }
  for (const char* s : {"accel", "gyro"}) {
    lin(std::string("inertia.") + s + ".fc1", 603, 128);
    lin(std::string("inertia.") + s + ".fc2", 128, 256);
  }
  lin("inertia.fc1", 512, 512);
  lin("inertia.fc2", 512, 512);
  lin("projector.fc1", 512, 1024);
  add("projector.prelu.weight", {1});
  lin("projector.fc2", 1024, 1024);
  for (HeadSet hs : kHeadSets) {
    const std::string p = std::string("heads_") + head_set_name(hs) + ".";
    const auto r = static_cast<std::uint32_t>(head_rep_size(hs));
    add(p + "cmd_mean", {kCmdFeatures});
    add(p + "cmd_std", {kCmdFeatures});
    add(p + "label_mean", {3});
    add(p + "label_std", {3});
    for (const char* h : kHeadNames) {
      add(p + h + ".ln.weight", {r});
      add(p + h + ".ln.bias", {r});
      lin(p + h + ".fc1", r + kCmdFeatures, 256);
      lin(p + h + ".fc2", 256, 64);
      lin(p + h + ".fc3", 64, 1);
    }
  }
  return e;
}

}  // namespace

Model Model::load(const std::string& path, const Kernels& kernels) {
  return from(WeightFile::load(path), kernels);
}

Model Model::from(const WeightFile& f, const Kernels& kernels) {
  // Provenance keys and metadata tensors first (they say what the file is), then the networks.
  ModelMetadata meta = ModelMetadata::from(f);
  const auto expected = expected_tensors();
  const auto meta_names = metadata_tensor_names();
  for (const auto& [name, shape] : expected) {
    const TensorView* t = f.find(name);
    if (t == nullptr) throw WeightFileError(f.path() + ": tensor '" + name + "' missing");
    bool ok = t->ndim == shape.size();
    for (std::size_t d = 0; ok && d < shape.size(); ++d)
      ok = t->shape[d] == shape[d];
    if (!ok) {
      std::string want = "[";
      for (std::size_t d = 0; d < shape.size(); ++d)
        want += (d ? "," : "") + std::to_string(shape[d]);
      throw WeightFileError(f.path() + ": tensor '" + name + "' has shape " + t->shape_string() +
                            ", expected " + want + "]");
    }
    for (std::size_t i = 0; i < t->count; ++i) {
      if (!std::isfinite(t->data[i])) {
        throw WeightFileError(f.path() + ": tensor '" + name + "' element " + std::to_string(i) +
                              " is not finite");
      }
    }
  }
  if (f.tensors().size() != expected.size() + meta_names.size()) {
    for (const auto& t : f.tensors()) {
      bool known = std::find(meta_names.begin(), meta_names.end(), t.name) != meta_names.end();
      for (const auto& e : expected)
        known = known || e.first == t.name;
      if (!known) throw WeightFileError(f.path() + ": unexpected tensor '" + t.name + "'");
    }
  }

  Model m;
  m.k_ = &kernels;
  m.provenance_ = f.provenance();
  m.meta_ = std::move(meta);

  for (int i = 0; i < 9; ++i) {
    Conv& c = m.conv_[i];
    c.cin = kConvIn[i];
    c.cout = kConvOut[i];
    c.w = copy_of(*f.find(std::string(kConvNames[i]) + ".weight"));
    c.scale = copy_of(*f.find(std::string(kBnNames[i]) + ".scale"));
    c.shift = copy_of(*f.find(std::string(kBnNames[i]) + ".shift"));
  }
  {
    const TensorView& w = *f.find("vs.vision.block4.conv.weight");
    m.block4_.in = 800;
    m.block4_.out = 64;
    m.block4_.w = AlignedFloats(packed_b_size(800, 64));
    pack_b(w.data, 800, true, 800, 64, m.block4_.w.data());
    m.block4_scale_ = copy_of(*f.find("vs.vision.block4.bn.scale"));
    m.block4_shift_ = copy_of(*f.find("vs.vision.block4.bn.shift"));
  }
  for (int j = 0; j < 2; ++j) {
    // A 3×3 pad-1 conv on a 2×2 map is a dense linear map of the flattened (c, y, x) vector:
    // out (co, y, x) takes in (ci, y', x') through tap (y'−y+1, x'−x+1). The five zero-padding
    // taps of each output never enter, so this is 4/9 of the dense conv's multiply-adds.
    const TensorView& w = *f.find("vs.vision.skip4.conv" + std::to_string(j + 1) + ".weight");
    std::vector<float> dense(256 * 256, 0.0f);
    for (int co = 0; co < 64; ++co) {
      for (int p = 0; p < 4; ++p) {
        for (int ci = 0; ci < 64; ++ci) {
          for (int q = 0; q < 4; ++q) {
            const int ky = q / 2 - p / 2 + 1, kx = q % 2 - p % 2 + 1;
            dense[zu(co * 4 + p) * 256 + zu(ci * 4 + q)] =
                w.data[((zu(co) * 64 + zu(ci)) * 3 + zu(ky)) * 3 + zu(kx)];
          }
        }
      }
    }
    m.skip4_[j] = pack_matrix(dense, {}, 256, 256);
    const TensorView& s = *f.find("vs.vision.skip4.bn" + std::to_string(j + 1) + ".scale");
    const TensorView& t = *f.find("vs.vision.skip4.bn" + std::to_string(j + 1) + ".shift");
    m.skip4_scale_[j] = AlignedFloats(256);
    m.skip4_shift_[j] = AlignedFloats(256);
    for (int i = 0; i < 256; ++i) {
      m.skip4_scale_[j][zu(i)] = s.data[i / 4];
      m.skip4_shift_[j][zu(i)] = t.data[i / 4];
    }
  }
  m.vis_fc_ = pack_linear(f, "vs.vision.fc", 256, 512);

  {
    // Speed input normalisation folded into fc1: W' = W·diag(1/std), b' = b − W'·mean.
    const TensorView& mean = f.get("vs.speed.input_mean", U{2});
    const TensorView& sd = f.get("vs.speed.input_std", U{2});
    check_positive(f, sd);
    const TensorView& w = *f.find("vs.speed.fc1.weight");
    const TensorView& b = *f.find("vs.speed.fc1.bias");
    std::vector<float> wf(128 * 2), bf(128);
    for (int o = 0; o < 128; ++o) {
      double acc = static_cast<double>(b.data[o]);
      for (int i = 0; i < 2; ++i) {
        const double wi = static_cast<double>(w.data[o * 2 + i]) / static_cast<double>(sd.data[i]);
        wf[zu(o * 2 + i)] = static_cast<float>(wi);
        acc -= wi * static_cast<double>(mean.data[i]);
      }
      bf[zu(o)] = static_cast<float>(acc);
    }
    m.speed_fc1_ = pack_matrix(wf, bf, 2, 128);
  }
  m.speed_fc2_ = pack_linear(f, "vs.speed.fc2", 128, 512);
  f.get("vs.fc1.weight", U{512, 1024});  // shapes checked here, used through the fold below
  f.get("vs.fc1.bias", U{512});
  m.vs_fc2_ = pack_linear(f, "vs.fc2", 512, 512);
  {
    const TensorView& w1 = *f.find("vs.fc1.weight");  // [512][1024]
    const TensorView& b1 = *f.find("vs.fc1.bias");
    const TensorView& ws2 = *f.find("vs.speed.fc2.weight");  // [512][128]
    const TensorView& bs2 = *f.find("vs.speed.fc2.bias");
    std::vector<float> wx(512 * 512), bx(512), wvw2(512 * 128);
    std::vector<double> row(128);
    for (int o = 0; o < 512; ++o) {
      const float* wr = w1.data + zu(o) * 1024;
      std::memcpy(wx.data() + zu(o) * 512, wr, 512 * sizeof(float));
      double bias = static_cast<double>(b1.data[o]);
      std::fill(row.begin(), row.end(), 0.0);
      for (int i = 0; i < 512; ++i) {
        const double wv = static_cast<double>(wr[512 + i]);
        bias += wv * static_cast<double>(bs2.data[i]);
        const float* s2 = ws2.data + zu(i) * 128;
        for (int j = 0; j < 128; ++j)
          row[zu(j)] += wv * static_cast<double>(s2[j]);
      }
      bx[zu(o)] = static_cast<float>(bias);
      for (int j = 0; j < 128; ++j)
        wvw2[zu(o) * 128 + zu(j)] = static_cast<float>(row[zu(j)]);
    }
    m.vs_wx_ = pack_matrix(wx, bx, 512, 512);
    m.vs_wvw2_ = pack_matrix(wvw2, {}, 128, 512);
  }

  for (int a = 0; a < 3; ++a) {
    m.accel_mean_[a] = f.find("inertia.accel_mean")->data[a];
    m.accel_std_[a] = f.find("inertia.accel_std")->data[a];
    m.gyro_mean_[a] = f.find("inertia.gyro_mean")->data[a];
    m.gyro_std_[a] = f.find("inertia.gyro_std")->data[a];
  }
  check_positive(f, *f.find("inertia.accel_std"));
  check_positive(f, *f.find("inertia.gyro_std"));
  {
    // Real DFT as a GEMM: columns k = cos(2πkt/N), columns 201 + k = −sin(2πkt/N); the angle
    // index k·t mod N is exact, the trigonometry in double.
    std::vector<float> dft(zu(kImuWindow) * 402);
    for (int t = 0; t < kImuWindow; ++t) {
      for (int kk = 0; kk < kPsdBins; ++kk) {
        const double ang = 2.0 * M_PI * static_cast<double>((kk * t) % kImuWindow) / kImuWindow;
        dft[zu(t) * 402 + zu(kk)] = static_cast<float>(std::cos(ang));
        dft[zu(t) * 402 + 201 + zu(kk)] = static_cast<float>(-std::sin(ang));
      }
    }
    m.dft_ = AlignedFloats(packed_b_size(kImuWindow, 402));
    pack_b(dft.data(), 402, false, kImuWindow, 402, m.dft_.data());
  }
  const char* sensors[2] = {"accel", "gyro"};
  for (int s = 0; s < 2; ++s) {
    m.imu_fc1_[s] = pack_linear(f, std::string("inertia.") + sensors[s] + ".fc1", 603, 128);
    m.imu_fc2_[s] = pack_linear(f, std::string("inertia.") + sensors[s] + ".fc2", 128, 256);
  }
  m.imu_fuse1_ = pack_linear(f, "inertia.fc1", 512, 512);
  m.imu_fuse2_ = pack_linear(f, "inertia.fc2", 512, 512);
  m.proj_fc1_ = pack_linear(f, "projector.fc1", 512, 1024);
  m.proj_fc2_ = pack_linear(f, "projector.fc2", 1024, 1024);
  m.prelu_ = f.find("projector.prelu.weight")->data[0];

  for (HeadSet hs : kHeadSets)
    m.load_heads(f, hs);
  return m;
}

void Model::load_heads(const WeightFile& f, HeadSet hs) {
  HeadBlock& hb = heads_[static_cast<int>(hs)];
  const std::string p = std::string("heads_") + head_set_name(hs) + ".";
  const int r = head_rep_size(hs);
  const int d = r + kCmdFeatures;
  constexpr int kH = kHeadCount * kHeadHidden1;
  hb.rep = r;
  const TensorView& cm = *f.find(p + "cmd_mean");
  const TensorView& cs = *f.find(p + "cmd_std");
  check_positive(f, cs);
  check_positive(f, *f.find(p + "label_std"));
  for (int i = 0; i < kCmdFeatures; ++i) {
    hb.cmd_mean[i] = cm.data[i];
    hb.cmd_inv_std[i] = 1.0f / cs.data[i];
  }
  hb.label_mean = copy_of(*f.find(p + "label_mean"));
  hb.label_std = copy_of(*f.find(p + "label_std"));
  // fa rows [A; W_raw] as B[K][N] with K = r + kCmdRaw, N = 768 (row-major, then packed).
  std::vector<float> fa(zu(r + kCmdRaw) * zu(kH)), fu(zu(kH)), fe(zu(kH)), fcand(2 * zu(kH)),
      fhist(zu(kCmdRaw - 2) * zu(kH));
  std::vector<float> fc3(3 * 192, 0.0f), fc3b(3);
  for (int h = 0; h < kHeadCount; ++h) {
    const std::string hp = p + kHeadNames[h];
    Head& head = hb.head[h];
    head.ln_w = copy_of(*f.find(hp + ".ln.weight"));
    head.ln_b = copy_of(*f.find(hp + ".ln.bias"));
    head.fc1 = pack_linear(f, hp + ".fc1", d, 256);
    head.fc2 = pack_linear(f, hp + ".fc2", 256, 64);
    const TensorView& w3 = *f.find(hp + ".fc3.weight");
    hb.fc3_w[h] = AlignedFloats(64);
    for (int i = 0; i < 64; ++i) {
      fc3[zu(h) * 192 + zu(h * 64 + i)] = w3.data[i];
      hb.fc3_w[h][zu(i)] = w3.data[i];
    }
    fc3b[zu(h)] = f.find(hp + ".fc3.bias")->data[0];
    hb.fc3_b[h] = fc3b[zu(h)];
    // The exact folds of FORMAT.md §3.6, in double.
    const TensorView& w1 = *f.find(hp + ".fc1.weight");
    const TensorView& b1 = *f.find(hp + ".fc1.bias");
    for (int o = 0; o < 256; ++o) {
      const std::size_t col = zu(h * 256 + o);
      const float* w = w1.data + zu(o) * zu(d);
      double u = 0.0, e = static_cast<double>(b1.data[o]);
      for (int i = 0; i < r; ++i) {
        const double a = static_cast<double>(w[i]) * static_cast<double>(head.ln_w[zu(i)]);
        u += a;
        e += static_cast<double>(w[i]) * static_cast<double>(head.ln_b[zu(i)]);
        fa[zu(i) * zu(kH) + col] = static_cast<float>(a);
      }
      // Standardisation: W_c' = W_c/s, E' −= W_c'·m; then f = D·r (f₈ = r₀ − r₂, f₉ = r₁ − r₃).
      double wc[kCmdFeatures];
      for (int j = 0; j < kCmdFeatures; ++j) {
        wc[j] = static_cast<double>(w[r + j]) / static_cast<double>(cs.data[j]);
        e -= wc[j] * static_cast<double>(cm.data[j]);
      }
      double wraw[kCmdRaw];
      for (int j = 0; j < kCmdRaw; ++j)
        wraw[j] = wc[j];
      wraw[0] += wc[kCmdRaw];
      wraw[2] -= wc[kCmdRaw];
      wraw[1] += wc[kCmdRaw + 1];
      wraw[3] -= wc[kCmdRaw + 1];
      for (int j = 0; j < kCmdRaw; ++j)
        fa[zu(r + j) * zu(kH) + col] = static_cast<float>(wraw[j]);
      fcand[col] = static_cast<float>(wraw[0]);
      fcand[zu(kH) + col] = static_cast<float>(wraw[1]);
      for (int j = 2; j < kCmdRaw; ++j)
        fhist[zu(j - 2) * zu(kH) + col] = static_cast<float>(wraw[j]);
      fu[col] = static_cast<float>(u);
      fe[col] = static_cast<float>(e);
    }
  }
  hb.fc3 = pack_matrix(fc3, fc3b, 192, 3);
  hb.fa = AlignedFloats(packed_b_size(r + kCmdRaw, kH));
  pack_b(fa.data(), zu(kH), false, r + kCmdRaw, kH, hb.fa.data());
  auto put = [](const std::vector<float>& v) {
    AlignedFloats a(v.size());
    std::memcpy(a.data(), v.data(), v.size() * sizeof(float));
    return a;
  };
  hb.fu = put(fu);
  hb.fe = put(fe);
  hb.fcand = put(fcand);
  hb.fhist = put(fhist);
}

// ------------------------------------------------------------------------------------------
// Workspace
// ------------------------------------------------------------------------------------------
namespace {
// The largest set of maps the trunk holds in one buffer (the 3×64×64 input; the pooling is fused,
// so no 8×64×64 map is ever stored).
constexpr std::size_t kMapBuf = std::max(
    {3 * map_plane(64, 64), 8 * map_plane(32, 32), 16 * map_plane(16, 16), 32 * map_plane(8, 8)});
}  // namespace

std::size_t Model::workspace_floats(int max_batch) const {
  const std::size_t n = zu(max_batch);
  const std::size_t vision = 3 * kMapBuf + 4 * 800 + 4 * 64 + n * 256 * 3 + 64;
  const std::size_t vs = n * (512 * 4 + 128) + 64;
  const std::size_t inertia = n * (6 * 400 + 6 * 402 + 603 + 128 + 512 * 3) + 64;
  const std::size_t heads = n * (kCmdFeatures + (2 * kRep + kCmdFeatures) + 768 + 192 + 3) + 64;
  const std::size_t proj = n * 1024 + 64;
  std::size_t m = vision;
  for (std::size_t v : {vs + vision, inertia, heads, proj})
    m = v > m ? v : m;
  return m + 4096;
}

Workspace::Workspace(const Model& model, int max_batch)
    : capacity_(max_batch), arena_(model.workspace_floats(max_batch)) {}

float* Workspace::take(std::size_t n) {
  const std::size_t sz = round_up(n, 16);
  if (used_ + sz > arena_.size()) throw std::length_error("models::Workspace: arena exhausted");
  float* p = arena_.data() + used_;
  used_ += sz;
  return p;
}

namespace {
// NaN or infinity in an input is refused before any arithmetic on it, naming the input and
// element; x holds rows first_row.. of the input.
void check_finite(const Kernels& k, const float* x, std::size_t rows, std::size_t cols,
                  const char* fn, const char* input, std::size_t first_row = 0) {
  // Fast path: Σx and Σx² are finite unless some element is NaN/∞ (or the sums overflow, in
  // which case the exact scan below decides).
  float s = 0.0f, q = 0.0f;
  k.row_sums(x, 0, 1, static_cast<int>(rows * cols), &s, &q);
  if (std::isfinite(s) && std::isfinite(q)) return;
  for (std::size_t i = 0; i < rows * cols; ++i) {
    if (!std::isfinite(x[i])) {
      throw std::invalid_argument(std::string("models::") + fn + ": " + input + " row " +
                                  std::to_string(first_row + i / cols) + " element " +
                                  std::to_string(i % cols) + " is not finite");
    }
  }
}

void check_batch(const Workspace& ws, int n, const char* what) {
  if (n < 0 || n > ws.capacity()) {
    throw std::length_error(std::string("models::") + what + ": batch " + std::to_string(n) +
                            " exceeds the workspace capacity " + std::to_string(ws.capacity()));
  }
}
}  // namespace

void Model::linear(const PackedLinear& l, const float* x, std::size_t ldx, int n, float* y,
                   std::size_t ldy, Act act, const float* residual) const {
  GemmArgs g;
  g.m = n;
  g.n = l.out;
  g.k = l.in;
  g.a = x;
  g.lda = ldx;
  g.b = l.w.data();
  g.c = y;
  g.ldc = ldy;
  g.ep.bias = l.b.data();
  g.ep.act = act;
  g.ep.residual = residual;
  g.ep.ld_residual = ldy;
  k_->gemm(g);
}

// ------------------------------------------------------------------------------------------
// Vision encoder
// ------------------------------------------------------------------------------------------
void Model::vision_trunk_one(const float* patch, float* trunk, Workspace& ws) const {
  float* x = ws.take(kMapBuf);
  float* y = ws.take(kMapBuf);
  float* z = ws.take(kMapBuf);
  float* col = ws.take(4 * 800);
  float* b4 = ws.take(4 * 64);
  const std::size_t p64 = map_plane(64, 64);
  for (int c = 0; c < 3; ++c) {
    float* plane = x + zu(c) * p64;
    // Rows are exactly 64 wide: the channel's image is one copy into rows 1..64.
    std::memcpy(plane + map_at(64, 1, 0), patch + zu(c) * 64 * 64, 64 * 64 * sizeof(float));
    std::memset(plane + map_at(64, 0, 0), 0, 64 * sizeof(float));
    std::memset(plane + map_at(64, 65, 0), 0, 64 * sizeof(float));
  }
  auto conv = [&](int i, const float* in, int h, float* out, const float* residual,
                  Pool pool = Pool::kNone) {
    Conv3x3Args a;
    a.in = in;
    a.cin = conv_[i].cin;
    a.h = h;
    a.w = h;
    a.weight = conv_[i].w.data();
    a.cout = conv_[i].cout;
    a.act = Act::kMish;
    a.post_scale = conv_[i].scale.data();
    a.post_shift = conv_[i].shift.data();
    a.residual = residual;
    a.pool = pool;
    a.out = out;
    k_->conv3x3(a);
  };
  // Each block's pooling is fused into its convolution (kernels.hpp).
  conv(0, x, 64, y, nullptr, Pool::kMax);  // 8×32×32
  conv(1, y, 32, z, nullptr);
  conv(2, z, 32, x, y);                    // skip1
  conv(3, x, 32, y, nullptr, Pool::kMax);  // 16×16×16
  conv(4, y, 16, z, nullptr);
  conv(5, z, 16, x, y);                    // skip2
  conv(6, x, 16, y, nullptr, Pool::kAvg);  // 32×8×8
  conv(7, y, 8, z, nullptr);
  conv(8, z, 8, x, y);  // skip3 → x
  // block4: 5×5 stride 3 pad 1 on 8×8 → 2×2, as im2col [4 pixels][32·25] × W. Output pixel
  // (oy, ox) reads input rows 3·oy − 1 .. 3·oy + 3, which are padded rows 3·oy .. 3·oy + 4 (row 0
  // is the zero row above), and columns 3·ox − 1 .. 3·ox + 3: column −1 is zero padding.
  const std::size_t p8 = map_plane(8, 8);
  for (int p = 0; p < 4; ++p) {
    const int oy = p / 2, ox = p % 2;
    float* crow = col + zu(p) * 800;
    for (int ci = 0; ci < 32; ++ci) {
      for (int ky = 0; ky < 5; ++ky) {
        const float* src = x + zu(ci) * p8 + map_at(8, oy * 3 + ky, 0);
        float* dst = crow + zu(ci * 25 + ky * 5);
        if (ox == 0) {
          dst[0] = 0.0f;
          std::memcpy(dst + 1, src, 4 * sizeof(float));
        } else {
          std::memcpy(dst, src + 2, 5 * sizeof(float));
        }
      }
    }
  }
  GemmArgs g;
  g.m = 4;
  g.n = 64;
  g.k = 800;
  g.a = col;
  g.lda = 800;
  g.b = block4_.w.data();
  g.c = b4;
  g.ldc = 64;
  g.ep.act = Act::kMish;
  g.ep.post_scale = block4_scale_.data();
  g.ep.post_shift = block4_shift_.data();
  k_->gemm(g);
  for (int p = 0; p < 4; ++p) {
    for (int c = 0; c < 64; ++c)
      trunk[c * 4 + p] = b4[p * 64 + c];
  }
}

void Model::vision(const float* patches, int n, float* out, Workspace& ws, float* trunk_out) const {
  check_batch(ws, n, "vision");
  ws.reset();
  float* t0 = ws.take(zu(n) * 256);
  float* t1 = ws.take(zu(n) * 256);
  float* t2 = ws.take(zu(n) * 256);
  const std::size_t mark = ws.used_;
  for (int i = 0; i < n; ++i) {
    // Each patch is checked just before its trunk reads it (so it is read from memory once);
    // nothing reaches `out` or `trunk_out` before every patch has passed.
    const float* patch = patches + zu(i) * kPatchFloats;
    check_finite(*k_, patch, 1, kPatchFloats, "vision", "patch", zu(i));
    ws.used_ = mark;
    vision_trunk_one(patch, t0 + zu(i) * 256, ws);
  }
  // skip4 as two dense 256 → 256 maps over the whole batch, residual after the second BN.
  for (int j = 0; j < 2; ++j) {
    GemmArgs g;
    g.m = n;
    g.n = 256;
    g.k = 256;
    g.a = j == 0 ? t0 : t1;
    g.lda = 256;
    g.b = skip4_[j].w.data();
    g.c = j == 0 ? t1 : t2;
    g.ldc = 256;
    g.ep.act = Act::kMish;
    g.ep.post_scale = skip4_scale_[j].data();
    g.ep.post_shift = skip4_shift_[j].data();
    if (j == 1) {
      g.ep.residual = t0;
      g.ep.ld_residual = 256;
    }
    k_->gemm(g);
  }
  if (trunk_out != nullptr) std::memcpy(trunk_out, t2, zu(n) * 256 * sizeof(float));
  linear(vis_fc_, t2, 256, n, out, 512, Act::kNone);
}

void Model::speed(const float* speed, int n, float* out, Workspace& ws) const {
  check_batch(ws, n, "speed");
  check_finite(*k_, speed, zu(n), 2, "speed", "speed");
  ws.reset();
  float* h = ws.take(zu(n) * 128);
  linear(speed_fc1_, speed, 2, n, h, 128, Act::kMish);
  linear(speed_fc2_, h, 128, n, out, 512, Act::kNone);
}

void Model::vs_from_vision(const float* vision, const float* speed_in, int n, float* out,
                           Workspace& ws) const {
  check_batch(ws, n, "vs");
  check_finite(*k_, vision, zu(n), kRep, "vs", "vision representation");
  check_finite(*k_, speed_in, zu(n), 2, "vs", "speed");
  ws.reset();
  vs_impl(vision, speed_in, n, out, ws);
}

void Model::vs_impl(const float* vision, const float* speed_in, int n, float* out,
                    Workspace& ws) const {
  // fc1 on [ψV ‖ ψS] with ψS = W_S2·h + b_S2 (no activation between) is exactly
  // W_x·ψV + (W_v·W_S2)·h + (b₁ + W_v·b_S2): 512 + 128 inputs instead of 1024 + the speed
  // encoder's 128 → 512 layer, the same fold the query path uses.
  float* px = ws.take(zu(n) * 512);
  float* h = ws.take(zu(n) * 512);
  float* y = ws.take(zu(n) * 512);
  float* sh = ws.take(zu(n) * 128);
  linear(speed_fc1_, speed_in, 2, n, sh, 128, Act::kMish);
  linear(vs_wx_, vision, 512, n, px, 512, Act::kNone);
  GemmArgs g;
  g.m = n;
  g.n = 512;
  g.k = 128;
  g.a = sh;
  g.lda = 128;
  g.b = vs_wvw2_.w.data();
  g.c = h;
  g.ldc = 512;
  g.ep.add = px;
  g.ep.ld_add = 512;
  g.ep.act = Act::kMish;
  k_->gemm(g);
  linear(vs_fc2_, h, 512, n, y, 512, Act::kNone);
  k_->l2_normalize(y, 512, n, 512, 1e-12f, out, 512);
}

void Model::vs(const float* patches, const float* speed_in, int n, float* out,
               Workspace& ws) const {
  check_batch(ws, n, "vs");
  check_finite(*k_, speed_in, zu(n), 2, "vs", "speed");
  // ψV goes into `out` first (same size), then the fusion overwrites it.
  vision(patches, n, out, ws);
  ws.reset();
  float* v = ws.take(zu(n) * 512);
  std::memcpy(v, out, zu(n) * 512 * sizeof(float));
  vs_impl(v, speed_in, n, out, ws);
}

// ------------------------------------------------------------------------------------------
// Inertia encoder
// ------------------------------------------------------------------------------------------
namespace {
// [n][400][3] → rows (window, axis) of 400 samples, normalised and detrended.
void prepare_windows(const float* w, int n, const float* mean, const float* sd, float* rows) {
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      float* r = rows + (zu(i) * 3 + zu(a)) * kImuWindow;
      double sum = 0.0;
      for (int t = 0; t < kImuWindow; ++t) {
        const float v = (w[(zu(i) * kImuWindow + zu(t)) * 3 + zu(a)] - mean[a]) / sd[a];
        r[t] = v;
        sum += static_cast<double>(v);
      }
      const auto mu = static_cast<float>(sum / kImuWindow);
      for (int t = 0; t < kImuWindow; ++t)
        r[t] -= mu;
    }
  }
}
}  // namespace

void Model::psd(const float* window, int n, float* out, Workspace& ws) const {
  check_batch(ws, n, "psd");
  check_finite(*k_, window, zu(n), 3 * kImuWindow, "psd", "window");
  ws.reset();
  float* rows = ws.take(zu(n) * 3 * kImuWindow);
  float* spec = ws.take(zu(n) * 3 * 402);
  const float zero[3] = {0.0f, 0.0f, 0.0f}, one[3] = {1.0f, 1.0f, 1.0f};
  prepare_windows(window, n, zero, one, rows);
  dft_rows(rows, 3 * n, spec);
  power_spectrum(spec, n, out);
}

void Model::dft_rows(const float* rows, int m, float* spec) const {
  GemmArgs g;
  g.m = m;
  g.n = 402;
  g.k = kImuWindow;
  g.a = rows;
  g.lda = kImuWindow;
  g.b = dft_.data();
  g.c = spec;
  g.ldc = 402;
  k_->gemm(g);
}

void Model::power_spectrum(const float* spec, int n, float* out) {
  const float scale = 1.0f / (kImuRateHz * kImuWindow);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const float* s = spec + (zu(i) * 3 + zu(a)) * 402;
      for (int kk = 0; kk < kPsdBins; ++kk) {
        const float re = s[kk], im = s[201 + kk];
        const float f = (kk == 0 || kk == kPsdBins - 1) ? scale : 2.0f * scale;
        out[(zu(i) * kPsdBins + zu(kk)) * 3 + zu(a)] = (re * re + im * im) * f;
      }
    }
  }
}

void Model::inertia(const float* accel, const float* gyro, int n, float* out, Workspace& ws,
                    float* psd_accel, float* psd_gyro) const {
  check_batch(ws, n, "inertia");
  check_finite(*k_, accel, zu(n), 3 * kImuWindow, "inertia", "accel window");
  check_finite(*k_, gyro, zu(n), 3 * kImuWindow, "inertia", "gyro window");
  ws.reset();
  // Both sensors' windows go through one DFT product: the 643 KB cos/sin matrix is streamed
  // once per call instead of once per sensor (at n = 1 the product is bound by that stream).
  float* rows = ws.take(zu(n) * 6 * kImuWindow);
  float* spec = ws.take(zu(n) * 6 * 402);
  float* feat = ws.take(zu(n) * 603);
  float* h = ws.take(zu(n) * 128);
  float* cat = ws.take(zu(n) * 512);
  float* f1 = ws.take(zu(n) * 512);
  float* f2 = ws.take(zu(n) * 512);
  prepare_windows(accel, n, accel_mean_, accel_std_, rows);
  prepare_windows(gyro, n, gyro_mean_, gyro_std_, rows + zu(n) * 3 * kImuWindow);
  dft_rows(rows, 6 * n, spec);
  for (int s = 0; s < 2; ++s) {
    power_spectrum(spec + zu(s) * zu(n) * 3 * 402, n, feat);  // [n][201][3] = [n][603]
    float* keep = s == 0 ? psd_accel : psd_gyro;
    if (keep != nullptr) std::memcpy(keep, feat, zu(n) * 603 * sizeof(float));
    linear(imu_fc1_[s], feat, 603, n, h, 128, Act::kMish);
    linear(imu_fc2_[s], h, 128, n, cat + zu(s) * 256, 512, Act::kNone);
  }
  linear(imu_fuse1_, cat, 512, n, f1, 512, Act::kMish);
  linear(imu_fuse2_, f1, 512, n, f2, 512, Act::kNone);
  k_->l2_normalize(f2, 512, n, 512, 1e-12f, out, 512);
}

void Model::projector(const float* x, int n, float* out, Workspace& ws) const {
  check_batch(ws, n, "projector");
  check_finite(*k_, x, zu(n), kRep, "projector", "input");
  ws.reset();
  float* h = ws.take(zu(n) * 1024);
  GemmArgs g;
  g.m = n;
  g.n = 1024;
  g.k = 512;
  g.a = x;
  g.lda = 512;
  g.b = proj_fc1_.w.data();
  g.c = h;
  g.ldc = 1024;
  g.ep.bias = proj_fc1_.b.data();
  // One shared PReLU slope (num_parameters = 1): LeakyReLU with that slope is the same function.
  g.ep.act = Act::kLeakyRelu;
  g.ep.slope = prelu_;
  k_->gemm(g);
  linear(proj_fc2_, h, 1024, n, out, 1024, Act::kNone);
}

// ------------------------------------------------------------------------------------------
// Heads, plain (FORMAT.md §3.6 as written): per head x = [LayerNorm(ψ) ‖ c] → fc1 → leaky → fc2 →
// leaky, then the stacked fc3. The query path's folds are tested against this.
// ------------------------------------------------------------------------------------------
void Model::heads(HeadSet set, const float* rep, const float* cmd, int n, float* out, Workspace& ws,
                  float* out_z) const {
  check_batch(ws, n, "heads");
  const HeadBlock& hb = heads_[static_cast<int>(set)];
  check_finite(*k_, rep, zu(n), zu(hb.rep), "heads", "representation");
  check_finite(*k_, cmd, zu(n), kCmdRaw, "heads", "command");
  ws.reset();
  const int r = hb.rep, d = r + kCmdFeatures;
  float* c = ws.take(zu(n) * kCmdFeatures);
  float* x = ws.take(zu(n) * zu(d));
  float* h1 = ws.take(zu(n) * 768);
  float* h2 = ws.take(zu(n) * 192);
  float* z = ws.take(zu(n) * 3);
  for (int i = 0; i < n; ++i) {
    const float* raw = cmd + zu(i) * kCmdRaw;
    float feat[kCmdFeatures];
    for (int j = 0; j < kCmdRaw; ++j)
      feat[j] = raw[j];
    feat[kCmdRaw] = raw[0] - raw[2];
    feat[kCmdRaw + 1] = raw[1] - raw[3];
    for (int j = 0; j < kCmdFeatures; ++j)
      c[zu(i) * kCmdFeatures + zu(j)] = (feat[j] - hb.cmd_mean[j]) * hb.cmd_inv_std[j];
  }
  for (int h = 0; h < kHeadCount; ++h) {
    const Head& hd = hb.head[h];
    k_->layernorm(rep, zu(r), n, r, hd.ln_w.data(), hd.ln_b.data(), 1e-5f, x, zu(d));
    for (int i = 0; i < n; ++i) {
      std::memcpy(x + zu(i) * zu(d) + zu(r), c + zu(i) * kCmdFeatures,
                  kCmdFeatures * sizeof(float));
    }
    GemmArgs g;
    g.m = n;
    g.n = 256;
    g.k = d;
    g.a = x;
    g.lda = zu(d);
    g.b = hd.fc1.w.data();
    g.c = h1 + h * 256;
    g.ldc = 768;
    g.ep.bias = hd.fc1.b.data();
    g.ep.act = Act::kLeakyRelu;
    g.ep.slope = 0.01f;
    k_->gemm(g);
    g.n = 64;
    g.k = 256;
    g.a = h1 + h * 256;
    g.lda = 768;
    g.b = hd.fc2.w.data();
    g.c = h2 + h * 64;
    g.ldc = 192;
    g.ep.bias = hd.fc2.b.data();
    k_->gemm(g);
  }
  GemmArgs g;
  g.m = n;
  g.n = 3;
  g.k = 192;
  g.a = h2;
  g.lda = 192;
  g.b = hb.fc3.w.data();
  g.c = z;
  g.ldc = 3;
  g.ep.bias = hb.fc3.b.data();
  k_->gemm(g);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < 3; ++j) {
      const float zz = z[zu(i) * 3 + zu(j)];
      if (out_z != nullptr) out_z[zu(i) * 3 + zu(j)] = zz;
      out[zu(i) * 3 + zu(j)] = zz * hb.label_std[zu(j)] + hb.label_mean[zu(j)];
    }
  }
}

}  // namespace cahsor::models
