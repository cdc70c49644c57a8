#pragma once
// `hunter-sim world`: writes what a world is, without driving it, for tools/sim/check_world.py
// and for anyone who wants to look: the ground truth on a grid, and camera views at random poses
// on every terrain type with the truth under what they show.
//   OUT/world.txt   set, seed, season, sun, light, layout rows, start, waypoints
//   OUT/field.csv   x, y and every SurfaceProps field, plus the surface height, every `grid` m
//   OUT/views.csv   one row per view: pose, type, and the mean / sd of the properties over the
//                   ground seen by image rows [crop_row, height) (the near ground, within
//                   about 1.5 m), with the share of it on the view's own type
//   OUT/views/NNNN.ppm  the view (binary PPM, the camera's resolution), as the camera renders it

#include <string>

#include "cahsor/sim/config.hpp"
#include "cahsor/sim/simulation.hpp"

namespace cahsor::sim {

struct ProbeOptions {
  std::string out;
  double grid = 0.25;       // m between field samples
  int views_per_type = 60;  // camera views per terrain type present
};

// Throws std::runtime_error when OUT cannot be written.
void write_world_probe(const SimConfig& cfg, const ProbeOptions& p);

}  // namespace cahsor::sim
