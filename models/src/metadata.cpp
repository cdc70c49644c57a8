#include "cahsor/models/metadata.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "size_cast.hpp"

namespace cahsor::models {

namespace {

using Type = JsonValue::Type;

[[noreturn]] void fail(const WeightFile& f, const std::string& what) {
  throw WeightFileError(f.path() + ": " + what);
}

// ---- provenance keys (FORMAT.md §1.5) ------------------------------------------------------

std::string at_byte(const WeightFile& f, const JsonValue& v) {
  return " (byte " + std::to_string(f.provenance_offset() + v.offset()) + ")";
}

const JsonValue& key(const WeightFile& f, const JsonValue& obj, const std::string& path,
                     const std::string& name, Type type) {
  const JsonValue* v = obj.find(name);
  if (v == nullptr) fail(f, "provenance key '" + path + "' missing");
  if (!v->is(type)) {
    fail(f, "provenance key '" + path + "'" + at_byte(f, *v) + " is a " +
                JsonValue::type_name(v->type()) + ", must be a " + JsonValue::type_name(type));
  }
  return *v;
}

bool variant_ok(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const bool alnum = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (!alnum && (i == 0 || (c != '.' && c != '_' && c != '-'))) return false;
  }
  return true;
}

std::string text_of(const WeightFile& f, const JsonValue& v) {
  return f.provenance().substr(v.offset(), v.end() - v.offset());
}

// ---- metadata tensors (FORMAT.md §3.8-3.9) -------------------------------------------------

const TensorView& tensor(const WeightFile& f, const std::string& name) {
  const TensorView* t = f.find(name);
  if (t == nullptr) fail(f, "tensor '" + name + "' missing");
  for (std::size_t i = 0; i < t->count; ++i) {
    if (!std::isfinite(t->data[i])) fail(f, t->where(i) + " is not finite");
  }
  return *t;
}

const TensorView& tensor(const WeightFile& f, const std::string& name,
                         std::initializer_list<std::uint32_t> shape) {
  tensor(f, name);
  return f.get(name, shape);
}

void check_positive(const WeightFile& f, const TensorView& t) {
  for (std::size_t i = 0; i < t.count; ++i) {
    if (!(t.data[i] > 0.0f)) fail(f, t.where(i) + " must be > 0");
  }
}

// A variance the score divides by: at least kMinVariance, so an in-range input cannot overflow.
constexpr float kMinVariance = 1e-12f;
void check_variance(const WeightFile& f, const TensorView& t) {
  for (std::size_t i = 0; i < t.count; ++i) {
    if (!(t.data[i] >= kMinVariance)) {
      fail(f, t.where(i) + " = " + std::to_string(t.data[i]) + " must be >= 1e-12 (a variance)");
    }
  }
}

// Non-negative and non-decreasing along each row of n values.
void check_quantiles(const WeightFile& f, const TensorView& t, std::size_t n) {
  for (std::size_t i = 0; i < t.count; ++i) {
    if (!(t.data[i] >= 0.0f)) fail(f, t.where(i) + " is negative (a quantile of a magnitude)");
    if (i % n != 0 && t.data[i] < t.data[i - 1]) {
      fail(f, t.where(i) + " is smaller than the quantile before it");
    }
  }
}

std::optional<float> at_level(const std::vector<float>& levels, const std::vector<float>& values,
                              double level) {
  for (std::size_t i = 0; i < levels.size(); ++i) {
    if (std::abs(static_cast<double>(levels[i]) - level) <= 1e-6) return values[i];
  }
  return std::nullopt;
}

}  // namespace

