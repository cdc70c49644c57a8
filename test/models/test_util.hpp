#pragma once
// Helpers shared by the models tests.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstddef>
#include <random>
#include <string>
#include <vector>

#include "cahsor/models/isa.hpp"

namespace cahsor::models::test {

inline std::vector<float> random_vec(std::size_t n, std::mt19937& rng, float lo = -1.0f,
                                     float hi = 1.0f) {
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v)
    x = d(rng);
  return v;
}

// Largest |a−b| / max(|b|, floor) over the arrays: a relative error that does not blow up on
// values that are zero up to rounding.
inline double max_rel_err(const float* a, const float* b, std::size_t n, double floor) {
  double worst = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double d = std::abs(static_cast<double>(a[i]) - static_cast<double>(b[i]));
    const double s = std::max(std::abs(static_cast<double>(b[i])), floor);
    if (!(d / s <= worst)) worst = d / s;  // NaN propagates as "worst"
    if (std::isnan(d)) return INFINITY;
  }
  return worst;
}

inline std::vector<Isa> vector_isas() {
  std::vector<Isa> out;
  for (Isa i : supported_isas()) {
    if (i != Isa::kScalar) out.push_back(i);
  }
  return out;
}

}  // namespace cahsor::models::test
