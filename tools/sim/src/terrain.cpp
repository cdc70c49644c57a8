#include "cahsor/sim/terrain.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::sim {

namespace {

constexpr double kStoneTaper = 0.4;                // m: stones fade out towards a cell border
constexpr double kAmbient = 0.45, kDirect = 0.65;  // sky and sun shares of the light

float clamp01(double v) {
  return static_cast<float>(std::clamp(v, 0.0, 1.0));
}
Color mix(const Color& a, const Color& b, double f) {
  return {a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f};
}
Color scale(const Color& a, double m) {
  return {a[0] * m, a[1] * m, a[2] * m};
}

}  // namespace

Terrain::Terrain(const CourseParams& course, std::uint64_t seed)
    : field_(course, seed), seed_(field_.seed()) {
  palette_ = &field_.course().terrain.palette(course.season, "course.season");
  sun_el_ = field_.sun_elevation();
  sun_az_ = field_.sun_azimuth();
  const double cs = field_.cell_size();
  hn_ = static_cast<int>(std::lround(cs / course.hfield_resolution)) + 1;
  const double res = cs / (hn_ - 1);
  const int ncell = field_.rows() * field_.cols();
  hfields_.resize(static_cast<std::size_t>(ncell));
  stones_.resize(static_cast<std::size_t>(ncell));
  hbase_.assign(static_cast<std::size_t>(ncell), 0.0);
  hrange_.assign(static_cast<std::size_t>(ncell), 1e-4);
  const auto nn = static_cast<std::size_t>(hn_ * hn_);
  std::vector<double> h(nn);
  for (int cell = 0; cell < ncell; ++cell) {
    const int col = cell % field_.cols(), row = cell / field_.cols();
    // Samples on a global lattice: a border sample is the same point, and the same value, in
    // both cells, so the micro-roughness runs on across borders without a step.
    for (int i = 0; i < hn_; ++i) {
      for (int j = 0; j < hn_; ++j) {
        const double x = (col * (hn_ - 1) + j) * res, y = (row * (hn_ - 1) + i) * res;
        h[static_cast<std::size_t>(i * hn_ + j)] = field_.micro_height(x, y, field_.at(x, y));
      }
    }
    const std::vector<Stone> stones = field_.stones(cell);
    if (!stones.empty()) {
      auto& sh = stones_[static_cast<std::size_t>(cell)];
      sh.assign(nn, 0.0f);
      const double x0 = col * cs, y0 = row * cs;
      for (const Stone& s : stones) {  // rounded caps, the highest wins where they overlap
        const int j0 = std::max(0, static_cast<int>((s.x - x0 - s.radius) / res));
        const int j1 = std::min(hn_ - 1, static_cast<int>((s.x - x0 + s.radius) / res) + 1);
        const int i0 = std::max(0, static_cast<int>((s.y - y0 - s.radius) / res));
        const int i1 = std::min(hn_ - 1, static_cast<int>((s.y - y0 + s.radius) / res) + 1);
        for (int i = i0; i <= i1; ++i) {
          for (int j = j0; j <= j1; ++j) {
            const double d = std::hypot(x0 + j * res - s.x, y0 + i * res - s.y) / s.radius;
            if (d >= 1.0) continue;
            auto& v = sh[static_cast<std::size_t>(i * hn_ + j)];
            v = std::max(v, static_cast<float>(s.height * 0.5 * (1.0 + std::cos(M_PI * d))));
          }
        }
      }
      for (int i = 0; i < hn_; ++i) {
        for (int j = 0; j < hn_; ++j) {
          const double e = std::min({j * res, i * res, cs - j * res, cs - i * res});
          auto& v = sh[static_cast<std::size_t>(i * hn_ + j)];
          v = static_cast<float>(static_cast<double>(v) * std::clamp(e / kStoneTaper, 0.0, 1.0));
          h[static_cast<std::size_t>(i * hn_ + j)] += static_cast<double>(v);
        }
      }
    }
    const auto [lo, hi] = std::minmax_element(h.begin(), h.end());
    const double base = *lo, range = std::max(*hi - *lo, 1e-4);
    hbase_[static_cast<std::size_t>(cell)] = base;
    hrange_[static_cast<std::size_t>(cell)] = range;
    auto& out = hfields_[static_cast<std::size_t>(cell)];
    out.resize(nn);
    for (std::size_t q = 0; q < nn; ++q)
      out[q] = static_cast<float>((h[q] - base) / range);
  }
}

double Terrain::sample(const std::vector<float>& h, int cell, double x, double y) const {
  const double res = field_.cell_size() / (hn_ - 1);
  const double lx = (x - (cell % field_.cols()) * field_.cell_size()) / res;
  const double ly = (y - (cell / field_.cols()) * field_.cell_size()) / res;
  const int j = std::clamp(static_cast<int>(lx), 0, hn_ - 2),
            i = std::clamp(static_cast<int>(ly), 0, hn_ - 2);
  const double tx = lx - j, ty = ly - i;
  auto at = [&](int ii, int jj) {
    return static_cast<double>(h[static_cast<std::size_t>(ii * hn_ + jj)]);
  };
  return (at(i, j) * (1 - tx) + at(i, j + 1) * tx) * (1 - ty) +
         (at(i + 1, j) * (1 - tx) + at(i + 1, j + 1) * tx) * ty;
}

