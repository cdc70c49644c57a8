#pragma once
// The planner module of autonomous mode: one step() per planner cycle, driven by its own thread
// (PlannerLoop, planner_loop.hpp; its health slot is the thread runner's) or a test. A step
//   1. reads the pose estimate (ch.pose) and keeps the recent ones (PoseHistory),
//   2. takes the newest perception PatchSet, places its grid footprints on the ENU plane with
//      the pose at the frame's time, and encodes the cells the world-fixed cache does not hold
//      yet (TerrainMap: each cell once, far or badly visible footprints unknown),
//   3. takes an operator's new course if one came (course_request), advances the waypoint
//      course, runs one MPPI cycle (Mppi) and writes ch.plan.
// Without a fresh valid pose nothing is written: the safety core sees PlanCommand.stamp age and
// stops the vehicle (planner stale). A finished course writes a stop with course_done.
//
// The learned heads run through a QueryPool whose workers are pinned away from the control CPU
// (planner_cpus) and report to health as planner_w1, ... (PoolHealth); the control thread only
// ever reads the plan mailbox. The models library's
// exceptions (a failed load, a bad query) stay in this module's thread. Vanilla mode takes no
// model at all. Nothing allocates in step() after the constructor.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/health.hpp"
#include "cahsor/daemon/mailbox.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/planner/course.hpp"
#include "cahsor/daemon/planner/mppi.hpp"
#include "cahsor/daemon/planner/terrain_map.hpp"
#include "cahsor/daemon/topics.hpp"
#include "cahsor/daemon/triple_buffer.hpp"
#include "cahsor/models/query.hpp"

namespace cahsor::daemon::planner {

// The perception grid's footprints as the planner needs them: centres in the vehicle frame (the
// layout PerceptionConfig documents, as PatchExtractor cuts them) and the image pixels each
// footprint covers (its corners projected through the calibration, body level).
struct GridGeometry {
  int rows = 0, cols = 0;
  std::vector<double> x_m, y_m;  // [rows * cols], row-major as PatchSet::grid
  std::vector<float> pixels;     // [rows * cols]
};
// calibration: to_calibration(camera.calibration) (perception.hpp).
GridGeometry grid_geometry(const bridge::camera::CameraCalibration& calibration,
                           const PerceptionConfig& perception);

// The CPUs of the planner's threads (this thread first, then the QueryPool workers): the
// configured planner.cpus, else the online CPUs but control.cpu, in turn.
std::vector<int> planner_cpus(const PlannerConfig& cfg, int control_cpu, int online_cpus);
// Pins the calling thread to one CPU (the planner thread to cpus()[0]); the error number, or 0.
int pin_current_thread(int cpu);

// The last few pose estimates, for the pose at a camera frame's time.
class PoseHistory {
 public:
  static constexpr int kSize = 64;
  void push(const PoseEstimate& p);
  // The newest pose stamped at or before t (else the oldest), moved to t with its velocity and
  // yaw rate; false when there is none.
  bool at(MonoTime t, PoseEstimate& out) const;

 private:
  std::array<PoseEstimate, kSize> ring_{};
  int n_ = 0, head_ = 0;
};

// The learned VS heads on the cache's rows, through a pool.
class PoolPredictor final : public StepPredictor {
 public:
  PoolPredictor(models::QueryPool& pool, const models::PatchCache& cache)
      : pool_(pool), cache_(cache) {}
  models::QueryStatus predict(const models::Query* q, int n, float* out) override {
    return pool_.query_vs(cache_, q, n, out);
  }

 private:
  models::QueryPool& pool_;
  const models::PatchCache& cache_;
};

struct PlannerPorts {
  const Mailbox<PoseEstimate>* pose = nullptr;
  TripleBuffer<PatchSet>* patches = nullptr;  // nullptr: no camera (all ground unknown)
  Mailbox<PlanCommand>* plan = nullptr;
  // An operator's new course (replaces the configured one); nullptr: none accepted.
  const Mailbox<CourseRequest>* course_request = nullptr;
  // Where the QueryPool workers' health slots (planner_w1, ...) are added; nullptr: not watched.
  HealthRegistry* health = nullptr;
};

// The QueryPool workers in health, one slot each (not critical: a hung worker holds up the
// planner thread, whose stale plan the safety core stops on): progress after every batch, and
// the allocations the worker made since it started (the heads allocate nothing). Both written on
// the worker's own thread, as every thread writes its own slot.
class PoolHealth final : public models::PoolObserver {
 public:
  // Adds planner_w1 .. planner_w<threads-1> to `reg` (start-up only).
  PoolHealth(HealthRegistry& reg, int threads, const Clock& clock);
  void worker_started(int worker) override;
  void batch_done(int worker) override;

