// The world as a learning problem: terrain properties vary continuously inside a type over their
// documented ranges, the camera shows them, the IMU feels the surface, the labels follow the
// property, and the world sets keep held-out worlds out of training. Deterministic per seed;
// the assertions compare physical quantities, never wall time.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <fstream>
#include <numeric>
#include <vector>

#include "cahsor/sim/drivers.hpp"
#include "cahsor/sim/runner.hpp"
#include "cahsor/sim/sensors.hpp"
#include "cahsor/sim/simulation.hpp"
#include "cahsor/sim/worlds.hpp"

using namespace cahsor::sim;

namespace {

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  return sab / std::sqrt(saa * sbb);
}

using Getter = double (*)(const SurfaceProps&);
struct Prop {
  const char* name;
  Getter get;
  Range TerrainKind::*range;
};
const Prop kProps[] = {
    {"friction", [](const SurfaceProps& p) { return p.friction; }, &TerrainKind::friction},
    {"rolling_resistance", [](const SurfaceProps& p) { return p.rolling_resistance; },
     &TerrainKind::rolling_resistance},
    {"roughness_rms", [](const SurfaceProps& p) { return p.roughness_rms; },
     &TerrainKind::roughness_rms},
    {"roughness_wavelength", [](const SurfaceProps& p) { return p.roughness_wavelength; },
     &TerrainKind::roughness_wavelength},
    {"contact_timeconst", [](const SurfaceProps& p) { return p.contact_timeconst; },
     &TerrainKind::contact_timeconst},
    {"contact_dampratio", [](const SurfaceProps& p) { return p.contact_dampratio; },
     &TerrainKind::contact_dampratio},
    {"stone_height", [](const SurfaceProps& p) { return p.stone_height; },
     &TerrainKind::stone_height},
    {"stone_spacing", [](const SurfaceProps& p) { return p.stone_spacing; },
     &TerrainKind::stone_spacing},
};

SimConfig strips(std::uint64_t seed, double x, double y) {
  SimConfig c = load_default_config(seed, default_config_dir() + "/course_strips.yaml");
  c.course.start = {x, y, 0.0};
  return c;
}

struct Drive {
  std::vector<double> t, az, sliding, mu;
  int unloaded = 0, ticks = 0;  // ticks (after t0) with a wheel carrying no load
};

// Runs `driver` from the config's start for `seconds`; records from t0 on.
Drive drive(const SimConfig& cfg, Driver& driver, double seconds, double t0) {
  Simulation sim(cfg);
  sim.ecu().enable_can_mode(0);
  Drive d;
  while (sim.t() < seconds) {
    const DriveCommand c = driver.command(sim.world().state(), sim.t());
    sim.ecu().command(c.speed, c.steer, sim.t());
    sim.tick();
    const TruthState& s = sim.world().state();
    if (sim.t() < t0) continue;
    d.t.push_back(sim.t());
    d.az.push_back(s.accel.z);
    d.sliding.push_back(sim.metrics().sliding);
    d.mu.push_back(s.centre_surface.friction);
    ++d.ticks;
    if (*std::min_element(s.wheel_load.begin(), s.wheel_load.end()) <= 0) ++d.unloaded;
  }
  return d;
}

// Power of a signal (mean removed) between f0 and f1 Hz, from its DFT.
double band_power(const std::vector<double>& x, double rate, double f0, double f1) {
  const std::size_t n = x.size();
  const double mean = std::accumulate(x.begin(), x.end(), 0.0) / static_cast<double>(n);
  double p = 0;
  for (std::size_t k = 1; k < n / 2; ++k) {
    const double f = static_cast<double>(k) * rate / static_cast<double>(n);
    if (f < f0 || f >= f1) continue;
    std::complex<double> s = 0;
    for (std::size_t i = 0; i < n; ++i)
      s += (x[i] - mean) *
           std::polar(1.0, -2.0 * M_PI * static_cast<double>(k * i) / static_cast<double>(n));
    p += 2.0 * std::norm(s) / (static_cast<double>(n) * static_cast<double>(n));
  }
  return p;
}

}  // namespace

