#pragma once
// Checks a dataset built from a simulator log against that log's ground truth (CAHSOR_SIM_TRUTH):
// the only place the truth is read. The builder never sees it; this compares what it made from
// the sensors with what the simulator knows: the pose track at the sample times, the speed input,
// the labels at t + Δ, and the flags.

#include <cstdint>
#include <string>
#include <vector>

namespace cahsor::dataset {

struct Agreement {
  std::size_t n = 0;
  double mae = 0, rmse = 0, max_abs = 0, bias = 0;  // of (dataset - truth)
  double correlation = 0;                           // Pearson, dataset vs truth
  double truth_mean = 0, truth_p90 = 0;
};

struct FlagAgreement {
  std::size_t flagged = 0;        // samples the dataset flagged
  std::size_t truth = 0;          // samples the truth says should be flagged
  std::size_t both = 0;           // ... and the dataset did
  std::size_t flagged_false = 0;  // flagged though the truth says not
};

struct TruthReport {
  std::size_t samples = 0,
              compared = 0;  // compared: pose valid, no rollover/airborne/discontinuity
  Agreement position_m, heading_rad, speed_forward_mps, speed_left_mps;
  // Where the receiver had reported RTK fixed for 10 s (its own error then ~1.5 cm).
  Agreement position_rtk_fixed_m;
  Agreement sliding_mps, roll_radps2, bumpiness_mps3;
  FlagAgreement rollover, airborne, held_out;
  std::string describe() const;  // a table for people
};

// `dataset_dir` holds manifest.json and the shards of ONE log; `sim_log` is that log with its
// truth channel. Geometry of the simulated vehicle: the chassis origin (what the truth's position
// is) is `chassis_ahead_m` ahead of the rear-axle centre (the builder's reference point).
// `csv`: when not empty, every compared sample's truth and dataset values are written there.
TruthReport check_against_truth(const std::string& dataset_dir, const std::string& sim_log,
                                double horizon_s, double label_window_s,
                                double chassis_ahead_m = 0.275, const std::string& csv = "");

}  // namespace cahsor::dataset
