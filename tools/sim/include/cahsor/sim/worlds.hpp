#pragma once
// World sets (config/sim/worlds.yaml): which worlds are for training, for model selection and
// held out as new locations, and the generator that turns (set, seed) into a course: a layout of
// terrain cells, the start, a loop of waypoints over every terrain, the season and the light.
// Pure: the same (set, seed) gives the same world; a seed outside its set is refused.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cahsor/sim/config.hpp"

namespace cahsor::sim {

struct WorldStyle {
  std::string name;
  std::string season = "spring";
  Range sun_elevation_deg{35, 65};
  double light_min = 0.8, light_max = 1.15;
  double cell_size = 12.0;
  int cols = 5, rows = 4;
  std::array<double, kTerrainTypes> mix{};  // share of cells per type (indexed by TerrainType)
};

struct WorldSet {
  std::string name, style;
  std::vector<std::uint64_t> seeds;
  bool has(std::uint64_t seed) const;
};

struct WorldSets {
  std::string path;         // the file they came from
  std::string base_course;  // course file for physics, resolution and origin (path resolved)
  std::vector<WorldStyle> styles;
  std::vector<WorldSet> sets;
  const WorldSet& set(const std::string& name) const;  // ConfigError naming the known sets
  const WorldStyle& style(const std::string& name) const;
};

// Throws ConfigError naming the file and key; also when two sets share a seed.
WorldSets load_worlds(const std::string& path);
std::string default_worlds_path();

// The course of world (set, seed): `base`'s physics step, resolution, origin and terrain physics,
// the style's season, light and grid, and a layout generated from the seed. Throws ConfigError
// when the seed is not in the set.
CourseParams world_course(const WorldSets& worlds, const std::string& set, std::uint64_t seed,
                          const CourseParams& base);

// Stable 64-bit hash of a set name (FNV-1a): the salt of its worlds' fields.
std::uint64_t world_salt(const std::string& set);

}  // namespace cahsor::sim