double Terrain::height_at(double x, double y) const {
  const int cell = field_.cell_at(x, y);
  if (cell < 0) return 0.0;
  const auto c = static_cast<std::size_t>(cell);
  return hbase_[c] + hrange_[c] * sample(hfields_[c], cell, x, y);
}

double Terrain::surface(int cell, double x, double y, double& hx, double& hy) const {
  const auto c = static_cast<std::size_t>(cell);
  const auto& h = hfields_[c];
  const double res = field_.cell_size() / (hn_ - 1);
  const double lx = (x - (cell % field_.cols()) * field_.cell_size()) / res;
  const double ly = (y - (cell / field_.cols()) * field_.cell_size()) / res;
  const int j = std::clamp(static_cast<int>(lx), 0, hn_ - 2),
            i = std::clamp(static_cast<int>(ly), 0, hn_ - 2);
  const double tx = std::clamp(lx - j, 0.0, 1.0), ty = std::clamp(ly - i, 0.0, 1.0);
  auto at = [&](int ii, int jj) {
    return static_cast<double>(h[static_cast<std::size_t>(ii * hn_ + jj)]);
  };
  const double a = at(i, j), b = at(i, j + 1), cc = at(i + 1, j), d = at(i + 1, j + 1);
  const double k = hrange_[c];
  hx = k * ((b - a) * (1 - ty) + (d - cc) * ty) / res;
  hy = k * ((cc - a) * (1 - tx) + (d - b) * tx) / res;
  return hbase_[c] + k * ((a * (1 - tx) + b * tx) * (1 - ty) + (cc * (1 - tx) + d * tx) * ty);
}

GroundContact Terrain::wheel_contact(double cx, double cy, double cz, double r) const {
  GroundContact g;
  int cell = field_.cell_at(cx, cy);
  if (cell < 0) {
    g.point = {cx, cy, kCatchZ};
    g.on_course = false;
    return g;
  }
  double hx = 0, hy = 0;
  auto dist2 = [&](double x, double y, double h) {
    return (cx - x) * (cx - x) + (cy - y) * (cy - y) + (cz - h) * (cz - h);
  };
  double bx = cx, by = cy;
  double best = dist2(cx, cy, surface(cell, cx, cy, hx, hy));
  // Stones bend the surface more sharply than the wheel: its nearest point may lie anywhere
  // under it. A coarse search first (7 x 7 over the wheel's footprint), then refinement.
  if (!stones_[static_cast<std::size_t>(cell)].empty()) {
    for (int i = -3; i <= 3; ++i) {
      for (int j = -3; j <= 3; ++j) {
        const double x = cx + j * r / 3, y = cy + i * r / 3;
        const int c = field_.cell_at(x, y);
        if (c < 0) continue;
        const double d = dist2(x, y, surface(c, x, y, hx, hy));
        if (d < best) {
          best = d;
          bx = x;
          by = y;
        }
      }
    }
  }
  // At the nearest point the centre lies on the normal (-hx, -hy, 1): x = cx + (cz - h) hx.
  // Damped fixed-point steps, keeping the best point found.
  double px = bx, py = by;
  for (int it = 0; it < 4; ++it) {
    const int c = field_.cell_at(px, py);
    if (c < 0) break;
    const double h = surface(c, px, py, hx, hy);
    const double d = dist2(px, py, h);
    if (d <= best) {
      best = d;
      bx = px;
      by = py;
    }
    px = 0.5 * px + 0.5 * (cx + (cz - h) * hx);
    py = 0.5 * py + 0.5 * (cy + (cz - h) * hy);
  }
  cell = field_.cell_at(bx, by);
  const double h = surface(cell, bx, by, hx, hy);
  const double n = std::sqrt(1.0 + hx * hx + hy * hy);
  g.point = {bx, by, h};
  g.normal = {-hx / n, -hy / n, 1.0 / n};
  return g;
}

double Terrain::stone_height_at(double x, double y) const {
  const int cell = field_.cell_at(x, y);
  if (cell < 0 || stones_[static_cast<std::size_t>(cell)].empty()) return 0.0;
  return sample(stones_[static_cast<std::size_t>(cell)], cell, x, y);
}

double Terrain::light(double x, double y, double t) const {
  // Sun intensity drifts slowly in time; drifting cloud shadows add spatial change.
  const CourseParams& c = field_.course();
  const double sun =
      c.light_min + (c.light_max - c.light_min) * value_noise(t / 60.0, 0.5, seed_ ^ 0xC10Dull);
  const double cloud = fbm((x + 0.8 * t) / 18.0, (y + 0.3 * t) / 18.0, seed_ ^ 0x5A0Full, 2);
  return sun * (0.75 + 0.35 * cloud);
}

