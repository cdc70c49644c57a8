#include "cahsor/models/query.hpp"

#include <pthread.h>
#include <sched.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "size_cast.hpp"

namespace cahsor::models {

namespace {
constexpr int kH = kHeadCount * kHeadHidden1;   // 768 stacked first-layer units
constexpr int kH2 = kHeadCount * kHeadHidden2;  // 192
constexpr int kYld = kRep + kCmdRaw;            // a VS query's product row: [y ‖ ‖y‖σ·r]
constexpr double kLnEps = 1e-5;

bool finite(const CommandHistory& h) {
  for (const Command& c : h.last) {
    if (!std::isfinite(c.v) || !std::isfinite(c.steer)) return false;
  }
  return true;
}

// The raw command row's history part (FORMAT.md §3.6), scaled: dst[2j], dst[2j+1] = s·(v, δ)₋ⱼ₋₁.
void put_history(const CommandHistory& h, float s, float* dst) {
  for (int j = 0; j < kCmdHistory; ++j) {
    dst[2 * j] = s * h.last[j].v;
    dst[2 * j + 1] = s * h.last[j].steer;
  }
}
}  // namespace

const char* QueryStatus::what() const {
  switch (error) {
    case QueryError::kNone:
      return "ok";
    case QueryError::kBadPatchIndex:
      return "patch index outside the patch cache";
    case QueryError::kNonFiniteInput:
      return "non-finite input (NaN or infinity)";
    case QueryError::kBadCount:
      return "negative query count";
  }
  return "?";
}

PatchCache::PatchCache(int capacity) : capacity_(capacity), pre_(zu(capacity) * kRep) {}

void PatchCache::set_size(int n) {
  if (n < 0 || n > capacity_) {
    throw std::length_error("PatchCache: size " + std::to_string(n) + " exceeds capacity " +
                            std::to_string(capacity_));
  }
  size_ = n;
}

QueryWorkspace::QueryWorkspace(int chunk)
    : chunk_(chunk),
      h1_(zu(chunk) * 128),
      m_(zu(chunk) * kRep),
      y_(zu(chunk) * kYld),
      h_(zu(chunk) * kH),
      h2_(zu(chunk) * kH2),
      coef_(zu(chunk) * 4),
      scale_(zu(chunk) * 2),
      rows_(zu(chunk)) {}

FixedRep::FixedRep() : h0(kH), row(2 * kRep + kCmdRaw), h_rep(kH) {}

void QueryEngine::cache_from_vision(const float* vision, int n, int first,
                                    PatchCache& cache) const {
  if (first < 0 || first + n > cache.capacity()) {
    throw std::length_error("QueryEngine: patch rows [" + std::to_string(first) + ", " +
                            std::to_string(first + n) + ") outside the cache capacity " +
                            std::to_string(cache.capacity()));
  }
  GemmArgs g;
  g.m = n;
  g.n = kRep;
  g.k = kRep;
  g.a = vision;
  g.lda = kRep;
  g.b = m_->vs_wx_.w.data();
  g.c = cache.row(first);
  g.ldc = kRep;
  g.ep.bias = m_->vs_wx_.b.data();
  m_->kernels().gemm(g);
  if (first + n > cache.size()) cache.set_size(first + n);
}

void QueryEngine::encode_patches(const float* patches, int n, int first, PatchCache& cache,
                                 Workspace& ws) const {
  if (first < 0 || first + n > cache.capacity()) {
    throw std::length_error("QueryEngine: patch rows outside the cache capacity");
  }
  // ψV goes through the cache rows themselves (same size), then the projection overwrites
  // them; the GEMM reads A rows before writing C rows only within one tile, so use a copy.
  float* vis = cache.row(first);
  m_->vision(patches, n, vis, ws);
  ws.reset();
  float* tmp = ws.take(zu(n) * kRep);
  std::memcpy(tmp, vis, zu(n) * kRep * sizeof(float));
  cache_from_vision(tmp, n, first, cache);
}

QueryStatus QueryEngine::validate(const PatchCache& cache, const Query* q, int n) const {
  if (n < 0) return {QueryError::kBadCount, n};
  for (int i = 0; i < n; ++i) {
    if (q[i].patch < 0 || q[i].patch >= cache.size()) return {QueryError::kBadPatchIndex, i};
    if (!std::isfinite(q[i].v) || !std::isfinite(q[i].steer) || !std::isfinite(q[i].speed_vx) ||
        !std::isfinite(q[i].speed_vy) || !finite(q[i].history)) {
      return {QueryError::kNonFiniteInput, i};
    }
  }
  return {};
}

// Shared by both paths: h_ holds the stacked first-layer activations; layer 2 and the last layer
// per head, then the label de-normalisation.
void QueryEngine::heads_tail(const Model::HeadBlock& hb, int n, float* out,
                             QueryWorkspace& ws) const {
  const Kernels& k = m_->kernels();
  // Each head's 256 → 64 layer, and its 64 → 1 last layer as the row dot of that layer's
  // registers (the stacked 192 → 3 is block-diagonal: two thirds of its product are zeros).
  for (int h = 0; h < kHeadCount; ++h) {
    GemmArgs g;
    g.m = n;
    g.n = kHeadHidden2;
    g.k = kHeadHidden1;
    g.a = ws.h_.data() + h * kHeadHidden1;
    g.lda = kH;
    g.b = hb.head[h].fc2.w.data();
    g.c = ws.h2_.data() + h * kHeadHidden2;  // scratch
    g.ldc = kH2;
    g.ep.bias = hb.head[h].fc2.b.data();
    g.ep.act = Act::kLeakyRelu;
    g.ep.slope = 0.01f;
    g.ep.dot_w = hb.fc3_w[h].data();
    g.ep.dot_out = out + h;
    g.ep.ld_dot = kHeadCount;
    k.gemm(g);
  }
  for (int i = 0; i < n; ++i) {
    float* o = out + zu(i) * kHeadCount;
    for (int h = 0; h < kHeadCount; ++h)
      o[h] = (o[h] + hb.fc3_b[h]) * hb.label_std[zu(h)] + hb.label_mean[zu(h)];
  }
}

void QueryEngine::vs_chunk(const PatchCache& cache, const Query* q, int n, float* out,
                           QueryWorkspace& ws) const {
  const Kernels& k = m_->kernels();
  const Model::HeadBlock& hb = m_->head_block(HeadSet::kVs);
  float* speed = ws.coef_.data();  // [n][2] physical speeds (reused for the coefficients below)
  for (int i = 0; i < n; ++i) {
    speed[2 * i] = q[i].speed_vx;
    speed[2 * i + 1] = q[i].speed_vy;
    ws.rows_[zu(i)] = q[i].patch;
  }
  // Speed encoder layer 1 (normalisation folded), mish.
  m_->linear(m_->speed_fc1_, speed, 2, n, ws.h1_.data(), 128, Act::kMish);
  // VS fc1 = cached patch row + (W_v·W_S2)·h, mish.
  GemmArgs g;
  g.m = n;
  g.n = kRep;
  g.k = 128;
  g.a = ws.h1_.data();
  g.lda = 128;
  g.b = m_->vs_wvw2_.w.data();
  g.c = ws.m_.data();
  g.ldc = kRep;
  g.ep.add = cache.row(0);
  g.ep.add_row = ws.rows_.data();
  g.ep.ld_add = kRep;
  g.ep.act = Act::kMish;
  k.gemm(g);
  // VS fc2 → y (ψVS = y/‖y‖, folded below), rows kYld apart: the command columns follow.
  float* y = ws.y_.data();
  m_->linear(m_->vs_fc2_, ws.m_.data(), kRep, n, y, kYld, Act::kNone);
  float* sums = ws.scale_.data();
  float* sumsq = ws.scale_.data() + n;
  k.row_sums(y, kYld, n, kRep, sums, sumsq);
  // LayerNorm over ψ = y/n (n = ‖y‖): (ψ − μ)/σ = (y − nμ)/(nσ). The product row is
  // [y ‖ nσ·r], so after the row scale 1/(nσ) the command part is W_raw·r exactly.
  float* coef = ws.coef_.data();  // [n]: −nμ (the speeds are consumed)
  float* rscale = ws.h1_.data();  // [n]: 1/(nσ) (h1 is consumed)
  for (int i = 0; i < n; ++i) {
    const double nrm = std::max(std::sqrt(static_cast<double>(sumsq[i])), 1e-12);
    const double mu = static_cast<double>(sums[i]) / (nrm * kRep);
    const double ex2 = static_cast<double>(sumsq[i]) / (nrm * nrm * kRep);
    const double sigma = std::sqrt(std::max(ex2 - mu * mu, 0.0) + kLnEps);
    const auto s = static_cast<float>(nrm * sigma);
    float* c = y + zu(i) * kYld + kRep;
    c[0] = s * q[i].v;
    c[1] = s * q[i].steer;
    put_history(q[i].history, s, c + 2);
    coef[i] = static_cast<float>(-nrm * mu);
    rscale[i] = static_cast<float>(1.0 / (nrm * sigma));
  }
  GemmArgs h;
  h.m = n;
  h.n = kH;
  h.k = kYld;
  h.a = y;
  h.lda = kYld;
  h.b = hb.fa.data();
  h.c = ws.h_.data();
  h.ldc = kH;
  h.ep.rank = 1;
  h.ep.coef = coef;
  h.ep.ld_coef = 1;
  h.ep.vecs = hb.fu.data();
  h.ep.ld_vecs = kH;
  h.ep.row_scale = rscale;
  h.ep.bias = hb.fe.data();
  h.ep.act = Act::kLeakyRelu;
  h.ep.slope = 0.01f;
  k.gemm(h);
  heads_tail(hb, n, out, ws);
}

QueryStatus QueryEngine::query_vs(const PatchCache& cache, const Query* q, int n, float* out,
                                  QueryWorkspace& ws) const {
  const QueryStatus st = validate(cache, q, n);
  if (!st.ok()) return st;
  for (int i = 0; i < n; i += ws.chunk()) {
    const int c = std::min(ws.chunk(), n - i);
    vs_chunk(cache, q + i, c, out + zu(i) * 3, ws);
  }
  return {};
}

QueryStatus QueryEngine::prepare_fixed(HeadSet set, const float* rep, const CommandHistory& history,
                                       FixedRep& fixed) const {
  const Model::HeadBlock& hb = m_->head_block(set);
  const int r = hb.rep;
  for (int i = 0; i < r; ++i) {
    if (!std::isfinite(rep[i])) return {QueryError::kNonFiniteInput, i};
  }
  if (!finite(history)) return {QueryError::kNonFiniteInput, 0};
  fixed.set = set;
  float s = 0.0f, sq = 0.0f;
  m_->kernels().row_sums(rep, zu(r), 1, r, &s, &sq);
  const double mu = static_cast<double>(s) / r;
  const double sigma = std::sqrt(std::max(static_cast<double>(sq) / r - mu * mu, 0.0) + kLnEps);
  // h0 = (A·ψ − μU)/σ + W_raw·(0, 0, history) + E': the product row is [ψ ‖ σ·(0, 0, history)].
  float* row = fixed.row.data();
  std::memcpy(row, rep, zu(r) * sizeof(float));
  row[r] = 0.0f;
  row[r + 1] = 0.0f;
  put_history(history, static_cast<float>(sigma), row + r + 2);
  const float coef = static_cast<float>(-mu);
  const float rscale = static_cast<float>(1.0 / sigma);
  GemmArgs g;
  g.m = 1;
  g.n = kH;
  g.k = r + kCmdRaw;
  g.a = row;
  g.lda = zu(r + kCmdRaw);
  g.b = hb.fa.data();
  g.c = fixed.h0.data();
  g.ldc = kH;
  g.ep.rank = 1;
  g.ep.coef = &coef;
  g.ep.ld_coef = 1;
  g.ep.vecs = hb.fu.data();
  g.ep.ld_vecs = kH;
  g.ep.row_scale = &rscale;
  g.ep.bias = hb.fe.data();
  m_->kernels().gemm(g);
  return {};
}

QueryStatus QueryEngine::prepare_rep(HeadSet set, const float* rep, FixedRep& fixed) const {
  const QueryStatus st = prepare_fixed(set, rep, CommandHistory{}, fixed);
  if (st.ok()) std::memcpy(fixed.h_rep.data(), fixed.h0.data(), zu(kH) * sizeof(float));
  return st;
}

QueryStatus QueryEngine::set_history(const CommandHistory& history, FixedRep& fixed) const {
  if (!finite(history)) return {QueryError::kNonFiniteInput, 0};
  const Model::HeadBlock& hb = m_->head_block(fixed.set);
  float x[kCmdRaw - 2];
  put_history(history, 1.0f, x);
  float* h0 = fixed.h0.data();
  std::memcpy(h0, fixed.h_rep.data(), zu(kH) * sizeof(float));
  for (int j = 0; j < kCmdRaw - 2; ++j) {
    const float* w = hb.fhist.data() + zu(j) * zu(kH);
    const float a = x[j];
    for (int c = 0; c < kH; ++c)
      h0[c] += a * w[c];
  }
  return {};
}

void QueryEngine::fixed_chunk(const FixedRep& fixed, const float* cand, int n, float* out,
                              QueryWorkspace& ws) const {
  const Model::HeadBlock& hb = m_->head_block(fixed.set);
  // No product: each candidate's first layers are h0 + v·B_v + δ·B_δ, the candidate row itself
  // the coefficients of a rank-2 epilogue.
  GemmArgs h;
  h.m = n;
  h.n = kH;
  h.c = ws.h_.data();
  h.ldc = kH;
  h.ep.rank = 2;
  h.ep.coef = cand;
  h.ep.ld_coef = 2;
  h.ep.vecs = hb.fcand.data();
  h.ep.ld_vecs = kH;
  h.ep.bias = fixed.h0.data();
  h.ep.act = Act::kLeakyRelu;
  h.ep.slope = 0.01f;
  m_->kernels().gemm(h);
  heads_tail(hb, n, out, ws);
}

namespace {
QueryStatus check_candidates(const float* cand, int n) {
  if (n < 0) return {QueryError::kBadCount, n};
  for (int i = 0; i < 2 * n; ++i) {
    if (!std::isfinite(cand[i])) return {QueryError::kNonFiniteInput, i / 2};
  }
  return {};
}
}  // namespace

QueryStatus QueryEngine::query_fixed(HeadSet set, const float* rep, const CommandHistory& history,
                                     const float* cand, int n, float* out, QueryWorkspace& ws,
                                     FixedRep& fixed) const {
  QueryStatus st = check_candidates(cand, n);
  if (!st.ok()) return st;
  st = prepare_fixed(set, rep, history, fixed);
  if (!st.ok()) return st;
  for (int i = 0; i < n; i += ws.chunk()) {
    const int c = std::min(ws.chunk(), n - i);
    fixed_chunk(fixed, cand + zu(i) * 2, c, out + zu(i) * 3, ws);
  }
  return {};
}

QueryStatus QueryEngine::novelty(HeadSet kind, const float* rep, float& distance) const {
  const int r = head_rep_size(kind);
  for (int i = 0; i < r; ++i) {
    if (!std::isfinite(rep[i])) return {QueryError::kNonFiniteInput, i};
  }
  distance = m_->metadata().novelty_model(kind).distance(m_->kernels(), rep);
  return {};
}

// ------------------------------------------------------------------------------------------
// QueryPool
// ------------------------------------------------------------------------------------------
QueryPool::QueryPool(const QueryEngine& engine, int threads, int chunk,
                     const std::vector<int>& cpus, PoolObserver* observer)
    : e_(&engine), observer_(observer) {
  if (threads < 1) threads = 1;
  ws_.reserve(zu(threads));
  for (int i = 0; i < threads; ++i)
    ws_.emplace_back(chunk);
  for (int i = 1; i < threads; ++i) {
    workers_.emplace_back([this, i] { worker_main(i); });
    if (zu(i) < cpus.size()) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpus[zu(i)], &set);
      // Best effort: a CPU outside this process's set leaves the worker where it is.
      (void)pthread_setaffinity_np(workers_.back().native_handle(), sizeof(set), &set);
    }
  }
}

