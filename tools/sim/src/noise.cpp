#include "cahsor/sim/noise.hpp"

#include <cmath>

namespace cahsor::sim {

std::uint64_t hash64(std::uint64_t x) {
  // splitmix64 finaliser: cheap and well mixed.
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double unit_hash(std::uint64_t x) {
  return static_cast<double>(hash64(x) >> 11) * (1.0 / 9007199254740992.0);
}

namespace {
// One hash per lattice corner: the corner's coordinates mixed linearly (odd 64-bit constants),
// then the finaliser. Four per value_noise; the camera evaluates millions a second.
double lattice(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  const std::uint64_t h = hash64(seed + static_cast<std::uint64_t>(ix) * 0xD1B54A32D192ED03ull +
                                 static_cast<std::uint64_t>(iy) * 0xABC98388FB8FAC03ull);
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}
double smooth(double t) {
  return t * t * (3.0 - 2.0 * t);
}
}  // namespace

double value_noise(double x, double y, std::uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = smooth(x - fx), ty = smooth(y - fy);
  const double a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
  const double c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
  return (a + (b - a) * tx) + ((c + (d - c) * tx) - (a + (b - a) * tx)) * ty;
}

double fbm(double x, double y, std::uint64_t seed, int octaves) {
  double sum = 0, amp = 0.5, norm = 0, f = 1;
  for (int i = 0; i < octaves; ++i) {
    sum += amp * value_noise(x * f, y * f, seed + static_cast<std::uint64_t>(i) * 7919);
    norm += amp;
    amp *= 0.5;
    f *= 2.03;
  }
  return sum / norm;
}

}  // namespace cahsor::sim