double Terrain::shade(double x, double y) const {
  const double e = 0.03;
  const double hx = (height_at(x + e, y) - height_at(x - e, y)) / (2 * e);
  const double hy = (height_at(x, y + e) - height_at(x, y - e)) / (2 * e);
  const double ce = std::cos(sun_el_);
  const double sx = ce * std::cos(sun_az_), sy = ce * std::sin(sun_az_), sz = std::sin(sun_el_);
  const double ndots = (-hx * sx - hy * sy + sz) / std::sqrt(1.0 + hx * hx + hy * hy);
  return (kAmbient + kDirect * std::max(0.0, ndots)) /
         (kAmbient + kDirect * std::sin(50.0 * M_PI / 180.0));
}

Rgb Terrain::color_at(double x, double y, double t) const {
  const int cell = field_.cell_clamped(x, y);
  const SurfaceProps p = field_.at(x, y);
  const Palette& pal = *palette_;
  const std::uint64_t s = seed_ ^ (static_cast<std::uint64_t>(p.type) * 0x9E37ull);
  Color c{};
  switch (p.type) {
    case TerrainType::kPavement: {
      // Light where dusty, dark and a little blue where wet; the grain shows how coarse it is.
      const double grain = fbm(x / 0.05, y / 0.05, s, 2) - 0.5;
      double m = 1.0 + (0.12 + 0.45 * p.density) * grain;
      m *= 1.0 + 0.08 * (fbm(x / 2.5, y / 2.5, s + 3, 2) - 0.5);              // stains: nuisance
      if (std::abs(fbm(x / 1.3, y / 1.3, s + 9, 3) - 0.5) < 0.008) m *= 0.5;  // cracks
      c = scale(mix(pal.pavement, pal.dust, 0.65 * p.dust), m * (1.0 - 0.5 * p.wetness));
      c[2] *= 1.0 + 0.08 * p.wetness;
      break;
    }
    case TerrainType::kGrass: {
      // Lush green when wet (and darker), straw-coloured when dry; sparse grass shows soil.
      Color base =
          scale(mix(pal.grass, pal.grass_dry, 0.65 * (1.0 - p.wetness)), 1.0 - 0.3 * p.wetness);
      if (fbm(x / 0.6, y / 0.6, s + 5, 2) > 0.40 + 0.5 * p.density)
        base = scale(pal.soil, 1.0 - 0.35 * p.wetness);
      const double blades = value_noise(x / 0.03, y / 0.09, s);  // elongated blades
      c = scale(base, 1.0 + (0.3 + 0.4 * p.density) * (blades - 0.5));
      break;
    }
    case TerrainType::kRocks: {
      // The heightfield's stones are grey; the soil between them darker where damp.
      if (stone_height_at(x, y) > 0.01) {
        c = scale(pal.stone,
                  (0.85 + 0.3 * value_noise(x / 0.1, y / 0.1, s + 7)) * (1.0 - 0.15 * p.wetness));
      } else {
        c = scale(pal.soil,
                  (0.85 + 0.3 * fbm(x / 0.04, y / 0.04, s + 8, 2)) * (1.0 - 0.4 * p.wetness));
      }
      break;
    }
    case TerrainType::kGravel: {
      // Speckle at the scale of the stones; the heightfield's larger stones lighter.
      const double grain = 0.012 + 0.03 * p.density;
      double m = 0.65 + 0.7 * value_noise(x / grain, y / grain, s + 11);
      if (stone_height_at(x, y) > 0.008) m *= 1.1;
      c = scale(pal.gravel, m);
      break;
    }
    case TerrainType::kMud: {
      // Darker when wetter, lumpier when denser, puddles where wettest.
      const double lumps = fbm(x / 0.15, y / 0.15, s + 12, 2) - 0.5;
      c = scale(pal.mud, (1.0 - 0.35 * p.wetness) * (1.0 + (0.2 + 0.6 * p.density) * lumps));
      if (fbm(x / 0.8, y / 0.8, s + 13, 2) > 0.78 - 0.25 * p.wetness) {
        c[0] *= 0.55;
        c[1] *= 0.58;
        c[2] *= 0.75;
      }
      break;
    }
  }
  // Nuisance: a per-cell tint, the light (intensity, clouds, sun on the relief, warmer when low).
  const double tint =
      (unit_hash(seed_ ^ hash64(static_cast<std::uint64_t>(cell) * 131 + 1)) - 0.5) * 2.0 *
      pal.tint_variation;
  const double l = light(x, y, t) * shade(x, y);
  const double warm = 0.3 * (1.0 - std::sin(sun_el_));
  return {clamp01(c[0] * (1 + tint) * (1 + warm) * l),
          clamp01(c[1] * (1 + 0.6 * tint) * (1 + 0.3 * warm) * l),
          clamp01(c[2] * (1 - 0.4 * tint) * (1 - warm) * l)};
}

}  // namespace cahsor::sim