QueryPool::~QueryPool() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_start_.notify_all();
  for (auto& t : workers_)
    t.join();
}

void QueryPool::work(int self) {
  QueryWorkspace& ws = ws_[zu(self)];
  const int chunk = ws.chunk();
  for (;;) {
    const int c = next_.fetch_add(1, std::memory_order_relaxed);
    const int i = c * chunk;
    if (i >= job_.n) break;
    const int len = std::min(chunk, job_.n - i);
    if (job_.fixed) {
      e_->fixed_chunk(fixed_, job_.cand + zu(i) * 2, len, job_.out + zu(i) * 3, ws);
    } else {
      e_->vs_chunk(*job_.cache, job_.q + i, len, job_.out + zu(i) * 3, ws);
    }
  }
}

void QueryPool::worker_main(int self) {
  if (observer_ != nullptr) observer_->worker_started(self);
  std::uint64_t seen = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lk(mu_);
      cv_start_.wait(lk, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
    }
    work(self);
    if (observer_ != nullptr) observer_->batch_done(self);
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (--pending_ == 0) cv_done_.notify_one();
    }
  }
}

void QueryPool::run_job() {
  next_.store(0, std::memory_order_relaxed);
  {
    std::lock_guard<std::mutex> lk(mu_);
    pending_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  cv_start_.notify_all();
  work(0);
  std::unique_lock<std::mutex> lk(mu_);
  cv_done_.wait(lk, [&] { return pending_ == 0; });
}

QueryStatus QueryPool::query_vs(const PatchCache& cache, const Query* q, int n, float* out) {
  const QueryStatus st = e_->validate(cache, q, n);
  if (!st.ok()) return st;
  job_ = Job{&cache, q, nullptr, out, n, false};
  run_job();
  return {};
}

QueryStatus QueryPool::query_fixed(HeadSet set, const float* rep, const CommandHistory& history,
                                   const float* cand, int n, float* out) {
  QueryStatus st = check_candidates(cand, n);
  if (!st.ok()) return st;
  st = e_->prepare_fixed(set, rep, history, fixed_);
  if (!st.ok()) return st;
  job_ = Job{nullptr, nullptr, cand, out, n, true};
  run_job();
  return {};
}

}  // namespace cahsor::models
