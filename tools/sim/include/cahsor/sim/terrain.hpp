#pragma once
// The course: a grid of square cells, each one terrain kind from the legend. Heightfield cells
// (rocks, gravel, mud) carry generated elevation; every cell has its own procedural texture with
// per-cell variation of colour, density and lighting. Everything is a pure function of the
// course parameters and the seed, so a seed reproduces the same world.

#include <array>
#include <cstdint>
#include <vector>

#include "cahsor/sim/config.hpp"

namespace cahsor::sim {

struct Rgb {
  float r = 0, g = 0, b = 0;
};

class Terrain {
 public:
  Terrain(const CourseParams& course, std::uint64_t seed);

  int cols() const { return cols_; }
  int rows() const { return rows_; }
  double cell_size() const { return course_.cell_size; }
  double width() const { return cols_ * course_.cell_size; }
  double depth() const { return rows_ * course_.cell_size; }
  const CourseParams& course() const { return course_; }

  // Cell index (row-major, row 0 south) at a point, -1 outside the course.
  int cell_at(double x, double y) const;
  const TerrainKind& kind_of_cell(int cell) const { return kinds_[cell_kind_[cell]]; }
  // Kind at a point; outside the course the nearest border cell.
  const TerrainKind& kind_at(double x, double y) const;
  // Surface height (bilinear in the heightfield), 0 on flat cells.
  double height_at(double x, double y) const;
  // Texture colour seen from above at (x, y) with the scene's light at time t.
  Rgb color_at(double x, double y, double t) const;

  // Heightfield of a cell, normalised to 0..1 of hfield_top(cell); empty for flat cells.
  bool has_hfield(int cell) const { return !hfields_[cell].empty(); }
  const std::vector<float>& hfield(int cell) const { return hfields_[cell]; }
  int hfield_n() const { return hn_; }  // samples per side
  double hfield_top(int cell) const { return htop_[cell]; }

 private:
  double cell_noise(int cell, std::uint64_t salt) const;  // uniform 0..1 per cell
  double light(double x, double y, double t) const;

  CourseParams course_;
  std::uint64_t seed_;
  int cols_ = 0, rows_ = 0, hn_ = 0;
  std::vector<TerrainKind> kinds_;
  std::vector<int> cell_kind_;
  std::vector<std::vector<float>> hfields_;
  std::vector<double> htop_;
};

// Deterministic value noise in 0..1 (hash of lattice corners, smooth interpolation).
double value_noise(double x, double y, std::uint64_t seed);
double fbm(double x, double y, std::uint64_t seed, int octaves);
std::uint64_t hash64(std::uint64_t x);

}  // namespace cahsor::sim
