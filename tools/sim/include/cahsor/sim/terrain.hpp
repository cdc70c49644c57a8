#pragma once
// The course as MuJoCo and the camera see it, built from its TerrainField: one heightfield per
// cell (micro-roughness everywhere, stones on rocks and gravel cells) and a procedural texture
// drawn from the same fields as the physics (wet ground darker, dust lighter, grass density as
// soil showing through, the heightfield's own stones), in the season's palette, lit by the
// world's sun (elevation and azimuth per seed, intensity drifting in time, cloud shadows).
// Everything is a pure function of the course, its world set and the seed.

#include <array>
#include <cstdint>
#include <vector>

#include "cahsor/sim/config.hpp"
#include "cahsor/sim/terrain_field.hpp"

namespace cahsor::sim {

struct Rgb {
  float r = 0, g = 0, b = 0;
};

// Where a wheel meets the ground (Terrain::wheel_contact).
struct GroundContact {
  std::array<double, 3> point{0, 0, 0};   // on the surface, world
  std::array<double, 3> normal{0, 0, 1};  // unit, up
  bool on_course = true;                  // false: outside the course, on the catch plane
};

class Terrain {
 public:
  Terrain(const CourseParams& course, std::uint64_t seed);

  const TerrainField& field() const { return field_; }
  int cols() const { return field_.cols(); }
  int rows() const { return field_.rows(); }
  double cell_size() const { return field_.cell_size(); }
  double width() const { return field_.width(); }
  double depth() const { return field_.depth(); }
  const CourseParams& course() const { return field_.course(); }

  // Cell index (row-major, row 0 south) at a point, -1 outside the course.
  int cell_at(double x, double y) const { return field_.cell_at(x, y); }
  const TerrainKind& kind_of_cell(int cell) const { return field_.kind(field_.type_of_cell(cell)); }
  // Kind at a point; outside the course the nearest border cell.
  const TerrainKind& kind_at(double x, double y) const { return field_.kind(field_.type_at(x, y)); }
  SurfaceProps surface_at(double x, double y) const { return field_.at(x, y); }
  // Surface height (bilinear in the heightfield); 0 outside the course.
  double height_at(double x, double y) const;
  // The wheel's contact: the surface point nearest the centre (cx, cy, cz) of a wheel of radius
  // r, with the normal there. One contact per wheel however rough the ground: MuJoCo's
  // sphere-heightfield collision returns one per touched triangle, and as their number changes
  // while the wheel rolls the contact stiffness jumps (a jerk even on flat ground). Outside the
  // course: the catch plane at kCatchZ.
  GroundContact wheel_contact(double cx, double cy, double cz, double r) const;
  static constexpr double kCatchZ = -0.3;
  // Texture colour seen from above at (x, y) with the scene's light at time t.
  Rgb color_at(double x, double y, double t) const;

  // Heightfield of a cell: hfield_n() x hfield_n() samples (row 0 south), normalised to 0..1 of
  // hfield_range(cell) above hfield_base(cell).
  const std::vector<float>& hfield(int cell) const {
    return hfields_[static_cast<std::size_t>(cell)];
  }
  int hfield_n() const { return hn_; }
  double hfield_base(int cell) const { return hbase_[static_cast<std::size_t>(cell)]; }
  double hfield_range(int cell) const { return hrange_[static_cast<std::size_t>(cell)]; }
  double sun_elevation() const { return sun_el_; }  // rad
  double sun_azimuth() const { return sun_az_; }    // rad, from east, counter-clockwise

 private:
  double sample(const std::vector<float>& h, int cell, double x, double y) const;
  // Height and its gradient (bilinear) at (x, y) inside `cell`.
  double surface(int cell, double x, double y, double& hx, double& hy) const;
  double stone_height_at(double x, double y) const;  // stones only, m
  double light(double x, double y, double t) const;
  double shade(double x, double y) const;  // sun on the relief, 1 on flat ground at 50°

  TerrainField field_;
  const Palette* palette_ = nullptr;
  std::uint64_t seed_;
  int hn_ = 0;
  std::vector<std::vector<float>> hfields_, stones_;  // stones_: metres, empty if none
  std::vector<double> hbase_, hrange_;
  double sun_el_ = 0.8, sun_az_ = 0;
};

}  // namespace cahsor::sim