NoveltyModel NoveltyModel::from(const WeightFile& f, HeadSet kind, std::size_t nq) {
  NoveltyModel nm;
  const std::string p = std::string("novelty_") + head_set_name(kind) + ".";
  const int r = head_rep_size(kind);
  const auto ur = static_cast<std::uint32_t>(r);
  const TensorView& mean = tensor(f, p + "mean", {ur});
  const TensorView& comp = tensor(f, p + "components");
  if (comp.ndim != 2 || comp.shape[1] != ur || comp.shape[0] < 1 || comp.shape[0] > ur) {
    fail(f, "tensor '" + comp.name + "' has shape " + comp.shape_string() + ", expected [k," +
                std::to_string(r) + "] with 1 <= k <= " + std::to_string(r));
  }
  const int k = static_cast<int>(comp.shape[0]);
  const auto uk = static_cast<std::uint32_t>(k);
  const TensorView& var = tensor(f, p + "variances", {uk});
  const TensorView& res = tensor(f, p + "residual_variances", {ur});
  const TensorView& q = tensor(f, p + "quantiles", {static_cast<std::uint32_t>(nq)});
  const TensorView& thr = tensor(f, p + "default_threshold", {1});
  check_variance(f, var);
  check_variance(f, res);
  check_quantiles(f, q, nq);
  check_positive(f, thr);
  // Orthonormal rows: otherwise the score is no Mahalanobis distance (e.g. a transposed export).
  for (int a = 0; a < k; ++a) {
    for (int b = a; b < k; ++b) {
      double dot = 0.0;
      for (int i = 0; i < r; ++i) {
        dot += static_cast<double>(comp.data[zu(a) * zu(r) + zu(i)]) *
               static_cast<double>(comp.data[zu(b) * zu(r) + zu(i)]);
      }
      if (std::abs(dot - (a == b ? 1.0 : 0.0)) > 1e-3) {
        fail(f, "tensor '" + comp.name + "' rows " + std::to_string(a) + " and " +
                    std::to_string(b) + " (byte " +
                    std::to_string(comp.offset + 4 * zu(a) * zu(r)) +
                    ") are not orthonormal: dot product " + std::to_string(dot));
      }
    }
  }
  nm.rep_ = r;
  nm.rank_ = k;
  nm.mean_ = AlignedFloats(zu(r));
  std::memcpy(nm.mean_.data(), mean.data, zu(r) * sizeof(float));
  std::vector<float> scaled(zu(k) * zu(r)), back(zu(k) * zu(r));
  for (int j = 0; j < k; ++j) {
    const double s = std::sqrt(static_cast<double>(var.data[j]));
    for (int i = 0; i < r; ++i) {
      const double c = static_cast<double>(comp.data[zu(j) * zu(r) + zu(i)]);
      scaled[zu(j) * zu(r) + zu(i)] = static_cast<float>(c / s);
      back[zu(j) * zu(r) + zu(i)] = static_cast<float>(c * s);
    }
  }
  nm.scaled_t_ = AlignedFloats(packed_b_size(r, k));
  pack_b(scaled.data(), zu(r), true, r, k, nm.scaled_t_.data());
  nm.back_ = AlignedFloats(packed_b_size(k, r));
  pack_b(back.data(), zu(r), false, k, r, nm.back_.data());
  nm.inv_sd_ = AlignedFloats(zu(r));
  for (int i = 0; i < r; ++i)
    nm.inv_sd_[zu(i)] = static_cast<float>(1.0 / std::sqrt(static_cast<double>(res.data[i])));
  nm.quantiles_.assign(q.data, q.data + nq);
  nm.default_threshold_ = thr.data[0];
  return nm;
}

const char* head_set_name(HeadSet h) {
  switch (h) {
    case HeadSet::kVs:
      return "vs";
    case HeadSet::kI:
      return "i";
    case HeadSet::kVsi:
      return "vsi";
  }
  return "?";
}

float NoveltyModel::distance(const Kernels& k, const float* rep) const {
  // d = ψ − mean; p' = d·(C/√λ)ᵀ; e' = (d − p'·(√λ C)) / √ρ; score² = Σp'² + Σe'².
  constexpr int kMax = 2 * kRep;
  alignas(64) float d[kMax + 16], p[kMax + 16], neg[kMax + 16], e[kMax + 16];
  for (int i = 0; i < rep_; ++i)
    d[i] = rep[i] - mean_[zu(i)];
  GemmArgs g;
  g.m = 1;
  g.n = rank_;
  g.k = rep_;
  g.a = d;
  g.lda = zu(rep_);
  g.b = scaled_t_.data();
  g.c = p;
  g.ldc = zu(rank_);
  k.gemm(g);
  float sp = 0.0f, sq = 0.0f;
  k.row_sums(p, zu(rank_), 1, rank_, &sq, &sp);
  for (int j = 0; j < rank_; ++j)
    neg[j] = -p[j];
  GemmArgs h;
  h.m = 1;
  h.n = rep_;
  h.k = rank_;
  h.a = neg;
  h.lda = zu(rank_);
  h.b = back_.data();
  h.c = e;
  h.ldc = zu(rep_);
  h.ep.add = d;
  h.ep.ld_add = zu(rep_);
  h.ep.post_scale = inv_sd_.data();
  k.gemm(h);
  float se = 0.0f;
  k.row_sums(e, zu(rep_), 1, rep_, &sq, &se);
  const auto score =
      static_cast<float>(std::sqrt(static_cast<double>(sp) + static_cast<double>(se)));
  // Only an overflow makes it non-finite (an input far beyond float range of the training data):
  // the true score is then larger than any float.
  return std::isfinite(score) ? score : std::numeric_limits<float>::infinity();
}

bool ModelMetadata::has_head_set(HeadSet h) const {
  return std::find(head_sets.begin(), head_sets.end(), h) != head_sets.end();
}

std::optional<float> ModelMetadata::label_quantile(int head, double level) const {
  if (head < 0 || head >= kHeadCount) return std::nullopt;
  return at_level(quantile_levels, label_quantiles[zu(head)], level);
}

std::optional<float> ModelMetadata::novelty_quantile(HeadSet kind, double level) const {
  return at_level(quantile_levels, novelty_model(kind).quantiles(), level);
}

