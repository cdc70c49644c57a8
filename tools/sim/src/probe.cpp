#include "cahsor/sim/probe.hpp"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "cahsor/sim/sensors.hpp"

namespace cahsor::sim {

namespace {

void mkdir_p(const std::string& d) {
  std::string cur;
  for (std::size_t i = 0; i <= d.size(); ++i) {
    if (i == d.size() || d[i] == '/') {
      if (!cur.empty() && mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST)
        throw std::runtime_error(cur + ": cannot create directory");
    }
    if (i < d.size()) cur += d[i];
  }
}

std::ofstream open_out(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot write");
  return f;
}

void write_ppm(const std::string& path, const Image& im) {
  std::ofstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot write");
  f << "P6\n" << im.width << ' ' << im.height << "\n255\n";
  for (std::size_t i = 0; i < im.bgr.size(); i += 3) {
    const char rgb[3] = {static_cast<char>(im.bgr[i + 2]), static_cast<char>(im.bgr[i + 1]),
                         static_cast<char>(im.bgr[i])};
    f.write(rgb, 3);
  }
}

// The fields written per point, in this order.
const char* const kFields =
    "friction,rolling_resistance,roughness_rms,roughness_wavelength,contact_timeconst,"
    "contact_dampratio,stone_height,stone_spacing,wetness,density,dust";
std::array<double, 11> values(const SurfaceProps& p) {
  return {p.friction,
          p.rolling_resistance,
          p.roughness_rms,
          p.roughness_wavelength,
          p.contact_timeconst,
          p.contact_dampratio,
          p.stone_height,
          p.stone_spacing,
          p.wetness,
          p.density,
          p.dust};
}

}  // namespace

void write_world_probe(const SimConfig& cfg, const ProbeOptions& po) {
  mkdir_p(po.out + "/views");
  const Terrain terrain(cfg.course, cfg.seed);
  const TerrainField& f = terrain.field();
  {
    auto w = open_out(po.out + "/world.txt");
    const CourseParams& c = cfg.course;
    w << "set " << (c.world_set.empty() ? "-" : c.world_set) << "\nseed " << cfg.seed << "\nseason "
      << c.season << "\nsun_elevation_deg " << terrain.sun_elevation() * 180 / M_PI
      << "\nsun_azimuth_deg " << terrain.sun_azimuth() * 180 / M_PI << "\nlight " << c.light_min
      << ' ' << c.light_max << "\ncell_size " << c.cell_size << "\nstart " << c.start[0] << ' '
      << c.start[1] << ' ' << c.start[2] << "\n";
    for (std::size_t r = c.rows.size(); r-- > 0;)
      w << "row " << r << ' ' << c.rows[r] << "\n";  // north first, as on a map
    for (const auto& p : c.waypoints)
      w << "waypoint " << p[0] << ' ' << p[1] << "\n";
  }
  {
    auto o = open_out(po.out + "/field.csv");
    o << "x,y,terrain,training," << kFields << ",height\n";
    char line[512];
    for (double y = po.grid / 2; y < f.depth(); y += po.grid) {
      for (double x = po.grid / 2; x < f.width(); x += po.grid) {
        const SurfaceProps p = f.at(x, y);
        const auto v = values(p);
        std::snprintf(
            line, sizeof line,
            "%.3f,%.3f,%s,%d,%.4f,%.4f,%.6f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f\n", x, y,
            terrain_name(p.type), p.training ? 1 : 0, v[0], v[1], v[2], v[3], v[4], v[5], v[6],
            v[7], v[8], v[9], v[10], terrain.height_at(x, y));
        o << line;
      }
    }
  }
  // Views: poses inside cells of each type, at least 1 m from the border, facing into the cell.
  const Camera cam(cfg.sensors.camera, terrain);
  const CameraParams& cp = cfg.sensors.camera;
  const int crop_row = cp.height * 2 / 5;
  auto o = open_out(po.out + "/views.csv");
  o << "view,x,y,yaw,terrain,training,crop_row,same_type";
  for (const char* stat : {"mean", "sd"}) {
    std::string fields = kFields;
    for (std::size_t a = 0, b; a < fields.size(); a = b + 1) {
      b = fields.find(',', a);
      if (b == std::string::npos) b = fields.size();
      o << ',' << fields.substr(a, b - a) << '_' << stat;
    }
  }
  o << "\n";
  int view = 0;
  const int ncell = f.rows() * f.cols();
  for (int t = 0; t < kTerrainTypes; ++t) {
    std::vector<int> cells;
    for (int c = 0; c < ncell; ++c) {
      if (static_cast<int>(f.type_of_cell(c)) == t) cells.push_back(c);
    }
    if (cells.empty()) continue;
    for (int k = 0; k < po.views_per_type; ++k) {
      const std::uint64_t h =
          hash64(f.seed() ^ hash64(0xF1E3ull + static_cast<std::uint64_t>(t) * 1000 + k));
      const int cell = cells[hash64(h) % cells.size()];
      const double cs = f.cell_size(), x0 = (cell % f.cols()) * cs, y0 = (cell / f.cols()) * cs;
      const double x = x0 + 1.0 + (cs - 2.0) * unit_hash(h ^ 1);
      const double y = y0 + 1.0 + (cs - 2.0) * unit_hash(h ^ 2);
      const double yaw = std::atan2(y0 + cs / 2 - y, x0 + cs / 2 - x) + (unit_hash(h ^ 3) - 0.5);
      TruthState s;
      s.pos = {x, y, terrain.height_at(x, y) + cfg.vehicle.wheel_radius};
      s.quat = {std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
      s.yaw = yaw;
      const double t_s = 100.0 * unit_hash(h ^ 4);  // time of day: light and clouds
      const Image im = cam.render(s, t_s);
      char name[64];
      std::snprintf(name, sizeof name, "/views/%04d.ppm", view);
      write_ppm(po.out + name, im);
      // The ground under the crop, every 4th pixel.
      std::array<double, 11> sum{}, sum2{};
      int n = 0, same = 0;
      for (int v = crop_row; v < cp.height; v += 4) {
        for (int u = 2; u < cp.width; u += 4) {
          const auto g = cam.ground_point(s, u, v);
          if (!g) continue;
          const SurfaceProps p = f.at((*g)[0], (*g)[1]);
          const auto val = values(p);
          for (std::size_t i = 0; i < val.size(); ++i) {
            sum[i] += val[i];
            sum2[i] += val[i] * val[i];
          }
          ++n;
          same += static_cast<int>(p.type) == t ? 1 : 0;
        }
      }
      o << view << ',' << x << ',' << y << ',' << yaw << ','
        << terrain_name(static_cast<TerrainType>(t)) << ','
        << (f.kind(static_cast<TerrainType>(t)).training ? 1 : 0) << ',' << crop_row << ','
        << (n ? static_cast<double>(same) / n : 0.0);
      for (std::size_t i = 0; i < sum.size(); ++i)
        o << ',' << (n ? sum[i] / n : 0.0);
      for (std::size_t i = 0; i < sum.size(); ++i) {
        const double m = n ? sum[i] / n : 0.0;
        o << ',' << (n ? std::sqrt(std::max(0.0, sum2[i] / n - m * m)) : 0.0);
      }
      o << "\n";
      ++view;
    }
  }
}

}  // namespace cahsor::sim
