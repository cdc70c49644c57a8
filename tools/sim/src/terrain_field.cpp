#include "cahsor/sim/terrain_field.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::sim {

namespace {

// The latent fields, each with its own salt and length scale (m).
struct LatentDef {
  std::uint64_t salt;
  double scale;
};
constexpr LatentDef kLatentDefs[TerrainField::kLatents] = {
    {0x57E7ull, 7.0},  // wetness
    {0xDE75ull, 5.0},  // density (grass, mud), grain (pavement)
    {0x9A7Cull, 3.0},  // pavement wet patches
    {0xD057ull, 3.0},  // pavement dust patches
    {0x5707ull, 6.0},  // stone height / gravel size
    {0x59ACull, 6.0},  // stone spacing
};
constexpr std::uint64_t kSaltMicro = 0x111C20ull, kSaltStones = 0x51ED27ull;
// sd of fbm(., ., ., 3): value noise sd x sqrt(1 + 1/4 + 1/16) / (1 + 1/2 + 1/4).
const double kFbm3Sd = kValueNoiseSd * std::sqrt(1.3125) / 1.75;
constexpr int kCacheMargin = 8;  // nodes of cache beyond the course on every side

double smoothstep(double e0, double e1, double v) {
  const double t = std::clamp((v - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace

TerrainField::TerrainField(const CourseParams& course, std::uint64_t seed, bool cache)
    : course_(course), seed_(hash64(seed ^ course.world_salt)) {
  rows_ = static_cast<int>(course_.rows.size());
  cols_ = rows_ > 0 ? static_cast<int>(course_.rows[0].size()) : 0;
  cell_type_.resize(static_cast<std::size_t>(rows_ * cols_));
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      const char ch = course_.rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      for (const auto& [key, type] : course_.legend) {
        if (key == ch) cell_type_[static_cast<std::size_t>(r * cols_ + c)] = type;
      }
    }
  }
  if (!cache) return;
  // The latent nodes over the course and a margin, computed once: at() then interpolates.
  cache_nx_ = static_cast<std::int64_t>(std::ceil(width() / kLatentNode)) + 2 * kCacheMargin + 1;
  cache_ny_ = static_cast<std::int64_t>(std::ceil(depth() / kLatentNode)) + 2 * kCacheMargin + 1;
  cache_.resize(static_cast<std::size_t>(kLatents * cache_nx_ * cache_ny_));
  std::size_t q = 0;
  for (int k = 0; k < kLatents; ++k) {
    for (std::int64_t cj = 0; cj < cache_ny_; ++cj) {
      for (std::int64_t ci = 0; ci < cache_nx_; ++ci)
        cache_[q++] = node(k, ci - kCacheMargin, cj - kCacheMargin);
    }
  }
}

int TerrainField::cell_at(double x, double y) const {
  if (x < 0 || y < 0) return -1;
  const int c = static_cast<int>(x / course_.cell_size),
            r = static_cast<int>(y / course_.cell_size);
  if (c >= cols_ || r >= rows_) return -1;
  return r * cols_ + c;
}

int TerrainField::cell_clamped(double x, double y) const {
  const int c = std::clamp(static_cast<int>(std::floor(x / course_.cell_size)), 0, cols_ - 1);
  const int r = std::clamp(static_cast<int>(std::floor(y / course_.cell_size)), 0, rows_ - 1);
  return r * cols_ + c;
}

double TerrainField::node(int k, std::int64_t i, std::int64_t j) const {
  // fBm is bell-shaped around 0.5; its normal CDF spreads it to a near-uniform 0..1, so a
  // property covers its whole range, not just the middle.
  const LatentDef& d = kLatentDefs[k];
  const double v = fbm(static_cast<double>(i) * kLatentNode / d.scale,
                       static_cast<double>(j) * kLatentNode / d.scale, seed_ ^ hash64(d.salt), 3);
  return 0.5 * (1.0 + std::erf((v - 0.5) / (kFbm3Sd * std::sqrt(2.0))));
}

double TerrainField::latent(double x, double y, Latent k) const {
  const double fx = x / kLatentNode, fy = y / kLatentNode;
  const double bx = std::floor(fx), by = std::floor(fy);
  const auto i = static_cast<std::int64_t>(bx), j = static_cast<std::int64_t>(by);
  const double tx = fx - bx, ty = fy - by;
  double a, b, c, d;
  const std::int64_t ci = i + kCacheMargin, cj = j + kCacheMargin;
  if (!cache_.empty() && ci >= 0 && cj >= 0 && ci + 1 < cache_nx_ && cj + 1 < cache_ny_) {
    const double* row = cache_.data() +
                        (static_cast<std::size_t>(k) * static_cast<std::size_t>(cache_ny_) +
                         static_cast<std::size_t>(cj)) *
                            static_cast<std::size_t>(cache_nx_) +
                        ci;
    a = row[0];
    b = row[1];
    c = row[cache_nx_];
    d = row[cache_nx_ + 1];
  } else {
    a = node(k, i, j);
    b = node(k, i + 1, j);
    c = node(k, i, j + 1);
    d = node(k, i + 1, j + 1);
  }
  return (a + (b - a) * tx) * (1 - ty) + (c + (d - c) * tx) * ty;
}

SurfaceProps TerrainField::at(double x, double y) const {
  SurfaceProps p;
  p.type = type_at(x, y);
  const TerrainKind& k = kind(p.type);
  p.training = k.training;
  const double wet = latent(x, y, kWetness);
  const double dens = latent(x, y, kDensity);
  double tc = 0.5, dr = 0.5;  // where in the compliance ranges
  switch (p.type) {
    case TerrainType::kPavement: {
      // Dark wet patches (damp to puddled) and light dusty patches on dry aggregate.
      // About a sixth of the ground in each kind of patch (soft edges included).
      const double patch = smoothstep(0.78, 0.90, latent(x, y, kWetPatch));
      p.wetness = patch * (0.55 + 0.45 * wet);
      p.dust = smoothstep(0.80, 0.92, latent(x, y, kDustPatch)) * (1.0 - patch);
      p.density = dens;  // coarseness of the visible grain
      p.friction = k.friction.at((1.0 - p.wetness) * (1.0 - 0.6 * p.dust) * (0.9 + 0.1 * dens));
      p.rolling_resistance = k.rolling_resistance.at(p.dust);
      p.roughness_rms = k.roughness_rms.at(dens);
      p.roughness_wavelength = k.roughness_wavelength.at(dens);
      break;
    }
    case TerrainType::kGrass: {
      p.wetness = wet;
      p.density = dens;
      p.friction = k.friction.at(0.65 * (1.0 - wet) + 0.35 * (1.0 - dens));
      p.rolling_resistance = k.rolling_resistance.at(dens);
      p.roughness_rms = k.roughness_rms.at(dens);
      p.roughness_wavelength = k.roughness_wavelength.at(1.0 - dens);
      tc = dr = dens;  // thick turf: softer and more damped
      break;
    }
    case TerrainType::kRocks: {
      const double sh = latent(x, y, kStoneSize);
      const double ss = latent(x, y, kStoneSpacing);
      p.wetness = wet;
      p.density = 1.0 - ss;
      p.friction = k.friction.at(1.0 - wet);
      p.rolling_resistance = k.rolling_resistance.at(sh);
      p.roughness_rms = k.roughness_rms.at(sh);
      p.roughness_wavelength = k.roughness_wavelength.at(ss);
      p.stone_height = k.stone_height.at(sh);
      p.stone_spacing = k.stone_spacing.at(ss);
      break;
    }
    case TerrainType::kGravel: {
      const double size = latent(x, y, kStoneSize);
      const double ss = latent(x, y, kStoneSpacing);
      p.density = size;  // visible stone size
      p.friction = k.friction.at(1.0 - size);
      p.rolling_resistance = k.rolling_resistance.at(size);
      p.roughness_rms = k.roughness_rms.at(size);
      p.roughness_wavelength = k.roughness_wavelength.at(size);
      p.stone_height = k.stone_height.at(size);
      p.stone_spacing = k.stone_spacing.at(ss);
      tc = dr = 1.0 - ss;  // a deep loose layer: softer
      break;
    }
    case TerrainType::kMud: {
      p.wetness = wet;
      p.density = dens;  // lumps and ruts
      p.friction = k.friction.at(1.0 - wet);
      p.rolling_resistance = k.rolling_resistance.at(wet);
      p.roughness_rms = k.roughness_rms.at(dens);
      p.roughness_wavelength = k.roughness_wavelength.at(dens);
      tc = dr = wet;  // wetter: sinks deeper
      break;
    }
  }
  p.contact_timeconst = k.contact_timeconst.at(tc);
  p.contact_dampratio = k.contact_dampratio.at(dr);
  return p;
}

double TerrainField::micro_height(double x, double y, const SurfaceProps& p) const {
  if (p.roughness_rms <= 0) return 0.0;
  // Octave k has wavelength 4 / 2^k m. Its amplitude follows sqrt(S(n) n) (n = 1/wavelength,
  // octaves are bands of width ~n) for S(n) = 1 / (1 + (n lambda_c)^2): flat below the corner,
  // n^-2 above it.
  constexpr int kOctaves = 6;
  double h = 0, norm = 0;
  for (int o = 0; o < kOctaves; ++o) {
    const double lambda = 4.0 / static_cast<double>(1 << o), n = 1.0 / lambda;
    const double q = n * p.roughness_wavelength;
    const double a = std::sqrt(n / (1.0 + q * q));
    h += a * (value_noise(x / lambda, y / lambda, seed_ ^ hash64(kSaltMicro + o)) - 0.5);
    norm += a * a;
  }
  return h * p.roughness_rms / (std::sqrt(norm) * kValueNoiseSd);
}

std::vector<Stone> TerrainField::stones(int cell) const {
  const TerrainType t = type_of_cell(cell);
  const TerrainKind& k = kind(t);
  std::vector<Stone> out;
  if (k.stone_height.hi <= 0) return out;
  const double cs = course_.cell_size;
  const double x0 = (cell % cols_) * cs, y0 = (cell / cols_) * cs;
  // One candidate per square of the densest spacing, jittered inside it, kept with probability
  // (s_min / s(x, y))^2: the intensity is 1 / s^2 where the field says s.
  const double s_min = k.stone_spacing.lo;
  const int n = static_cast<int>(std::ceil(cs / s_min));
  const std::uint64_t cs_seed =
      hash64(seed_ ^ hash64(kSaltStones + static_cast<std::uint64_t>(cell)));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const std::uint64_t h = hash64(cs_seed ^ (static_cast<std::uint64_t>(i) * 0x10001ull + j));
      const double cx = x0 + (j + unit_hash(h ^ 1)) * s_min;
      const double cy = y0 + (i + unit_hash(h ^ 2)) * s_min;
      if (cx >= x0 + cs || cy >= y0 + cs) continue;
      const SurfaceProps p = at(cx, cy);
      const double r = s_min / p.stone_spacing;
      if (unit_hash(h ^ 3) >= r * r) continue;
      Stone s;
      s.x = cx;
      s.y = cy;
      s.height = p.stone_height * (0.6 + 0.4 * unit_hash(h ^ 4));
      s.radius = stone_aspect(t) * s.height;
      out.push_back(s);
    }
  }
  return out;
}

double TerrainField::sun_elevation() const {
  return course_.sun_elevation_deg.at(unit_hash(seed_ ^ 0x5E1Eull)) * M_PI / 180.0;
}

double TerrainField::sun_azimuth() const {
  return 2.0 * M_PI * unit_hash(seed_ ^ 0xA21Bull);
}

SurfaceProps surface_at(const CourseParams& course, std::uint64_t seed, double x, double y) {
  return TerrainField(course, seed, false).at(x, y);
}

}  // namespace cahsor::sim
