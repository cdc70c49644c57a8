#include "cahsor/features/labels.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::features {

bool mean_abs_rate(std::span<const double> t, std::span<const double> x, double t_end,
                   double window, double& out) {
  const std::size_t n = std::min(t.size(), x.size());
  // First index with t > t_end - window, last with t <= t_end.
  const auto* lo = std::upper_bound(t.data(), t.data() + n, t_end - window);
  const auto* hi = std::upper_bound(t.data(), t.data() + n, t_end);
  std::size_t i0 = static_cast<std::size_t>(lo - t.data());
  const auto i1 = static_cast<std::size_t>(hi - t.data());
  if (i0 == 0) i0 = 1;  // the first sample has no difference
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t i = i0; i < i1; ++i) {
    const double dt = t[i] - t[i - 1];
    if (dt <= 0) continue;
    sum += std::abs(x[i] - x[i - 1]) / dt;
    ++count;
  }
  if (count == 0) return false;
  out = sum / static_cast<double>(count);
  return true;
}

}  // namespace cahsor::features
