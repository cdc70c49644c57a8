#pragma once
// The factorised query path: what the shared-control filter and MPPI call every tick.
//
// Exact algebra (models/FORMAT.md §3.6), every step tested against
// the plain networks:
//  - each patch is encoded once into a PatchCache row: pre = W_x·ψV + b₁ + W_v·b_S2, the patch half
//    of VS fc1 with the speed encoder's last bias folded in;
//  - VS fc1 over [ψV ‖ ψS] is split: the speed half is (W_v·W_S2)·mish(W_S1'·s + b_S1'), a
//    512×128 product (input normalisation folded into W_S1'), added to the cached patch row;
//  - the heads' LayerNorm over ψ is folded into their first layers through Σψ and Σψ², and with
//    ψ = y/‖y‖ the L2 normalisation too: h = (A·y − ‖y‖μU)/(‖y‖σ) + W_raw·r + E'. The command rows
//    ride along as 8 extra inputs of the same product, pre-scaled by ‖y‖σ, so one GEMM of
//    K = 512 + 8 gives the first layers of all three heads (768 columns);
//  - for one fixed representation (the shared-control tick) the ψ part and the shared command
//    history are one vector per tick, and each candidate (v, δ) is a rank-2 update of it;
//  - each head's last layer (64 → 1) is the row dot of its layer 2's registers (Epilogue::dot_w),
//    then the labels' de-normalisation.
// Queries run in chunks of at most QueryWorkspace::chunk() rows so every intermediate stays in
// L2; nothing allocates after construction.
//
// Thread safety: a QueryEngine is a const view of an immutable Model; any number of threads may
// call it at once, each with its own QueryWorkspace and FixedRep. A QueryPool belongs to one
// calling thread at a time.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "cahsor/models/networks.hpp"

namespace cahsor::models {

// A command as the vehicle receives it: speed (m/s, forward +) and Ackermann steering (rad, left
// +).
struct Command {
  float v = 0.0f, steer = 0.0f;
};

// The last kCmdHistory commands sent, newest first, one control period apart (FORMAT.md §3.6;
// the period is Model::metadata().command_period_s).
struct CommandHistory {
  Command last[kCmdHistory];
};

// One MPPI-style query: the patch the rollout state reaches, the candidate command (v, δ), the
// speed-encoder input (vx, vy) the rollout predicts at that step, and the commands before it.
struct Query {
  std::int32_t patch = 0;
  float v = 0.0f, steer = 0.0f;
  float speed_vx = 0.0f, speed_vy = 0.0f;
  CommandHistory history;
};

enum class QueryError : std::uint8_t { kNone, kBadPatchIndex, kNonFiniteInput, kBadCount };

// Result of a query call; no allocation, index names the offending query / row.
struct QueryStatus {
  QueryError error = QueryError::kNone;
  int index = -1;
  bool ok() const { return error == QueryError::kNone; }
  const char* what() const;
};

// Per-patch cached rows (see above), fixed capacity.
class PatchCache {
 public:
  explicit PatchCache(int capacity);
  int capacity() const { return capacity_; }
  int size() const { return size_; }
  void set_size(int n);  // rows [0, n) are valid; throws std::length_error past capacity
  float* row(int p) { return pre_.data() + static_cast<std::size_t>(p) * kRep; }
  const float* row(int p) const { return pre_.data() + static_cast<std::size_t>(p) * kRep; }

 private:
  int capacity_;
  int size_ = 0;
  AlignedFloats pre_;
};

class QueryWorkspace {
 public:
  explicit QueryWorkspace(int chunk = 128);
  int chunk() const { return chunk_; }

 private:
  friend class QueryEngine;
  int chunk_;
  AlignedFloats h1_, m_, y_, h_, h2_, coef_, scale_;
  std::vector<std::int32_t> rows_;
};

// Precomputed once per representation and history (e.g. per shared-control tick): the three
// heads' first layers with the candidate's (v, δ) at zero, so a candidate adds v·B_v + δ·B_δ.
struct FixedRep {
  FixedRep();
  HeadSet set = HeadSet::kVsi;
  AlignedFloats h0;     // [768]
  AlignedFloats row;    // [R + kCmdRaw] the product's input row
  AlignedFloats h_rep;  // [768] h0 with a zero history (prepare_rep)
};

class QueryEngine {
 public:
  explicit QueryEngine(const Model& model) : m_(&model) {}
  const Model& model() const { return *m_; }

  // Encode patches [n][3][64][64] into cache rows [first, first + n) (grows size to cover them).
  // ws: a Workspace of capacity ≥ n.
  void encode_patches(const float* patches, int n, int first, PatchCache& cache,
                      Workspace& ws) const;
  // Same from given ψV [n][512] (the perception thread may already hold them).
  void cache_from_vision(const float* vision, int n, int first, PatchCache& cache) const;

