#pragma once
// The CAHSOR networks on the hand-written kernels (op order: models/FORMAT.md §3).
//
// Model::load() reads one weight file, checks its provenance keys and metadata (metadata.hpp),
// the exact tensor set and every shape, and repacks the weights once into the kernels' layouts
// (folding input normalisation into first layers, BatchNorm into per-channel affines, the 2×2
// skip convolutions into dense 256×256 maps, the heads' LayerNorm and command standardisation
// into their first layers). After that nothing allocates: every call works in a Workspace the
// caller made at start-up.
//
// Workspace API: `Workspace ws(model, max_batch)` sizes one arena for batches of up to
// max_batch rows (patches, speeds, IMU windows, head rows); a call with a larger batch throws
// std::length_error before touching anything. One Workspace per thread; a Model is immutable
// after load and may be shared by any number of threads.
#include <cstdint>
#include <string>

#include "cahsor/models/kernels.hpp"
#include "cahsor/models/metadata.hpp"
#include "cahsor/models/weights.hpp"

namespace cahsor::models {

inline constexpr int kPatchSide = 64;
inline constexpr int kPatchFloats = 3 * kPatchSide * kPatchSide;
inline constexpr int kImuWindow = 400;
inline constexpr int kPsdBins = 201;
inline constexpr float kImuRateHz = 200.0f;
inline constexpr int kHeadHidden1 = 256;
inline constexpr int kHeadHidden2 = 64;
// Command rows (FORMAT.md §3.6): the candidate (v, δ), then the last kCmdHistory commands sent,
// newest first, kCmdRaw values; the heads' features add (v − v₋₁, δ − δ₋₁).
inline constexpr int kCmdHistory = 3;
inline constexpr int kCmdRaw = 2 * (1 + kCmdHistory);
inline constexpr int kCmdFeatures = kCmdRaw + 2;

class Model;

class Workspace {
 public:
  Workspace(const Model& model, int max_batch);
  int capacity() const { return capacity_; }

 private:
  friend class Model;
  friend class QueryEngine;
  float* take(std::size_t n);
  void reset() { used_ = 0; }
  int capacity_;
  AlignedFloats arena_;
  std::size_t used_ = 0;
};

// Packed, folded parameters of one Linear layer: y = x·Wᵀ + b.
struct PackedLinear {
  int in = 0, out = 0;
  AlignedFloats w;  // pack_b layout, K = in, N = out
  AlignedFloats b;
};

class Model {
 public:
  // Throws WeightFileError naming the file and tensor on any problem.
  static Model load(const std::string& path, const Kernels& kernels = default_kernels());
  static Model from(const WeightFile& file, const Kernels& kernels = default_kernels());

  const Kernels& kernels() const { return *k_; }
  const std::string& provenance() const { return provenance_; }
  // Variant, head sets, training record, label and novelty statistics (FORMAT.md §1.5, §3.8-3.9).
  const ModelMetadata& metadata() const { return meta_; }
  const std::string& variant() const { return meta_.variant; }

  // patches [n][3][64][64] (CHW, RGB in [0,1]) → ψV [n][512]. trunk (optional) [n][256].
  void vision(const float* patches, int n, float* out, Workspace& ws, float* trunk = nullptr) const;
  // (vx, vy) [n][2] → ψS [n][512]
  void speed(const float* speed, int n, float* out, Workspace& ws) const;
  // Plain joint encoder on given ψV [n][512] and physical speeds [n][2] → ψVS [n][512].
  void vs_from_vision(const float* vision, const float* speed, int n, float* out,
                      Workspace& ws) const;
  // patches + speeds → ψVS (vision, speed encoder, fusion, L2).
  void vs(const float* patches, const float* speed, int n, float* out, Workspace& ws) const;
  // Periodogram (FORMAT.md §3.4 step 2) of n windows [n][400][3] → [n][201][3]: detrend in
  // float with a double mean, then the real DFT as one GEMM against a [400][402] cos/−sin matrix
  // (angles k·t mod 400 exact, trigonometry in double). Accuracy against scipy's float64
  // periodogram: max|c − g| ≤ 4e-7·max|g| on the golden windows (every backend); small bins carry
  // an absolute error of that order, not a relative one.
  void psd(const float* window, int n, float* out, Workspace& ws) const;
  // accel, gyro [n][400][3] → ψI [n][512]. psd_accel/psd_gyro (optional) [n][603].
  void inertia(const float* accel, const float* gyro, int n, float* out, Workspace& ws,
               float* psd_accel = nullptr, float* psd_gyro = nullptr) const;
  // Barlow Twins projector [n][512] → [n][1024].
  void projector(const float* x, int n, float* out, Workspace& ws) const;
  // Plain heads, as FORMAT.md §3.6 writes them: per head LayerNorm on ψ, the standardised command
  // features beside it, three MLPs. rep [n][R], cmd [n][kCmdRaw] raw command rows (candidate,
  // then the history) → out [n][3] physical (sliding, roll, bumpiness); out_z (optional)
  // normalised.
  void heads(HeadSet set, const float* rep, const float* cmd, int n, float* out, Workspace& ws,
             float* out_z = nullptr) const;

