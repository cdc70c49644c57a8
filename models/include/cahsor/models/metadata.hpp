#pragma once
// What a weight file says about itself besides its networks (models/FORMAT.md §1.5, §3.8-3.9):
// which variant it holds and how it was trained, the spacing of the command history, the label
// quantiles with the filter's default thresholds, and per representation kind the novelty model
// (a low-rank + diagonal Mahalanobis distance to the training representations).
//
// ModelMetadata::from() reads and checks all of it (provenance keys first, then the metadata
// tensors) and repacks the novelty matrices for the kernels; errors are WeightFileErrors naming the
// file, the key or tensor, and the byte offset. Immutable after that and safe to share.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cahsor/models/kernels.hpp"
#include "cahsor/models/weights.hpp"

namespace cahsor::models {

inline constexpr int kRep = 512;
inline constexpr int kHeadCount = 3;  // sliding, roll, bumpiness (output order)

// The representation a head set or a novelty model works on: ψVS, ψI, or [ψVS ‖ ψI].
enum class HeadSet { kVs, kI, kVsi };
inline constexpr HeadSet kHeadSets[3] = {HeadSet::kVs, HeadSet::kI, HeadSet::kVsi};
const char* head_set_name(HeadSet h);  // "vs", "i", "vsi" (as in tensor names and head_sets)
inline constexpr int head_rep_size(HeadSet h) {
  return h == HeadSet::kVsi ? 2 * kRep : kRep;
}
inline constexpr int index_of(HeadSet h) {
  return static_cast<int>(h);
}

// Novelty score of one representation kind (FORMAT.md §3.8).
class NoveltyModel {
 public:
  int rep() const { return rep_; }
  int rank() const { return rank_; }
  // Quantiles of the score at ModelMetadata::quantile_levels, and the unknown-terrain default.
  const std::vector<float>& quantiles() const { return quantiles_; }
  float default_threshold() const { return default_threshold_; }
  // sqrt(Σ_j p_j²/λ_j + Σ_i e_i²/ρ_i) for rep [rep()] (finite: the caller checks); +∞ when that
  // overflows float. Two matrix-vector products through `k` and 16 KB of stack; no allocation,
  // thread-safe.
  float distance(const Kernels& k, const float* rep) const;

  // Reads and checks the novelty_<kind>.* tensors (nq quantile levels); throws WeightFileError.
  static NoveltyModel from(const WeightFile& f, HeadSet kind, std::size_t nq);

 private:
  int rep_ = 0, rank_ = 0;
  AlignedFloats mean_;
  AlignedFloats scaled_t_;  // pack_b, K = rep, N = rank: (diag(1/√λ)·C)ᵀ, so p' = C·d/√λ
  AlignedFloats back_;      // pack_b, K = rank, N = rep: diag(√λ)·C, so C ᵀp = p'·back
  AlignedFloats inv_sd_;    // [rep] 1/√ρ_i
  std::vector<float> quantiles_;
  float default_threshold_ = 0.0f;
};

// training: the required keys of FORMAT.md §1.5; seeds and metrics as their JSON text.
struct TrainingRecord {
  std::string git_commit;
  std::string data_manifest_sha256;
  std::string seeds_json;
  std::string metrics_json;
};

struct ModelMetadata {
  std::string variant;  // e.g. "tron", "end-to-end-vsi"; "random" for test weights
  std::vector<HeadSet> head_sets;
  double command_period_s = 0.0;
  TrainingRecord training;
  std::vector<float> quantile_levels;                          // strictly increasing in (0, 1)
  std::array<std::vector<float>, kHeadCount> label_quantiles;  // of |label|, per head
  std::array<float, kHeadCount> label_default_thresholds{};
  std::array<NoveltyModel, 3> novelty;  // by index_of(HeadSet)

  bool is_random() const { return variant == "random"; }
  bool has_head_set(HeadSet h) const;
  // The quantile at exactly this level (within 1e-6), or nullopt when the file has no such level.
  std::optional<float> label_quantile(int head, double level) const;
  std::optional<float> novelty_quantile(HeadSet kind, double level) const;
  const NoveltyModel& novelty_model(HeadSet kind) const { return novelty[index_of(kind)]; }

  // Reads and checks a weight file's provenance keys and metadata tensors (not its networks).
  static ModelMetadata from(const WeightFile& f);
  // Just the provenance keys (FORMAT.md §1.5), as from() checks them first.
  static void read_provenance(const WeightFile& f, ModelMetadata& m);
};

// The metadata tensors of FORMAT.md §3.8-3.9, in file order, for the loader's exact-set check:
// names only (their shapes depend on Q and k and are checked by ModelMetadata::from).
std::vector<std::string> metadata_tensor_names();

}  // namespace cahsor::models