TEST_CASE("sim terrain: inside each type every property varies continuously over its range",
          "[sim]") {
  for (std::uint64_t seed : {1u, 2u}) {
    const SimConfig c = load_world_config("train", seed);
    const TerrainField f(c.course, seed);
    for (int t = 0; t < kTerrainTypes; ++t) {
      const auto type = static_cast<TerrainType>(t);
      const TerrainKind& k = f.kind(type);
      for (const Prop& prop : kProps) {
        const Range r = k.*prop.range;
        if (std::string(prop.name).rfind("stone", 0) == 0 && k.stone_height.hi <= 0) continue;
        std::vector<double> v;
        // Largest change over 5 cm and over 1 cm inside a cell: a jump is as large over 1 cm as
        // over 5 cm; a continuous field changes about 5 times less.
        double step5 = 0, step1 = 0;
        for (double y = 0.25; y < f.depth(); y += 0.5) {
          for (double x = 0.25; x < f.width(); x += 0.5) {
            if (f.type_at(x, y) != type) continue;
            const double a = prop.get(f.at(x, y));
            v.push_back(a);
            if (f.cell_at(x + 0.05, y) != f.cell_at(x, y)) continue;
            step5 = std::max(step5, std::abs(prop.get(f.at(x + 0.05, y)) - a));
            step1 = std::max(step1, std::abs(prop.get(f.at(x + 0.01, y)) - a));
          }
        }
        if (v.empty()) continue;
        INFO("seed " << seed << " " << terrain_name(type) << "." << prop.name << " range " << r.lo
                     << ".." << r.hi << ", largest step over 5 cm " << step5 << ", over 1 cm "
                     << step1);
        CHECK(*std::min_element(v.begin(), v.end()) >= r.lo - 1e-9);
        CHECK(*std::max_element(v.begin(), v.end()) <= r.hi + 1e-9);
        if (r.hi > r.lo) {
          // Spread over the range, not stuck in the middle, and continuous.
          CHECK(percentile(v, 0.95) - percentile(v, 0.05) > 0.5 * (r.hi - r.lo));
          CHECK(step1 < 0.4 * step5);
        } else {
          CHECK(percentile(v, 0.5) == Approx(r.lo));
        }
      }
    }
  }
}

TEST_CASE("sim terrain: the truth is a pure function of world, seed and point", "[sim]") {
  const SimConfig c = load_world_config("train", 3);
  const TerrainField cached(c.course, 3);
  const SimConfig other = load_world_config("train", 4);
  int differs = 0;
  for (int i = 0; i < 200; ++i) {
    // Inside the course and out (beyond the cache of latent nodes).
    const double x = -5.0 + 0.37 * i, y = -3.0 + 0.29 * i;
    const SurfaceProps a = surface_at(c.course, 3, x, y), b = cached.at(x, y);
    CHECK(a.friction == b.friction);
    CHECK(a.roughness_rms == b.roughness_rms);
    CHECK(a.stone_height == b.stone_height);
    CHECK(a.wetness == b.wetness);
    CHECK(surface_at(c.course, 3, x, y).friction == a.friction);
    differs += surface_at(other.course, 4, x, y).density != a.density ? 1 : 0;
  }
  CHECK(differs > 190);
  // The same seed in another set is another world.
  CourseParams same_layout = c.course;
  same_layout.world_salt = world_salt("val");
  CHECK(surface_at(same_layout, 3, 10.3, 10.7).density !=
        surface_at(c.course, 3, 10.3, 10.7).density);
}

