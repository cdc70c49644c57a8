#pragma once
// The ground truth of a world at any point (x, y): the terrain type of the cell and the
// continuous physical properties there, with the visible state of the ground they follow.
// A pure function of the world (course layout, terrain physics, world set) and the seed: no
// heightfield arrays, no state; cheap enough to call per wheel per tick. Terrain draws the
// texture and builds the heightfields from the same fields, World applies the physics, and the
// recorder publishes it on CAHSOR_SIM_TRUTH.
//
// Every field is smooth value-noise fBm in world coordinates (continuous across cells; a
// property changes type-wise only at a cell border), mapped to a near-uniform 0..1 latent on
// nodes every 25 cm and interpolated bilinearly between them, then mapped through the type's
// ranges (terrain.yaml). The mapping per type is in terrain_field.cpp and tools/sim/README.md.

#include <cstdint>
#include <vector>

#include "cahsor/sim/config.hpp"
#include "cahsor/sim/noise.hpp"

namespace cahsor::sim {

struct SurfaceProps {
  TerrainType type = TerrainType::kPavement;
  bool training = true;
  // What the vehicle feels.
  double friction = 1.0;              // tyre-ground mu
  double rolling_resistance = 0.015;  // coefficient
  double roughness_rms = 0;           // micro-roughness RMS height, m
  double roughness_wavelength = 0.5;  // its corner wavelength, m
  double contact_timeconst = 0.02;    // contact compliance: MuJoCo solref time constant, s
  double contact_dampratio = 1.0;     // ... and damping ratio
  double stone_height = 0;            // rocks/gravel: stone height here, m (0 elsewhere)
  double stone_spacing = 0;           // rocks/gravel: one stone per spacing^2 of ground, m
  // What the camera sees (0..1), the causes of the above: wet or damp ground (darker), grass
  // density / pavement grain coarseness / gravel stone size / mud lumpiness, dust (lighter).
  double wetness = 0, density = 0, dust = 0;
};

struct Stone {
  double x = 0, y = 0;  // centre, world
  double height = 0, radius = 0;
};

class TerrainField {
 public:
  // cache: compute the latent nodes over the course once (about 20 ms for the loop course), so
  // at() is a few interpolations; without it at() computes its nodes (same values) each call.
  TerrainField(const CourseParams& course, std::uint64_t seed, bool cache = true);

  const CourseParams& course() const { return course_; }
  std::uint64_t seed() const { return seed_; }  // the world's seed salted with its set
  int cols() const { return cols_; }
  int rows() const { return rows_; }
  double cell_size() const { return course_.cell_size; }
  double width() const { return cols_ * course_.cell_size; }
  double depth() const { return rows_ * course_.cell_size; }
  // Cell index (row-major, row 0 south) at a point, -1 outside the course.
  int cell_at(double x, double y) const;
  // The nearest cell (outside the course: the border cell).
  int cell_clamped(double x, double y) const;
  TerrainType type_of_cell(int cell) const { return cell_type_[static_cast<std::size_t>(cell)]; }
  TerrainType type_at(double x, double y) const { return type_of_cell(cell_clamped(x, y)); }
  const TerrainKind& kind(TerrainType t) const { return course_.terrain.kind(t); }

  // The ground truth at (x, y). Outside the course: the nearest border cell's type.
  SurfaceProps at(double x, double y) const;
  // Zero-mean micro-roughness height at (x, y) for the properties there: six octaves of value
  // noise at wavelengths 4 m .. 0.125 m weighted to a spectrum flat below 1/roughness_wavelength
  // and falling as n^-2 above (ISO 8608's slope), scaled to roughness_rms. Continuous in (x, y).
  double micro_height(double x, double y, const SurfaceProps& p) const;
  // The stones of a rocks/gravel cell (empty for other types): intensity 1/stone_spacing^2 and
  // heights 0.6..1 x stone_height where the fields say so (jittered grid, thinned).
  std::vector<Stone> stones(int cell) const;
  // The world's sun (rad): elevation drawn from the course's range, azimuth from east,
  // counter-clockwise.
  double sun_elevation() const;
  double sun_azimuth() const;
  // Stone radius per unit of height (rounded stones), by type.
  static double stone_aspect(TerrainType t) { return t == TerrainType::kGravel ? 2.0 : 1.8; }

  // The independent latent fields (0..1) the properties follow.
  enum Latent { kWetness, kDensity, kWetPatch, kDustPatch, kStoneSize, kStoneSpacing, kLatents };
  static constexpr double kLatentNode = 0.25;  // m between latent nodes

 private:
  double node(int k, std::int64_t i, std::int64_t j) const;
  double latent(double x, double y, Latent k) const;

  CourseParams course_;
  std::uint64_t seed_;  // the world's seed, salted with its set
  int cols_ = 0, rows_ = 0;
  std::vector<TerrainType> cell_type_;
  std::vector<double> cache_;  // [latent][row][col] nodes from -kCacheMargin
  std::int64_t cache_nx_ = 0, cache_ny_ = 0;
};

// The pure function: ground truth of the world `course` with `seed` at (x, y); the same value as
// TerrainField(course, seed).at(x, y). (An uncached field per call: callers in a loop keep one.)
SurfaceProps surface_at(const CourseParams& course, std::uint64_t seed, double x, double y);

}  // namespace cahsor::sim
