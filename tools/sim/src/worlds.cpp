#include "cahsor/sim/worlds.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "cahsor/sim/noise.hpp"
#include "yaml_reader.hpp"

namespace cahsor::sim {

using yaml::check_positive;
using yaml::load_file;
using yaml::Reader;

namespace {

constexpr char kLegend[kTerrainTypes] = {'P', 'G', 'R', 'X', 'M'};

std::string dir_of(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

}  // namespace

std::string default_worlds_path() {
  return default_config_dir() + "/worlds.yaml";
}

bool WorldSet::has(std::uint64_t seed) const {
  return std::find(seeds.begin(), seeds.end(), seed) != seeds.end();
}

const WorldSet& WorldSets::set(const std::string& name) const {
  for (const auto& s : sets) {
    if (s.name == name) return s;
  }
  std::string known;
  for (const auto& s : sets)
    known += (known.empty() ? "" : ", ") + s.name;
  throw ConfigError(path + ": no world set '" + name + "' (" + known + ")");
}

const WorldStyle& WorldSets::style(const std::string& name) const {
  for (const auto& s : styles) {
    if (s.name == name) return s;
  }
  throw ConfigError(path + ": no style '" + name + "'");
}

std::uint64_t world_salt(const std::string& set) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  for (const unsigned char c : set) {
    h ^= c;
    h *= 0x100000001B3ull;
  }
  return h;
}

WorldSets load_worlds(const std::string& path) {
  WorldSets w;
  w.path = path;
  const YAML::Node root = load_file(path);
  Reader top(root, path);
  std::string base;
  top.get("base_course", base);
  const YAML::Node styles = top.child("styles");
  const YAML::Node sets = top.child("sets");
  top.finish();
  if (base.empty()) throw ConfigError(path + ": base_course: missing");
  w.base_course = base[0] == '/' ? base : dir_of(path) + "/" + base;
  if (!styles || !styles.IsMap()) throw ConfigError(path + ": styles: expected a map");
  for (const auto& kv : styles) {
    WorldStyle st;
    st.name = kv.first.as<std::string>();
    const std::string where = path + ": styles." + st.name;
    Reader r(kv.second, where);
    r.get("season", st.season);
    r.get_range("sun_elevation_deg", st.sun_elevation_deg);
    Range light{st.light_min, st.light_max};
    r.get_range("light", light);
    st.light_min = light.lo;
    st.light_max = light.hi;
    r.get("cell_size", st.cell_size);
    std::array<int, 2> grid{st.cols, st.rows};
    r.get_array("grid", grid);
    st.cols = grid[0];
    st.rows = grid[1];
    const YAML::Node mix = r.child("mix");
    r.finish();
    check_positive(st.cell_size, where + ".cell_size");
    if (st.cols < 3 || st.rows < 3) throw ConfigError(where + ".grid: at least 3 x 3 cells");
    if (!mix || !mix.IsMap()) throw ConfigError(where + ".mix: expected a map");
    for (const auto& m : mix) {
      const auto t = terrain_from_name(m.first.as<std::string>(), where + ".mix");
      try {
        st.mix[static_cast<std::size_t>(t)] = m.second.as<double>();
      } catch (const YAML::Exception& e) {
        throw ConfigError(where + ".mix." + m.first.as<std::string>() + ": " + e.msg);
      }
    }
    if (std::accumulate(st.mix.begin(), st.mix.end(), 0.0) <= 0)
      throw ConfigError(where + ".mix: all zero");
    w.styles.push_back(st);
  }
  if (!sets || !sets.IsMap()) throw ConfigError(path + ": sets: expected a map");
  for (const auto& kv : sets) {
    WorldSet s;
    s.name = kv.first.as<std::string>();
    const std::string where = path + ": sets." + s.name;
    Reader r(kv.second, where);
    r.get("style", s.style);
    r.get("seeds", s.seeds);
    r.finish();
    w.style(s.style);  // must exist
    if (s.seeds.empty()) throw ConfigError(where + ".seeds: empty");
    for (const auto& other : w.sets) {
      for (const auto seed : s.seeds) {
        if (other.has(seed)) {
          throw ConfigError(where + ".seeds: seed " + std::to_string(seed) + " is also in set '" +
                            other.name + "' (sets must be disjoint)");
        }
      }
    }
    w.sets.push_back(s);
  }
  return w;
}

namespace {

// Cell types: each type its share of the cells (at least one of every type with a share),
// placed in an order shuffled by the seed.
std::vector<TerrainType> layout(const WorldStyle& st, std::uint64_t h) {
  const int n = st.cols * st.rows;
  const double total = std::accumulate(st.mix.begin(), st.mix.end(), 0.0);
  std::array<int, kTerrainTypes> count{};
  int sum = 0;
  for (int t = 0; t < kTerrainTypes; ++t) {
    const double share = st.mix[static_cast<std::size_t>(t)] / total;
    count[static_cast<std::size_t>(t)] =
        share > 0 ? std::max(1, static_cast<int>(std::lround(share * n))) : 0;
    sum += count[static_cast<std::size_t>(t)];
  }
  // Rounding: take from / give to the commonest type.
  while (sum != n) {
    const auto big =
        static_cast<std::size_t>(std::max_element(count.begin(), count.end()) - count.begin());
    count[big] += sum > n ? -1 : 1;
    sum += sum > n ? -1 : 1;
  }
  std::vector<TerrainType> cells;
  for (int t = 0; t < kTerrainTypes; ++t)
    cells.insert(cells.end(), static_cast<std::size_t>(count[static_cast<std::size_t>(t)]),
                 static_cast<TerrainType>(t));
  for (int i = n - 1; i > 0; --i) {  // Fisher-Yates on hashes: the same on every platform
    const auto j = static_cast<std::size_t>(hash64(h ^ static_cast<std::uint64_t>(i)) %
                                            static_cast<std::uint64_t>(i + 1));
    std::swap(cells[static_cast<std::size_t>(i)], cells[j]);
  }
  return cells;
}

}  // namespace

CourseParams world_course(const WorldSets& worlds, const std::string& set_name, std::uint64_t seed,
                          const CourseParams& base) {
  const WorldSet& set = worlds.set(set_name);
  if (!set.has(seed)) {
    std::string list;
    for (const auto s : set.seeds)  // (`literal + std::string&&` trips GCC 12's -Wrestrict)
      list.append(list.empty() ? "" : " ").append(std::to_string(s));
    throw ConfigError(worlds.path + ": seed " + std::to_string(seed) + " is not in world set '" +
                      set_name + "' (seeds: " + list + ")");
  }
  const WorldStyle& st = worlds.style(set.style);
  CourseParams c = base;
  c.world_set = set_name;
  c.world_salt = world_salt(set_name);
  c.season = st.season;
  c.terrain.palette(c.season, worlds.path + ": styles." + st.name + ".season");
  c.sun_elevation_deg = st.sun_elevation_deg;
  c.light_min = st.light_min;
  c.light_max = st.light_max;
  c.cell_size = st.cell_size;
  const std::uint64_t h = hash64(seed ^ c.world_salt ^ 0x1A70ull);
  const std::vector<TerrainType> cells = layout(st, h);
  c.legend.clear();
  for (int t = 0; t < kTerrainTypes; ++t)
    c.legend.emplace_back(kLegend[t], static_cast<TerrainType>(t));
  c.rows.assign(static_cast<std::size_t>(st.rows),
                std::string(static_cast<std::size_t>(st.cols), ' '));
  for (int i = 0; i < st.rows * st.cols; ++i) {
    c.rows[static_cast<std::size_t>(i / st.cols)][static_cast<std::size_t>(i % st.cols)] =
        kLegend[static_cast<int>(cells[static_cast<std::size_t>(i)])];
  }
  // Cell centres by distance from the middle of the world.
  const double cx = st.cols * st.cell_size / 2, cy = st.rows * st.cell_size / 2;
  auto centre = [&](int i) {
    return std::array<double, 2>{(i % st.cols + 0.5) * st.cell_size,
                                 (i / st.cols + 0.5) * st.cell_size};
  };
  std::vector<int> order(cells.size());
  std::iota(order.begin(), order.end(), 0);
  auto dist = [&](int i) { return std::hypot(centre(i)[0] - cx, centre(i)[1] - cy); };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return dist(a) < dist(b); });
  // Start: the training cell nearest the middle (pavement first), at its centre.
  int start = -1;
  for (const TerrainType want :
       {TerrainType::kPavement, TerrainType::kGrass, TerrainType::kRocks}) {
    for (const int i : order) {
      if (start < 0 && cells[static_cast<std::size_t>(i)] == want) start = i;
    }
  }
  c.start = {centre(start)[0], centre(start)[1], 2.0 * M_PI * unit_hash(h ^ 0x57A7ull) - M_PI};
  // Waypoints: the outermost cell of every type, and a second of pavement and grass, in order
  // of angle around the middle: a loop that crosses every terrain.
  std::vector<int> wp;
  for (int t = 0; t < kTerrainTypes; ++t) {
    int taken = 0;
    const int want = (t == 0 || t == 1) ? 2 : 1;
    for (auto it = order.rbegin(); it != order.rend() && taken < want; ++it) {
      if (cells[static_cast<std::size_t>(*it)] == static_cast<TerrainType>(t)) {
        wp.push_back(*it);
        ++taken;
      }
    }
  }
  auto angle = [&](int i) { return std::atan2(centre(i)[1] - cy, centre(i)[0] - cx); };
  std::stable_sort(wp.begin(), wp.end(), [&](int a, int b) { return angle(a) < angle(b); });
  c.waypoints.clear();
  for (const int i : wp)
    c.waypoints.push_back(centre(i));
  return c;
}

}  // namespace cahsor::sim