void ModelMetadata::read_provenance(const WeightFile& f, ModelMetadata& m) {
  const JsonValue& root = f.provenance_json();
  const JsonValue& version = key(f, root, "format_version", "format_version", Type::kNumber);
  if (version.number() != kFormatVersion) {
    fail(f, "provenance key 'format_version'" + at_byte(f, version) + " is not " +
                std::to_string(kFormatVersion));
  }
  const JsonValue& variant = key(f, root, "variant", "variant", Type::kString);
  if (!variant_ok(variant.string())) {
    fail(f, "provenance key 'variant'" + at_byte(f, variant) + " '" + variant.string() +
                "' is not 1..64 characters of [a-z0-9._-] starting with [a-z0-9]");
  }
  m.variant = variant.string();
  const JsonValue& sets = key(f, root, "head_sets", "head_sets", Type::kArray);
  if (sets.items().empty()) fail(f, "provenance key 'head_sets'" + at_byte(f, sets) + " is empty");
  m.head_sets.clear();
  for (const JsonValue& s : sets.items()) {
    bool known = false;
    for (HeadSet h : kHeadSets) {
      if (s.is(Type::kString) && s.string() == head_set_name(h)) {
        if (m.has_head_set(h)) {
          fail(f,
               "provenance key 'head_sets'" + at_byte(f, s) + " lists '" + s.string() + "' twice");
        }
        m.head_sets.push_back(h);
        known = true;
      }
    }
    if (!known) {
      fail(f, "provenance key 'head_sets'" + at_byte(f, s) +
                  " has an entry that is not \"vs\", \"i\" or \"vsi\"");
    }
  }
  const JsonValue& period = key(f, root, "command_period_s", "command_period_s", Type::kNumber);
  if (!(period.number() > 0.0 && period.number() < 10.0)) {
    fail(f, "provenance key 'command_period_s'" + at_byte(f, period) + " = " +
                std::to_string(period.number()) + " is outside (0, 10) s");
  }
  m.command_period_s = period.number();
  const JsonValue& tr = key(f, root, "training", "training", Type::kObject);
  m.training.git_commit = key(f, tr, "training.git_commit", "git_commit", Type::kString).string();
  m.training.data_manifest_sha256 =
      key(f, tr, "training.data_manifest_sha256", "data_manifest_sha256", Type::kString).string();
  m.training.seeds_json = text_of(f, key(f, tr, "training.seeds", "seeds", Type::kObject));
  m.training.metrics_json = text_of(f, key(f, tr, "training.metrics", "metrics", Type::kObject));
}

ModelMetadata ModelMetadata::from(const WeightFile& f) {
  if (f.kind() != "cahsor-weights") {
    fail(f, "provenance kind '" + f.kind() + "' is not a weight file (want cahsor-weights)");
  }
  ModelMetadata m;
  read_provenance(f, m);

  const TensorView& levels = tensor(f, "stats.quantile_levels");
  if (levels.ndim != 1) {
    fail(f, "tensor 'stats.quantile_levels' has shape " + levels.shape_string() + ", expected [Q]");
  }
  const std::size_t nq = levels.count;
  for (std::size_t i = 0; i < nq; ++i) {
    const float v = levels.data[i];
    if (!(v > 0.0f && v < 1.0f) || (i > 0 && !(v > levels.data[i - 1]))) {
      fail(f, levels.where(i) + " = " + std::to_string(v) +
                  ": levels must be strictly increasing in (0, 1)");
    }
  }
  m.quantile_levels.assign(levels.data, levels.data + nq);
  const auto uq = static_cast<std::uint32_t>(nq);
  const TensorView& lq = tensor(f, "labels.quantiles", {3, uq});
  check_quantiles(f, lq, nq);
  for (int h = 0; h < kHeadCount; ++h)
    m.label_quantiles[zu(h)].assign(lq.data + zu(h) * nq, lq.data + zu(h + 1) * nq);
  const TensorView& thr = tensor(f, "labels.default_thresholds", {3});
  check_positive(f, thr);
  for (int h = 0; h < kHeadCount; ++h)
    m.label_default_thresholds[zu(h)] = thr.data[h];
  for (HeadSet kind : kHeadSets)
    m.novelty[zu(index_of(kind))] = NoveltyModel::from(f, kind, nq);
  return m;
}

std::vector<std::string> metadata_tensor_names() {
  std::vector<std::string> n = {"stats.quantile_levels", "labels.quantiles",
                                "labels.default_thresholds"};
  for (HeadSet kind : kHeadSets) {
    for (const char* field : {"mean", "components", "variances", "residual_variances", "quantiles",
                              "default_threshold"}) {
      n.push_back(std::string("novelty_") + head_set_name(kind) + "." + field);
    }
  }
  return n;
}

}  // namespace cahsor::models