  // Parameters, for the factorised query path.
  struct Conv {
    int cin = 0, cout = 0;
    AlignedFloats w, scale, shift;
  };
  struct Head {
    AlignedFloats ln_w, ln_b;  // [R]
    PackedLinear fc1, fc2;     // fc1 as in the file: R + kCmdFeatures inputs
  };
  struct HeadBlock {
    int rep = 0;
    float cmd_mean[kCmdFeatures] = {}, cmd_inv_std[kCmdFeatures] = {};
    AlignedFloats label_mean, label_std;  // [3]
    Head head[kHeadCount];
    PackedLinear fc3;  // stacked last layers: block-diagonal 192 → 3 (the reference path)
    AlignedFloats fc3_w[kHeadCount];  // [64] each: head h's last layer (the query path's row dot)
    float fc3_b[kHeadCount] = {};
    // Factorised first layers of the three heads, stacked (768 columns), FORMAT.md §3.6:
    // h = (A·ψ − μ_ψ·U)/σ_ψ + W_raw·r + E', A = W_ψ·diag(γ), U = A·1, W_raw the command columns
    // with the standardisation and the differences folded in, E' = W_ψ·β + b − W_c·(m/s).
    AlignedFloats fa;     // pack_b, K = rep + kCmdRaw, N = 768: rows [A; W_raw] (K-major)
    AlignedFloats fu;     // [768] U
    AlignedFloats fe;     // [768] E'
    AlignedFloats fcand;  // [2][768] W_raw's candidate columns (v, δ)
    AlignedFloats fhist;  // [kCmdRaw − 2][768] W_raw's history columns (v₋₁, δ₋₁, …, δ₋₃)
  };
  const HeadBlock& head_block(HeadSet s) const { return heads_[static_cast<int>(s)]; }

 private:
  friend class Workspace;
  friend class QueryEngine;
  Model() = default;
  void load_heads(const WeightFile& f, HeadSet hs);
  void vision_trunk_one(const float* patch, float* trunk, Workspace& ws) const;
  // The real DFT of m detrended 400-sample rows as one product: spec [m][402] (cos, −sin).
  void dft_rows(const float* rows, int m, float* spec) const;
  // One-sided periodogram of n windows × 3 axes from their DFT rows: out [n][201][3].
  static void power_spectrum(const float* spec, int n, float* out);
  void vs_impl(const float* vision, const float* speed, int n, float* out, Workspace& ws) const;
  std::size_t workspace_floats(int max_batch) const;
  void linear(const PackedLinear& l, const float* x, std::size_t ldx, int n, float* y,
              std::size_t ldy, Act act, const float* residual = nullptr) const;

  const Kernels* k_ = nullptr;
  std::string provenance_;
  ModelMetadata meta_;
  Conv conv_[9];         // block1, skip1×2, block2, skip2×2, block3, skip3×2 (3×3 convs)
  PackedLinear block4_;  // im2col GEMM 800 → 64
  AlignedFloats block4_scale_, block4_shift_;
  PackedLinear skip4_[2];  // 2×2 convs as dense 256 → 256 maps (zero-padding taps dropped)
  AlignedFloats skip4_scale_[2], skip4_shift_[2];
  PackedLinear vis_fc_;
  PackedLinear speed_fc1_, speed_fc2_;  // input normalisation folded into fc1
  PackedLinear vs_fc2_;
  // VS fc1, factorised: patch half with folded biases, speed half through the speed encoder's fc2.
  PackedLinear vs_wx_;    // 512 → 512, bias b₁ + W_v·b_S2
  PackedLinear vs_wvw2_;  // 128 → 512, W_v·W_S2, no bias
  float accel_mean_[3] = {}, accel_std_[3] = {}, gyro_mean_[3] = {}, gyro_std_[3] = {};
  AlignedFloats dft_;  // pack_b, K = 400, N = 402 (cos bins 0..200, −sin bins 0..200)
  PackedLinear imu_fc1_[2], imu_fc2_[2], imu_fuse1_, imu_fuse2_;
  PackedLinear proj_fc1_, proj_fc2_;
  float prelu_ = 0.0f;
  HeadBlock heads_[3];
};

}  // namespace cahsor::models