  // VS heads for queries against cached patches: out [n][3] physical (sliding, roll, bumpiness).
  QueryStatus query_vs(const PatchCache& cache, const Query* q, int n, float* out,
                       QueryWorkspace& ws) const;
  // Heads of `set` on one representation rep [R] (ψVS, ψI or [ψVS ‖ ψI]) for n candidates cand
  // [n][2] (v, δ) that share one history: out [n][3] physical (sliding, roll, bumpiness).
  QueryStatus query_fixed(HeadSet set, const float* rep, const CommandHistory& history,
                          const float* cand, int n, float* out, QueryWorkspace& ws,
                          FixedRep& fixed) const;
  // The novelty score of rep [R] for the representation kind `kind` (FORMAT.md §3.8), into
  // `distance`; compare with model().metadata().novelty_model(kind) quantiles or threshold. No
  // allocation, no workspace (16 KB of stack), thread-safe.
  QueryStatus novelty(HeadSet kind, const float* rep, float& distance) const;

  // Building blocks (chunk ≤ ws.chunk(); inputs already validated).
  QueryStatus validate(const PatchCache& cache, const Query* q, int n) const;
  void vs_chunk(const PatchCache& cache, const Query* q, int n, float* out,
                QueryWorkspace& ws) const;
  QueryStatus prepare_fixed(HeadSet set, const float* rep, const CommandHistory& history,
                            FixedRep& fixed) const;
  // The same in two steps, for a caller whose representation changes less often than its
  // history (the shared-control tick: ψ at camera rate, the history every period): prepare_rep()
  // once per representation (the (R + 8) × 768 product, history zero), then set_history() per
  // history: h0 = that + W_hist·history, 6 × 768 multiply-adds. Equal to prepare_fixed up to
  // float rounding (the history's terms are added after the product instead of inside it).
  QueryStatus prepare_rep(HeadSet set, const float* rep, FixedRep& fixed) const;
  QueryStatus set_history(const CommandHistory& history, FixedRep& fixed) const;
  void fixed_chunk(const FixedRep& fixed, const float* cand, int n, float* out,
                   QueryWorkspace& ws) const;

 private:
  void heads_tail(const Model::HeadBlock& hb, int n, float* out, QueryWorkspace& ws) const;
  const Model* m_;
};

// Told about each pool worker on that worker's own thread, so that its owner can watch it (the
// daemon's health slots) without the pool knowing how. Called without the pool's lock.
class PoolObserver {
 public:
  virtual ~PoolObserver() = default;
  virtual void worker_started(int worker) = 0;  // once, before the worker's first batch
  virtual void batch_done(int worker) = 0;      // after every batch it was woken for (chunks
                                                // left for it or not)
};

// Runs query batches on `threads` threads (the caller's plus threads − 1 workers started here),
// one QueryWorkspace each, chunks handed out through an atomic counter. Not re-entrant: one
// batch at a time (the owning control or planner thread).
class QueryPool {
 public:
  // cpus (optional): worker i (1 ≤ i < threads) is pinned to cpus[i] when given; workers
  // otherwise inherit the creating thread's affinity (so a caller pinned to one CPU must pass
  // them, or both threads share that CPU). observer (optional, outlives the pool): told about
  // workers 1 ≤ i < threads.
  QueryPool(const QueryEngine& engine, int threads, int chunk = 128,
            const std::vector<int>& cpus = {}, PoolObserver* observer = nullptr);
  ~QueryPool();
  QueryPool(const QueryPool&) = delete;
  QueryPool& operator=(const QueryPool&) = delete;
  int threads() const { return static_cast<int>(ws_.size()); }

  QueryStatus query_vs(const PatchCache& cache, const Query* q, int n, float* out);
  QueryStatus query_fixed(HeadSet set, const float* rep, const CommandHistory& history,
                          const float* cand, int n, float* out);

 private:
  struct Job {
    const PatchCache* cache = nullptr;
    const Query* q = nullptr;
    const float* cand = nullptr;
    float* out = nullptr;
    int n = 0;
    bool fixed = false;
  };
  void work(int self);
  void run_job();
  void worker_main(int self);

  const QueryEngine* e_;
  PoolObserver* observer_;
  std::vector<QueryWorkspace> ws_;
  FixedRep fixed_;
  Job job_;
  std::atomic<int> next_{0};
  std::mutex mu_;
  std::condition_variable cv_start_, cv_done_;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace cahsor::models