 private:
  std::vector<ThreadSlot*> slots_;   // [worker]; nullptr for 0 (the planner thread's own slot)
  std::vector<std::uint64_t> base_;  // each worker's allocation count when it started
  const Clock& clock_;
};

// The ψVS novelty of the encoded cells, in log-spaced bins (10^-2 .. 10^4, 24 a decade): its
// quantiles say where a planner.novelty_threshold would fall on the cells a drive saw.
class NoveltyHistogram {
 public:
  void add(float novelty);
  std::uint64_t count() const { return n_; }
  // The smallest bin edge with at least q of the cells at or below it (0 when empty; 10^4, the
  // top of the range, when q falls among the cells above it).
  float quantile(double q) const;

 private:
  static constexpr int kBins = 6 * 24;
  std::array<std::uint64_t, kBins + 1> bins_{};  // the last: above 10^4
  std::uint64_t n_ = 0;
};

struct PlannerStats {
  std::uint64_t cycles = 0, plans = 0, frames = 0;
  std::uint64_t no_pose = 0;  // steps without a fresh valid pose (nothing written)
  std::uint64_t cells_encoded = 0;
  std::uint64_t cells_novel = 0;  // of them novel to the model (TerrainMap kNovel)
  NoveltyHistogram novelty;       // of the cells judged (planner.novel_speed_mps > 0)
  std::uint64_t courses_accepted = 0, courses_refused = 0;  // course requests
  int new_cells = 0;                                        // of the last frame
  PlanResult last;
};

class PlannerModule {
 public:
  // model: required in cahsor mode (its VS heads and encoders), ignored in vanilla mode.
  PlannerModule(const DaemonConfig& cfg, const models::Model* model, GridGeometry grid,
                PlannerPorts ports, const Clock& clock);
  ~PlannerModule();
  PlannerModule(const PlannerModule&) = delete;
  PlannerModule& operator=(const PlannerModule&) = delete;

  void step();

  const PlannerStats& stats() const { return stats_; }
  const TerrainMap& map() const { return map_; }
  const Course& course() const { return course_; }
  const Mppi& mppi() const { return mppi_; }
  const std::vector<int>& cpus() const { return cpus_; }
  Thresholds thresholds() const { return thr_; }
  float novelty_threshold() const { return novelty_threshold_; }  // 0: novelty not judged

 private:
  void ingest(const PatchSet& ps);
  void judge_novelty(int k, const PoseEstimate& at);
  void take_course_request();
  bool fresh_pose(MonoTime now, PoseEstimate& pose);

  PlannerConfig cfg_;
  Duration pose_timeout_;
  PlannerPorts ports_;
  const Clock& clock_;
  GridGeometry grid_;
  std::vector<int> cpus_;
  Thresholds thr_;
  Course course_;
  TerrainMap map_;
  Mppi mppi_;
  PoseHistory poses_;
  std::uint64_t pose_version_ = 0;
  PoseEstimate pose_{};
  std::uint64_t request_version_ = 0;
  CourseRequest request_{};
  // cahsor mode only
  std::unique_ptr<models::QueryEngine> engine_;
  std::unique_ptr<models::Workspace> ws_;
  std::unique_ptr<models::PatchCache> cache_, staging_;
  std::unique_ptr<PoolHealth> pool_health_;  // before pool_: its workers report to it
  std::unique_ptr<models::QueryPool> pool_;
  std::unique_ptr<PoolPredictor> predictor_;
  const models::Model* model_ = nullptr;
  std::vector<float> staged_patches_;  // [max_new][kPatchFloats]
  std::vector<float> vision_;          // [max_new][kRep] ψV of the staged patches
  std::vector<float> psi_vs_;          // [max_new][kRep] their ψVS (novelty judged only)
  std::vector<float> speeds_;          // [max_new][2] the speed ψVS is taken at
  std::vector<FootprintView> views_;   // [rows * cols]
  // ψVS novelty above which an encoded cell is kNovel; 0: not judged (planner.novel_speed_mps 0).
  float novelty_threshold_ = 0.0f;
  double last_steer_ = 0.0;
  std::uint64_t seq_ = 0;
  PlannerStats stats_;
};

}  // namespace cahsor::daemon::planner
