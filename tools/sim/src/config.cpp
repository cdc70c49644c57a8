#include "cahsor/sim/config.hpp"

#include "yaml_reader.hpp"

#ifndef CAHSOR_SIM_CONFIG_DIR
#define CAHSOR_SIM_CONFIG_DIR "config/sim"
#endif

namespace cahsor::sim {

using yaml::check_positive;
using yaml::load_file;
using yaml::Reader;

const char* terrain_name(TerrainType t) {
  switch (t) {
    case TerrainType::kPavement:
      return "pavement";
    case TerrainType::kGrass:
      return "grass";
    case TerrainType::kRocks:
      return "rocks";
    case TerrainType::kGravel:
      return "gravel";
    case TerrainType::kMud:
      return "mud";
  }
  return "?";
}

TerrainType terrain_from_name(const std::string& s, const std::string& where) {
  for (auto t : {TerrainType::kPavement, TerrainType::kGrass, TerrainType::kRocks,
                 TerrainType::kGravel, TerrainType::kMud}) {
    if (s == terrain_name(t)) return t;
  }
  throw ConfigError(where + ": unknown terrain type '" + s +
                    "' (pavement, grass, rocks, gravel, mud)");
}

std::string default_config_dir() {
  return CAHSOR_SIM_CONFIG_DIR;
}

VehicleParams load_vehicle(const std::string& path) {
  VehicleParams p;
  const YAML::Node root = load_file(path);
  Reader top(root, path);
  Reader r(top.child("vehicle"), path + ": vehicle");
  top.finish();
  r.get("mass", p.mass);
  r.get("wheel_mass", p.wheel_mass);
  r.get("length", p.length);
  r.get("width", p.width);
  r.get("height", p.height);
  r.get("ground_clearance", p.ground_clearance);
  r.get("com_height", p.com_height);
  r.get("com_x", p.com_x);
  r.get("wheelbase", p.wheelbase);
  r.get("track", p.track);
  r.get("wheel_radius", p.wheel_radius);
  r.get("max_speed", p.max_speed);
  r.get("max_accel", p.max_accel);
  r.get("max_decel", p.max_decel);
  r.get("max_steer_inner", p.max_steer_inner);
  r.get("steer_rate", p.steer_rate);
  r.get("wheel_torque_max", p.wheel_torque_max);
  r.get("drive_kv", p.drive_kv);
  r.get("steer_kp", p.steer_kp);
  r.get("steer_kd", p.steer_kd);
  r.get("susp_stiffness", p.susp_stiffness);
  r.get("susp_damping", p.susp_damping);
  r.get("susp_travel", p.susp_travel);
  r.get("tyre_slip_min", p.tyre_slip_min);
  r.get("tyre_slip_ratio", p.tyre_slip_ratio);
  r.get("gear_ratio", p.gear_ratio);
  r.get("motor_torque_constant", p.motor_torque_constant);
  r.get("battery_capacity_ah", p.battery_capacity_ah);
  r.get("battery_full_v", p.battery_full_v);
  r.get("battery_internal_ohm", p.battery_internal_ohm);
  r.finish();
  const std::string w = path + ": vehicle.";
  check_positive(p.mass, w + "mass");
  check_positive(p.wheelbase, w + "wheelbase");
  check_positive(p.track, w + "track");
  check_positive(p.wheel_radius, w + "wheel_radius");
  check_positive(p.max_speed, w + "max_speed");
  check_positive(p.max_steer_inner, w + "max_steer_inner");
  check_positive(p.tyre_slip_min, w + "tyre_slip_min");
  if (p.mass <= 4.0 * p.wheel_mass) throw ConfigError(w + "mass: must exceed 4 × wheel_mass");
  if (p.com_height <= p.wheel_radius * 0.5 || p.com_height >= p.height) {
    throw ConfigError(w + "com_height: must lie between wheel_radius/2 and height");
  }
  return p;
}

const Palette& TerrainParams::palette(const std::string& season, const std::string& where) const {
  for (const auto& [name, p] : seasons) {
    if (name == season) return p;
  }
  std::string known;
  for (const auto& [name, p] : seasons)
    known += (known.empty() ? "" : ", ") + name;
  throw ConfigError(where + ": unknown season '" + season + "' (terrain.yaml has " + known + ")");
}

TerrainParams load_terrain(const std::string& path) {
  TerrainParams tp;
  const YAML::Node root = load_file(path);
  Reader top(root, path);
  const YAML::Node kinds = top.child("terrain");
  const YAML::Node seasons = top.child("seasons");
  top.finish();
  if (!kinds || !kinds.IsMap()) throw ConfigError(path + ": terrain: expected a map");
  std::array<bool, kTerrainTypes> have{};
  for (const auto& kv : kinds) {
    const auto name = kv.first.as<std::string>();
    const std::string w = path + ": terrain." + name;
    TerrainKind k;
    k.type = terrain_from_name(name, w);
    Reader t(kv.second, w);
    t.get("training", k.training);
    t.get_range("friction", k.friction);
    t.get_range("rolling_resistance", k.rolling_resistance);
    t.get_range("roughness_rms", k.roughness_rms);
    t.get_range("roughness_wavelength", k.roughness_wavelength);
    t.get_range("contact_timeconst", k.contact_timeconst);
    t.get_range("contact_dampratio", k.contact_dampratio);
    t.get_range("stone_height", k.stone_height);
    t.get_range("stone_spacing", k.stone_spacing);
    t.finish();
    check_positive(k.friction.lo, w + ".friction");
    check_positive(k.roughness_wavelength.lo, w + ".roughness_wavelength");
    check_positive(k.contact_timeconst.lo, w + ".contact_timeconst");
    check_positive(k.contact_dampratio.lo, w + ".contact_dampratio");
    check_positive(k.stone_spacing.lo, w + ".stone_spacing");
    if (k.roughness_rms.lo < 0 || k.stone_height.lo < 0 || k.rolling_resistance.lo < 0)
      throw ConfigError(w + ": roughness_rms, stone_height and rolling_resistance must be >= 0");
    tp.kinds[static_cast<std::size_t>(k.type)] = k;
    have[static_cast<std::size_t>(k.type)] = true;
  }
  for (int i = 0; i < kTerrainTypes; ++i) {
    if (!have[static_cast<std::size_t>(i)])
      throw ConfigError(path + ": terrain." + terrain_name(static_cast<TerrainType>(i)) +
                        ": missing");
  }
  if (!seasons || !seasons.IsMap()) throw ConfigError(path + ": seasons: expected a map");
  for (const auto& kv : seasons) {
    const auto name = kv.first.as<std::string>();
    Reader r(kv.second, path + ": seasons." + name);
    Palette p;
    r.get_array("pavement", p.pavement);
    r.get_array("dust", p.dust);
    r.get_array("grass", p.grass);
    r.get_array("grass_dry", p.grass_dry);
    r.get_array("soil", p.soil);
    r.get_array("stone", p.stone);
    r.get_array("gravel", p.gravel);
    r.get_array("mud", p.mud);
    r.get("tint_variation", p.tint_variation);
    r.finish();
    tp.seasons.emplace_back(name, p);
  }
  return tp;
}

CourseParams load_course(const std::string& path, const std::string& terrain_yaml) {
  CourseParams c;
  c.terrain =
      load_terrain(terrain_yaml.empty() ? default_config_dir() + "/terrain.yaml" : terrain_yaml);
  const YAML::Node root = load_file(path);
  Reader top(root, path);
  Reader r(top.child("course"), path + ": course");
  top.finish();
  r.get("cell_size", c.cell_size);
  r.get("hfield_resolution", c.hfield_resolution);
  r.get("origin_lat", c.origin_lat);
  r.get("origin_lon", c.origin_lon);
  r.get("origin_alt", c.origin_alt);
  r.get("light_min", c.light_min);
  r.get("light_max", c.light_max);
  r.get_range("sun_elevation_deg", c.sun_elevation_deg);
  r.get("season", c.season);
  r.get("physics_dt", c.physics_dt);
  r.get_array("start", c.start);
  r.get("rows", c.rows);
  c.terrain.palette(c.season, path + ": course.season");  // throws on an unknown season
  const YAML::Node legend = r.child("legend");
  if (!legend || !legend.IsMap()) throw ConfigError(path + ": course.legend: expected a map");
  for (const auto& kv : legend) {
    const auto key = kv.first.as<std::string>();
    const std::string w = path + ": course.legend." + key;
    if (key.size() != 1) throw ConfigError(w + ": legend keys are single characters");
    Reader t(kv.second, w);
    std::string type;
    t.get("type", type);
    t.finish();
    c.legend.emplace_back(key[0], terrain_from_name(type, w + ".type"));
  }
  const YAML::Node wps = r.child("waypoints");
  if (wps) {
    if (!wps.IsSequence()) throw ConfigError(path + ": course.waypoints: expected a list");
    for (std::size_t i = 0; i < wps.size(); ++i) {
      if (!wps[i].IsSequence() || wps[i].size() != 2) {
        throw ConfigError(path + ": course.waypoints[" + std::to_string(i) + "]: expected [x, y]");
      }
      c.waypoints.push_back({wps[i][0].as<double>(), wps[i][1].as<double>()});
    }
  }
  r.finish();
  if (c.rows.empty()) throw ConfigError(path + ": course.rows: empty");
  for (std::size_t i = 0; i < c.rows.size(); ++i) {
    if (c.rows[i].size() != c.rows[0].size()) {
      throw ConfigError(path + ": course.rows[" + std::to_string(i) +
                        "]: length differs from row 0");
    }
    for (std::size_t j = 0; j < c.rows[i].size(); ++j) {
      bool found = false;
      for (const auto& [ch, kind] : c.legend)
        found = found || ch == c.rows[i][j];
      if (!found) {
        throw ConfigError(path + ": course.rows[" + std::to_string(i) + "] column " +
                          std::to_string(j) + ": '" + c.rows[i][j] + "' not in legend");
      }
    }
  }
  check_positive(c.cell_size, path + ": course.cell_size");
  check_positive(c.hfield_resolution, path + ": course.hfield_resolution");
  check_positive(c.physics_dt, path + ": course.physics_dt");
  return c;
}

SensorParams load_sensors(const std::string& path) {
  SensorParams s;
  const YAML::Node root = load_file(path);
  Reader top(root, path);
  Reader i(top.child("imu"), path + ": imu");
  Reader g(top.child("gps"), path + ": gps");
  Reader cam(top.child("camera"), path + ": camera");
  top.finish();
  i.get("accel_noise", s.imu.accel_noise);
  i.get("gyro_noise", s.imu.gyro_noise);
  i.get("accel_bias", s.imu.accel_bias);
  i.get("gyro_bias", s.imu.gyro_bias);
  i.get("accel_bias_walk", s.imu.accel_bias_walk);
  i.get("gyro_bias_walk", s.imu.gyro_bias_walk);
  i.get("angle_noise_deg", s.imu.angle_noise_deg);
  i.get("rate_hz", s.imu.rate_hz);
  i.finish();
  g.get("rate_hz", s.gps.rate_hz);
  g.get("latency_s", s.gps.latency_s);
  g.get("rtk_fixed_sigma", s.gps.rtk_fixed_sigma);
  g.get("rtk_float_sigma", s.gps.rtk_float_sigma);
  g.get("autonomous_sigma", s.gps.autonomous_sigma);
  g.get("vel_sigma", s.gps.vel_sigma);
  g.get("fix_change_rate", s.gps.fix_change_rate);
  g.get("float_recover_s", s.gps.float_recover_s);
  g.get("nmea", s.gps.nmea);
  g.finish();
  cam.get("width", s.camera.width);
  cam.get("height", s.camera.height);
  cam.get("hfov_deg", s.camera.hfov_deg);
  cam.get("rate_hz", s.camera.rate_hz);
  cam.get_array("mount", s.camera.mount);
  cam.get("pitch_deg", s.camera.pitch_deg);
  cam.get("jpeg_quality", s.camera.jpeg_quality);
  cam.finish();
  check_positive(s.imu.rate_hz, path + ": imu.rate_hz");
  check_positive(s.gps.rate_hz, path + ": gps.rate_hz");
  check_positive(s.camera.rate_hz, path + ": camera.rate_hz");
  if (s.camera.width <= 0 || s.camera.height <= 0) throw ConfigError(path + ": camera size");
  return s;
}

}  // namespace cahsor::sim