TEST_CASE("sim camera: inside grass and pavement the image follows friction", "[sim]") {
  const SimConfig c = load_world_config("train", 1);
  const Terrain terrain(c.course, 1);
  const Camera cam(c.sensors.camera, terrain);
  const CameraParams& cp = c.sensors.camera;
  const int crop = cp.height * 2 / 5;
  for (const TerrainType type : {TerrainType::kGrass, TerrainType::kPavement}) {
    std::vector<double> mu, bright, warm, dark;
    const TerrainField& f = terrain.field();
    for (int k = 0; k < 400 && mu.size() < 40; ++k) {
      const auto h = static_cast<std::uint64_t>(k) * 4;
      const double x = 1 + (f.width() - 2) * unit_hash(h + 1);
      const double y = 1 + (f.depth() - 2) * unit_hash(h + 2);
      TruthState s;
      const double yaw = 2 * M_PI * unit_hash(h + 3);
      s.pos = {x, y, 0.13};
      s.quat = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
      // The near ground this view shows, and whether it is all of the type.
      double m = 0;
      int n = 0, same = 0;
      for (int v = crop; v < cp.height; v += 6) {
        for (int u = 3; u < cp.width; u += 6) {
          const auto g = cam.ground_point(s, u, v);
          if (!g) continue;
          const SurfaceProps p = f.at((*g)[0], (*g)[1]);
          same += p.type == type ? 1 : 0;
          m += p.friction;
          ++n;
        }
      }
      if (same < n) continue;
      const Image im = cam.render(s, 10.0);
      double b = 0, w = 0, d = 0;
      int px = 0;
      for (int v = crop; v < cp.height; ++v) {
        for (int u = 0; u < cp.width; ++u, ++px) {
          const std::uint8_t* q = &im.bgr[static_cast<std::size_t>((v * cp.width + u) * 3)];
          const double l = (q[0] + q[1] + q[2]) / (3 * 255.0);
          b += l;
          w += (q[2] - q[0]) / 255.0;
          d += l < 0.25 ? 1 : 0;
        }
      }
      mu.push_back(m / n);
      bright.push_back(b / px);
      warm.push_back(w / px);
      dark.push_back(d / px);
    }
    INFO(terrain_name(type) << ": " << mu.size() << " views, r(mu, brightness) "
                            << pearson(mu, bright) << " r(mu, red-blue) " << pearson(mu, warm)
                            << " r(mu, dark share) " << pearson(mu, dark));
    REQUIRE(mu.size() >= 30);
    // A per-type lookup would predict one value; friction spreads inside the type ...
    CHECK(percentile(mu, 0.9) - percentile(mu, 0.1) > 0.1);
    // ... and the image shows it: wet grass is darker and greener (dry grass straw-coloured);
    // wet pavement patches are dark.
    if (type == TerrainType::kGrass) {
      CHECK(pearson(mu, warm) > 0.6);
      CHECK(pearson(mu, bright) > 0.5);
    } else {
      CHECK(pearson(mu, dark) < -0.4);
    }
  }
}

TEST_CASE("sim rocks: the heightfield's stones follow the truth's stone height and spacing",
          "[sim]") {
  const SimConfig c = load_world_config("train", 2);
  const Terrain terrain(c.course, 2);
  const TerrainField& f = terrain.field();
  std::vector<double> truth_h, seen_h, truth_density, seen_density;
  std::vector<Stone> stones;
  for (int cell = 0; cell < f.rows() * f.cols(); ++cell) {
    const auto s = f.stones(cell);
    stones.insert(stones.end(), s.begin(), s.end());
  }
  for (int cell = 0; cell < f.rows() * f.cols(); ++cell) {
    if (f.type_of_cell(cell) != TerrainType::kRocks) continue;
    const double x0 = (cell % f.cols()) * f.cell_size(), y0 = (cell / f.cols()) * f.cell_size();
    for (double y = y0 + 2; y < y0 + f.cell_size() - 2; y += 2) {
      for (double x = x0 + 2; x < x0 + f.cell_size() - 2; x += 2) {
        // The highest point within 1.5 m and the stones within 1.5 m.
        double top = 0;
        for (double dy = -1.5; dy <= 1.5; dy += 0.05) {
          for (double dx = -1.5; dx <= 1.5; dx += 0.05)
            top = std::max(top, terrain.height_at(x + dx, y + dy));
        }
        int n = 0;
        for (const Stone& s : stones)
          n += std::hypot(s.x - x, s.y - y) < 1.5 ? 1 : 0;
        const SurfaceProps p = f.at(x, y);
        truth_h.push_back(p.stone_height);
        seen_h.push_back(top);
        truth_density.push_back(1.0 / (p.stone_spacing * p.stone_spacing));
        seen_density.push_back(n / (M_PI * 1.5 * 1.5));
      }
    }
  }
  INFO(truth_h.size() << " points: r(stone height, highest point) " << pearson(truth_h, seen_h)
                      << " r(1/spacing^2, stones per m^2) "
                      << pearson(truth_density, seen_density));
  REQUIRE(truth_h.size() > 50);
  CHECK(pearson(truth_h, seen_h) > 0.6);
  CHECK(pearson(truth_density, seen_density) > 0.6);
}

