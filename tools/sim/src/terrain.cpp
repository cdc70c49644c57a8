#include "cahsor/sim/terrain.hpp"

#include <algorithm>
#include <cmath>
#include <random>

namespace cahsor::sim {

std::uint64_t hash64(std::uint64_t x) {
  // splitmix64 finaliser: cheap and well mixed, so noise is identical on every platform.
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

namespace {
double lattice(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  const std::uint64_t h = hash64(seed ^ hash64(static_cast<std::uint64_t>(ix) * 0x1F1F1F1Full ^
                                               hash64(static_cast<std::uint64_t>(iy))));
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}
double smooth(double t) {
  return t * t * (3.0 - 2.0 * t);
}
float clamp01(double v) {
  return static_cast<float>(std::clamp(v, 0.0, 1.0));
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

Terrain::Terrain(const CourseParams& course, std::uint64_t seed) : course_(course), seed_(seed) {
  rows_ = static_cast<int>(course_.rows.size());
  cols_ = static_cast<int>(course_.rows.at(0).size());
  for (const auto& [ch, kind] : course_.legend)
    kinds_.push_back(kind);
  cell_kind_.resize(static_cast<std::size_t>(rows_ * cols_));
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const char ch = course_.rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      for (std::size_t k = 0; k < course_.legend.size(); ++k) {
        if (course_.legend[k].first == ch)
          cell_kind_[static_cast<std::size_t>(r * cols_ + c)] = static_cast<int>(k);
      }
    }
  }
  hn_ = static_cast<int>(std::lround(course_.cell_size / course_.hfield_resolution)) + 1;
  hfields_.resize(cell_kind_.size());
  htop_.assign(cell_kind_.size(), 0.0);
  const double res = course_.cell_size / (hn_ - 1);
  for (std::size_t cell = 0; cell < cell_kind_.size(); ++cell) {
    const TerrainKind& k = kinds_[static_cast<std::size_t>(cell_kind_[cell])];
    if (k.roughness <= 0.0 && k.rock_height <= 0.0) continue;
    std::vector<double> h(static_cast<std::size_t>(hn_ * hn_), 0.0);
    const std::uint64_t cs = hash64(seed_ ^ (cell * 0x51ED27ull));
    // Fine roughness: two octaves of value noise at the scale of stones / ruts.
    if (k.roughness > 0.0) {
      for (int i = 0; i < hn_; ++i) {
        for (int j = 0; j < hn_; ++j) {
          const double x = j * res, y = i * res;
          h[static_cast<std::size_t>(i * hn_ + j)] = k.roughness * fbm(x / 0.25, y / 0.25, cs, 2);
        }
      }
    }
    // Rocks: rounded bumps (cosine caps) scattered by a Poisson count.
    if (k.rock_height > 0.0 && k.rock_density > 0.0) {
      std::mt19937_64 rng(cs);
      std::poisson_distribution<int> count(k.rock_density * course_.cell_size * course_.cell_size);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      const int n = count(rng);
      for (int q = 0; q < n; ++q) {
        const double cx = u(rng) * course_.cell_size, cy = u(rng) * course_.cell_size;
        const double rad = k.rock_radius * (0.5 + u(rng));
        const double hh = k.rock_height * (0.35 + 0.65 * u(rng));
        const int j0 = std::max(0, static_cast<int>((cx - rad) / res));
        const int j1 = std::min(hn_ - 1, static_cast<int>((cx + rad) / res) + 1);
        const int i0 = std::max(0, static_cast<int>((cy - rad) / res));
        const int i1 = std::min(hn_ - 1, static_cast<int>((cy + rad) / res) + 1);
        for (int i = i0; i <= i1; ++i) {
          for (int j = j0; j <= j1; ++j) {
            const double d = std::hypot(j * res - cx, i * res - cy) / rad;
            if (d < 1.0) {
              auto& v = h[static_cast<std::size_t>(i * hn_ + j)];
              v = std::max(v, hh * 0.5 * (1.0 + std::cos(M_PI * d)));
            }
          }
        }
      }
    }
    // Taper to zero at the cell border so neighbouring flat cells meet without a step.
    const double taper = 0.4;
    double top = 1e-4;
    for (int i = 0; i < hn_; ++i) {
      for (int j = 0; j < hn_; ++j) {
        const double e =
            std::min({j * res, i * res, course_.cell_size - j * res, course_.cell_size - i * res});
        auto& v = h[static_cast<std::size_t>(i * hn_ + j)];
        v *= std::clamp(e / taper, 0.0, 1.0);
        top = std::max(top, v);
      }
    }
    htop_[cell] = top;
    auto& out = hfields_[cell];
    out.resize(h.size());
    for (std::size_t q = 0; q < h.size(); ++q)
      out[q] = static_cast<float>(h[q] / top);
  }
}

int Terrain::cell_at(double x, double y) const {
  if (x < 0 || y < 0) return -1;
  const int c = static_cast<int>(x / course_.cell_size),
            r = static_cast<int>(y / course_.cell_size);
  if (c >= cols_ || r >= rows_) return -1;
  return r * cols_ + c;
}

const TerrainKind& Terrain::kind_at(double x, double y) const {
  const double cx = std::clamp(x, 0.0, width() - 1e-9), cy = std::clamp(y, 0.0, depth() - 1e-9);
  return kinds_[static_cast<std::size_t>(cell_kind_[static_cast<std::size_t>(cell_at(cx, cy))])];
}

double Terrain::height_at(double x, double y) const {
  const int cell = cell_at(x, y);
  if (cell < 0 || hfields_[static_cast<std::size_t>(cell)].empty()) return 0.0;
  const auto& h = hfields_[static_cast<std::size_t>(cell)];
  const double res = course_.cell_size / (hn_ - 1);
  const double lx = (x - (cell % cols_) * course_.cell_size) / res;
  const double ly = (y - (cell / cols_) * course_.cell_size) / res;
  const int j = std::clamp(static_cast<int>(lx), 0, hn_ - 2),
            i = std::clamp(static_cast<int>(ly), 0, hn_ - 2);
  const double tx = lx - j, ty = ly - i;
  auto at = [&](int ii, int jj) {
    return static_cast<double>(h[static_cast<std::size_t>(ii * hn_ + jj)]);
  };
  const double v = (at(i, j) * (1 - tx) + at(i, j + 1) * tx) * (1 - ty) +
                   (at(i + 1, j) * (1 - tx) + at(i + 1, j + 1) * tx) * ty;
  return v * htop_[static_cast<std::size_t>(cell)];
}

double Terrain::cell_noise(int cell, std::uint64_t salt) const {
  return static_cast<double>(
             hash64(seed_ ^ hash64(static_cast<std::uint64_t>(cell) * 131 + salt)) >> 11) *
         (1.0 / 9007199254740992.0);
}

double Terrain::light(double x, double y, double t) const {
  // Sun intensity varies per seed and slowly in time; drifting cloud shadows add spatial change.
  const double sun = course_.light_min + (course_.light_max - course_.light_min) *
                                             value_noise(t / 60.0, 0.5, seed_ ^ 0xC10Dull);
  const double cloud = fbm((x + 0.8 * t) / 18.0, (y + 0.3 * t) / 18.0, seed_ ^ 0x5A0Full, 2);
  return sun * (0.75 + 0.35 * cloud);
}

Rgb Terrain::color_at(double x, double y, double t) const {
  const int cell = cell_at(std::clamp(x, 0.0, width() - 1e-9), std::clamp(y, 0.0, depth() - 1e-9));
  const TerrainKind& k =
      kinds_[static_cast<std::size_t>(cell_kind_[static_cast<std::size_t>(cell)])];
  const double var = k.color_variation;
  // Per-cell tint and density: the same terrain looks different from cell to cell.
  const double tint = (cell_noise(cell, 1) - 0.5) * 2.0 * var;
  const double density =
      std::clamp(k.texture_density * (0.6 + 0.8 * cell_noise(cell, 2)), 0.0, 1.0);
  double r = k.color[0] * (1 + tint), g = k.color[1] * (1 + tint * 0.6),
         b = k.color[2] * (1 - tint * 0.4);
  const std::uint64_t s = seed_ ^ (static_cast<std::uint64_t>(k.type) * 0x9E37ull);
  switch (k.type) {
    case TerrainType::kPavement: {
      const double grain = fbm(x / 0.05, y / 0.05, s, 2) - 0.5;
      const double patch = fbm(x / 2.5, y / 2.5, s + 3, 2) - 0.5;
      double m = 1.0 + 0.25 * grain + 0.3 * patch;
      // Cracks: thin dark lines where a ridged noise crosses zero.
      const double crack = std::abs(fbm(x / 1.3, y / 1.3, s + 9, 3) - 0.5);
      if (crack < 0.012 * (0.5 + density)) m *= 0.45;
      r *= m;
      g *= m;
      b *= m;
      break;
    }
    case TerrainType::kGrass: {
      const double blades = value_noise(x / 0.03, y / 0.09, s);  // elongated blades
      const double clump = fbm(x / 0.6, y / 0.6, s + 5, 2);
      const bool soil = clump > 0.35 + 0.6 * density;
      if (soil) {
        r = 0.36;
        g = 0.27;
        b = 0.16;
      }
      const double m = 0.75 + 0.5 * blades;
      r *= m;
      g *= m;
      b *= m;
      break;
    }
    case TerrainType::kRocks:
    case TerrainType::kGravel:
    case TerrainType::kMud: {
      // Shade the heightfield: rocks and stones look like the relief the wheels feel.
      const double e = 0.03;
      const double hx = (height_at(x + e, y) - height_at(x - e, y)) / (2 * e);
      const double hy = (height_at(x, y + e) - height_at(x, y - e)) / (2 * e);
      const double shade = std::clamp(1.0 - 0.9 * (0.6 * hx + 0.4 * hy), 0.3, 1.5);
      const double hgt = height_at(x, y);
      if (k.type == TerrainType::kRocks && hgt > 0.012) {
        const double grey = 0.55 + 0.25 * value_noise(x / 0.1, y / 0.1, s + 7);
        r = g = b = grey;
        b *= 1.05;
      } else if (k.type == TerrainType::kGravel) {
        const double stone = value_noise(x / 0.02, y / 0.02, s + 11);
        const double m = 0.65 + 0.7 * stone * density;
        r *= m;
        g *= m;
        b *= m;
      } else if (k.type == TerrainType::kMud) {
        const double wet = fbm(x / 0.8, y / 0.8, s + 13, 2);
        if (wet > 0.6) {
          r *= 0.6;
          g *= 0.6;
          b *= 0.75;
        }  // puddles
      }
      r *= shade;
      g *= shade;
      b *= shade;
      break;
    }
  }
  const double l = light(x, y, t);
  return {clamp01(r * l), clamp01(g * l), clamp01(b * l)};
}

}  // namespace cahsor::sim
