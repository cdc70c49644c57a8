#pragma once
// Small helpers shared by the daemon benchmarks (programs that print figures).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <vector>

namespace cahsor::bench {

struct Percentiles {
  double p50, p90, p99, max, mean;
};

inline Percentiles percentiles(std::vector<double> v) {
  if (v.empty()) return {0, 0, 0, 0, 0};
  std::sort(v.begin(), v.end());
  auto at = [&](double q) {
    return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
  };
  double sum = 0;
  for (double x : v)
    sum += x;
  return {at(0.50), at(0.90), at(0.99), v.back(), sum / static_cast<double>(v.size())};
}

inline void print_row(const char* name, std::size_t n, const Percentiles& p, const char* unit) {
  std::printf("%-44s n=%-7zu p50=%9.2f p90=%9.2f p99=%9.2f max=%10.2f mean=%9.2f %s\n", name, n,
              p.p50, p.p90, p.p99, p.max, p.mean, unit);
}

}  // namespace cahsor::bench