TEST_CASE("sim imu: straight at the same speed, pavement and grass shake the IMU differently",
          "[sim]") {
  // course_strips.yaml: pavement y 0..12, grass 12..24. 3 m/s along x for 8 s, from t = 2 s.
  auto run = [](double y, bool flat_pavement = false) {
    SimConfig c = strips(1, 2, y);
    if (flat_pavement)
      c.course.terrain.kinds[static_cast<std::size_t>(TerrainType::kPavement)].roughness_rms = {0,
                                                                                                0};
    LineDriver d(3.0, c.vehicle);
    return drive(c, d, 10.0, 2.0).az;
  };
  const auto pave = run(6), grass = run(18), flat = run(6, true);
  const double lo_p = band_power(pave, 200, 0.5, 8), hi_p = band_power(pave, 200, 8, 32);
  const double lo_g = band_power(grass, 200, 0.5, 8), hi_g = band_power(grass, 200, 8, 32);
  const double flat_p = band_power(flat, 200, 0.5, 32);
  INFO("acc z power 0.5-8 / 8-32 Hz: pavement " << lo_p << " / " << hi_p << ", grass " << lo_g
                                                << " / " << hi_g << ", flat pavement " << flat_p);
  // The micro-roughness is felt: a flat heightfield gives (almost) nothing.
  CHECK(lo_p + hi_p > 20 * flat_p);
  // Grass (rougher, softer) shakes more, and its spectrum leans to lower frequencies (the stiff
  // pavement contact passes more of the fine texture).
  CHECK(lo_g + hi_g > 3 * (lo_p + hi_p));
  CHECK(hi_p / lo_p > 1.5 * (hi_g / lo_g));
}

TEST_CASE("sim contact: the wheels stay on pavement and grass at full speed (no bouncing)",
          "[sim]") {
  for (const double y : {6.0, 18.0}) {
    SimConfig c = strips(2, 2, y);
    LineDriver d(4.8, c.vehicle);
    const Drive r = drive(c, d, 8.0, 1.0);
    INFO("y " << y << ": " << r.unloaded << " of " << r.ticks << " ticks with a wheel unloaded");
    CHECK(r.unloaded * 100 < r.ticks);
  }
}

TEST_CASE("sim labels: inside grass, the same full-lock turn slides more where friction is lower",
          "[sim]") {
  // The grass points of the strips (seeds 1..3) where the turn's circle (3..8 m ahead, 1 m right
  // .. 4 m left) has the lowest and the highest mean friction.
  struct Spot {
    std::uint64_t seed;
    double x, y, mu;
  };
  Spot lo{0, 0, 0, 9}, hi{0, 0, 0, -1};
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const SimConfig c = strips(seed, 2, 18);
    const TerrainField f(c.course, seed);
    for (double x = 4; x < 60; x += 2) {
      for (double y = 16; y <= 19; y += 1) {
        double m = 0;
        int n = 0;
        for (double dx = 3; dx <= 8; dx += 0.5) {
          for (double dy = -1; dy <= 4; dy += 0.5, ++n)
            m += f.at(x + dx, y + dy).friction;
        }
        m /= n;
        if (m < lo.mu) lo = {seed, x, y, m};
        if (m > hi.mu) hi = {seed, x, y, m};
      }
    }
  }
  auto slide = [](const Spot& s) {
    ManeuverDriver d(ManeuverDriver::parse("2.0:3.0:0,3.0:3.0:0.4"));
    const Drive r = drive(strips(s.seed, s.x, s.y), d, 5.0, 2.5);
    return std::accumulate(r.sliding.begin(), r.sliding.end(), 0.0) /
           static_cast<double>(r.sliding.size());
  };
  const double s_lo = slide(lo), s_hi = slide(hi);
  INFO("mu " << lo.mu << ": sliding " << s_lo << "; mu " << hi.mu << ": sliding " << s_hi);
  REQUIRE(hi.mu - lo.mu > 0.1);
  CHECK(s_lo > 1.15 * s_hi);
}

