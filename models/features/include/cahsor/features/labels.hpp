#pragma once
// The paper's kinodynamic labels from the vehicle's own sensors (CAHSOR, RA-L 2024, Sec. IV-A;
// models/FORMAT.md 3.6): what the learned heads predict and what the daemon can measure live.
//   roll      = |angular acceleration about x|, from the gyroscope, averaged over a window;
//   bumpiness = |jerk along z|, from the accelerometer, averaged over a window;
//   sliding   = the ground velocity on the vehicle's y axis (left +), signed, averaged over a
//               window (the caller supplies it from its velocity estimate).
// "Averaged over 0.1 s" is the mean, over the samples in (t_end - window, t_end], of the
// magnitude of each sample's first difference over its time step: the same statistic the
// simulator's ground truth computes from the true signals (tools/sim metrics.hpp), so a label
// made from the recorded IMU and the truth differ only by what the sensor adds (noise,
// quantisation). The noise floor this leaves on smooth ground is part of the label, as the
// vehicle sees it.

#include <cstddef>
#include <span>

namespace cahsor::features {

// Mean of |x[i] - x[i-1]| / (t[i] - t[i-1]) over the i with t[i] in (t_end - window, t_end] and
// i >= 1. t ascending, x the same length. Returns false (and leaves `out`) when no sample is in
// the window.
bool mean_abs_rate(std::span<const double> t, std::span<const double> x, double t_end,
                   double window, double& out);

}  // namespace cahsor::features