TEST_CASE("sim worlds: the sets are disjoint and a seed outside its set is refused", "[sim]") {
  const WorldSets w = load_worlds(default_worlds_path());
  const std::vector<std::string> names = {"train", "val", "heldout_location"};
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t j = i + 1; j < names.size(); ++j) {
      for (const auto s : w.set(names[i]).seeds) {
        INFO(names[i] << " seed " << s << " in " << names[j]);
        CHECK_FALSE(w.set(names[j]).has(s));
      }
    }
  }
  const CourseParams base = load_course(w.base_course);
  for (const auto s : w.set("heldout_location").seeds) {
    CHECK_THROWS_AS(world_course(w, "train", s, base), ConfigError);
    // The training collection command never builds a held-out world.
    RunOptions o;
    o.mode = "collect";
    o.seed = s;
    CHECK_THROWS_WITH(run_config(o), Catch::Contains("not in world set 'train'"));
  }
  // collect without a world: a training world; with a course file: refused.
  RunOptions o;
  o.mode = "collect";
  o.seed = 2;
  CHECK(run_config(o).course.world_set == "train");
  o.course = default_config_dir() + "/course_loop.yaml";
  CHECK_THROWS_WITH(run_config(o), Catch::Contains("not --course"));
  // A file whose sets overlap is refused, naming both.
  const std::string p = std::string(CAHSOR_BINARY_DIR) + "/sim_worlds_overlap.yaml";
  std::ofstream(p) << "base_course: " << default_config_dir() << "/course_loop.yaml\n"
                   << "styles:\n  a: {mix: {pavement: 1}}\n"
                   << "sets:\n  train: {style: a, seeds: [1, 2]}\n"
                   << "  heldout_location: {style: a, seeds: [2, 3]}\n";
  CHECK_THROWS_WITH(load_worlds(p), Catch::Contains("seed 2 is also in set 'train'") &&
                                        Catch::Contains("heldout_location"));
}

TEST_CASE("sim worlds: a world is a pure function of (set, seed); new locations look different",
          "[sim]") {
  const WorldSets w = load_worlds(default_worlds_path());
  const CourseParams base = load_course(w.base_course);
  const CourseParams a = world_course(w, "train", 5, base), b = world_course(w, "train", 5, base);
  CHECK(a.rows == b.rows);
  CHECK(a.start == b.start);
  CHECK(a.waypoints == b.waypoints);
  int same_layout = 0;
  for (const auto s : w.set("train").seeds)
    same_layout += world_course(w, "train", s, base).rows == a.rows ? 1 : 0;
  CHECK(same_layout == 1);
  double train_sun_min = 90, heldout_sun_max = 0;
  for (const auto& set : {"train", "val", "heldout_location"}) {
    for (const auto s : w.set(set).seeds) {
      const CourseParams c = world_course(w, set, s, base);
      const TerrainField t(c, s, false);
      const bool heldout = std::string(set) == "heldout_location";
      INFO(set << " seed " << s);
      CHECK(c.world_set == set);
      CHECK(c.season == (heldout ? "autumn" : "spring"));
      const double el = t.sun_elevation() * 180 / M_PI;
      if (heldout)
        heldout_sun_max = std::max(heldout_sun_max, el);
      else
        train_sun_min = std::min(train_sun_min, el);
      // Every type present; the start on training terrain; the waypoint loop crosses every type.
      std::vector<bool> seen(kTerrainTypes, false);
      const auto& wp = c.waypoints;
      for (std::size_t i = 0; i < wp.size(); ++i) {
        const auto& p = wp[i];
        const auto& q = wp[(i + 1) % wp.size()];
        for (double f = 0; f <= 1.0; f += 0.01)
          seen[static_cast<std::size_t>(
              t.type_at(p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1])))] = true;
      }
      for (int k = 0; k < kTerrainTypes; ++k)
        CHECK(seen[static_cast<std::size_t>(k)]);
      CHECK(t.kind(t.type_at(c.start[0], c.start[1])).training);
    }
  }
  CHECK(heldout_sun_max < train_sun_min);  // per style: 12-28 vs 35-65 degrees
  CHECK(world_course(w, "heldout_location", 901, base).cell_size != a.cell_size);
}
