#include "cahsor/dataset/load_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>
#include <sstream>

#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/perception.hpp"

namespace cahsor::dataset {

namespace {

// A mapping of the dataset file: typed, range-checked reads; unknown keys are errors.
class Section {
 public:
  Section(const std::string& file, YAML::Node node, std::string path)
      : file_(file), node_(std::move(node)), path_(std::move(path)) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(node_.Mark(), "", "must be a mapping");
  }
  [[noreturn]] void fail(const YAML::Mark& m, const std::string& key,
                         const std::string& what) const {
    std::ostringstream os;
    os << file_ << ":" << m.line + 1 << ":" << m.column + 1 << ": " << dotted(key) << ": " << what;
    throw DatasetConfigError(os.str());
  }
  std::string dotted(const std::string& key) const {
    if (key.empty()) return path_.empty() ? "(top level)" : path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  YAML::Node get(const std::string& key) {
    known_.insert(key);
    return present() ? node_[key] : YAML::Node();
  }
  Section sub(const std::string& key) { return Section(file_, get(key), dotted(key)); }
  double number(const std::string& key, double def, double lo, double hi) {
    YAML::Node n = get(key);
    if (!n || n.IsNull()) return def;
    double v = 0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v))
      fail(n.Mark(), key,
           "'" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "' is not a number");
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << n.Scalar() << " is out of range [" << lo << ", " << hi << "]";
      fail(n.Mark(), key, os.str());
    }
    return v;
  }
  int integer(const std::string& key, int def, int lo, int hi) {
    YAML::Node n = get(key);
    if (!n || n.IsNull()) return def;
    int v = 0;
    if (!n.IsScalar() || !YAML::convert<int>::decode(n, v))
      fail(n.Mark(), key,
           "'" + (n.IsScalar() ? n.Scalar() : std::string("?")) + "' is not an integer");
    if (v < lo || v > hi)
      fail(n.Mark(), key,
           std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " +
               std::to_string(hi) + "]");
    return v;
  }
  bool boolean(const std::string& key, bool def) {
    YAML::Node n = get(key);
    if (!n || n.IsNull()) return def;
    bool v = def;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v))
      fail(n.Mark(), key, "is not a boolean");
    return v;
  }
  std::array<double, 3> vec3(const std::string& key, std::array<double, 3> def, double lim) {
    YAML::Node n = get(key);
    if (!n || n.IsNull()) return def;
    if (!n.IsSequence() || n.size() != 3) fail(n.Mark(), key, "must be [x, y, z] in metres");
    std::array<double, 3> v{};
    for (std::size_t i = 0; i < 3; ++i) {
      if (!YAML::convert<double>::decode(n[i], v[i]) || std::abs(v[i]) > lim)
        fail(n[i].Mark(), key,
             "component " + std::to_string(i) + " is not a number in [-" + std::to_string(lim) +
                 ", " + std::to_string(lim) + "]");
    }
    return v;
  }
  void finish() const {
    if (!present()) return;
    for (const auto& kv : node_) {
      const std::string k = kv.first.Scalar();
      if (!known_.count(k)) {
        std::string all;
        for (const auto& c : known_)
          all += (all.empty() ? "" : ", ") + c;
        fail(kv.first.Mark(), k, "unknown key (known here: " + all + ")");
      }
    }
  }
  const std::string& file() const { return file_; }

 private:
  bool present() const { return node_ && node_.IsMap(); }
  const std::string& file_;
  YAML::Node node_;
  std::string path_;
  std::set<std::string> known_;
};

std::vector<HeldOutRegion> regions(Section& top) {
  std::vector<HeldOutRegion> out;
  YAML::Node n = top.get("held_out_regions");
  if (!n || n.IsNull()) return out;
  if (!n.IsSequence()) top.fail(n.Mark(), "held_out_regions", "must be a list of regions");
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string key = "held_out_regions[" + std::to_string(i) + "]";
    Section r(top.file(), n[i], key);
    HeldOutRegion reg;
    YAML::Node name = r.get("name");
    reg.name = name && name.IsScalar() ? name.Scalar() : key;
    YAML::Node poly = r.get("polygon_lat_lon_deg");
    if (!poly || !poly.IsSequence() || poly.size() < 3)
      r.fail(n[i].Mark(), "polygon_lat_lon_deg", "needs at least 3 [lat, lon] vertices");
    for (std::size_t k = 0; k < poly.size(); ++k) {
      std::array<double, 2> v{};
      if (!poly[k].IsSequence() || poly[k].size() != 2 ||
          !YAML::convert<double>::decode(poly[k][0], v[0]) ||
          !YAML::convert<double>::decode(poly[k][1], v[1]) || std::abs(v[0]) > 90 ||
          std::abs(v[1]) > 180)
        r.fail(poly[k].Mark(), "polygon_lat_lon_deg",
               "vertex " + std::to_string(k) + " is not [lat, lon] in degrees");
      reg.lat_lon_deg.push_back(v);
    }
    r.finish();
    out.push_back(std::move(reg));
  }
  return out;
}

void read_dataset_file(const std::string& path, DatasetConfig& c) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw DatasetConfigError(path + ": cannot read");
  } catch (const YAML::Exception& e) {
    throw DatasetConfigError(path + ":" + std::to_string(e.mark.line + 1) + ":" +
                             std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  Section top(path, root, "");
  Section s = top.sub("sampling");
  c.sample_rate_hz = s.number("rate_hz", c.sample_rate_hz, 1.0, 50.0);
  c.horizon_s = s.number("horizon_s", c.horizon_s, 0.0, 2.0);
  c.label_window_s = s.number("label_window_s", c.label_window_s, 0.01, 1.0);
  c.footprint_centre_x_m = s.number("footprint_centre_x_m", c.footprint_centre_x_m, -2.0, 2.0);
  c.command_period_s = s.number("command_period_s", c.command_period_s, 0.005, 1.0);
  s.finish();
  Section v = top.sub("views");
  c.max_views = v.integer("max", c.max_views, 2, 16);
  c.min_views = v.integer("min", c.min_views, 1, 16);
  c.min_visible = v.number("min_visible", c.min_visible, 0.05, 1.0);
  c.view_history_s = v.number("history_s", c.view_history_s, 0.1, 30.0);
  c.max_view_distance_m = v.number("max_distance_m", c.max_view_distance_m, 0.5, 50.0);
  c.level_views = v.boolean("level", c.level_views);
  if (c.min_views > c.max_views) v.fail(YAML::Mark(), "min", "exceeds views.max");
  v.finish();
  Section f = top.sub("flags");
  c.rollover_tilt_deg = f.number("rollover_tilt_deg", c.rollover_tilt_deg, 10.0, 90.0);
  c.pose.rollover_tilt_rad = c.rollover_tilt_deg * 3.14159265358979323846 / 180.0;
  c.upright_settle_s = f.number("upright_settle_s", c.upright_settle_s, 0.0, 60.0);
  c.lift_tilt_deg = f.number("lift_tilt_deg", c.lift_tilt_deg, 1.0, 90.0);
  c.lift_lateral_g = f.number("lift_lateral_g", c.lift_lateral_g, 0.1, 5.0);
  c.lift_min_s = f.number("lift_min_s", c.lift_min_s, 0.0, 1.0);
  c.freefall_g = f.number("freefall_g", c.freefall_g, 0.0, 1.0);
  c.freefall_min_s = f.number("freefall_min_s", c.freefall_min_s, 0.0, 1.0);
  c.held_out_log = f.boolean("held_out_log", c.held_out_log);
  f.finish();
  c.held_out_regions = regions(top);
  Section sn = top.sub("sensors");
  RecordingOptions& r = c.recording;
  r.imu_rate_hz = sn.number("imu_rate_hz", r.imu_rate_hz, 10.0, 2000.0);
  r.gps_latency_s = sn.number("gps_latency_s", r.gps_latency_s, 0.0, 1.0);
  r.camera_latency_s = sn.number("camera_latency_s", r.camera_latency_s, 0.0, 1.0);
  c.pose.gps_antenna_m = sn.vec3("gps_antenna_m", c.pose.gps_antenna_m, 5.0);
  c.pose.imu_position_m = sn.vec3("imu_position_m", c.pose.imu_position_m, 5.0);
  YAML::Node origin = sn.get("enu_origin");
  if (origin && !origin.IsNull()) {
    bridge::gps::Geodetic g;
    if (!origin.IsSequence() || origin.size() != 3 ||
        !YAML::convert<double>::decode(origin[0], g.lat_deg) ||
        !YAML::convert<double>::decode(origin[1], g.lon_deg) ||
        !YAML::convert<double>::decode(origin[2], g.height_m))
      sn.fail(origin.Mark(), "enu_origin", "must be [lat_deg, lon_deg, height_m]");
    r.origin = g;
  }
  sn.finish();
  Section vh = top.sub("vehicle");
  c.pose.wheelbase_m = vh.number("wheelbase_m", c.pose.wheelbase_m, 0.1, 5.0);
  c.pose.track_m = vh.number("track_m", c.pose.track_m, 0.1, 5.0);
  vh.finish();
  Section o = top.sub("output");
  c.shard_samples = o.integer("shard_samples", c.shard_samples, 16, 1 << 20);
  o.finish();
  top.finish();
}

}  // namespace

DatasetConfig load_dataset_config(const std::string& vehicle_yaml,
                                  const std::string& dataset_yaml) {
  DatasetConfig c;
  daemon::DaemonConfig vc;
  try {
    vc = daemon::load_config(vehicle_yaml);
  } catch (const std::exception& e) {
    throw DatasetConfigError(e.what());
  }
  c.vehicle_config = vehicle_yaml;
  const daemon::CameraCalibrationConfig& cc = vc.camera.calibration;
  if (cc.width <= 0 || cc.height <= 0 || cc.fx <= 0 || cc.fy <= 0)
    throw DatasetConfigError(vehicle_yaml +
                             ": camera.calibration: missing (the builder cuts its patches "
                             "through the camera calibration the drive was made with)");
  c.calibration = daemon::to_calibration(cc);
  c.patch_length_m = vc.perception.patch_length_m;
  c.patch_width_m = vc.perception.patch_width_m;
  c.recording.imu_mounting = {vc.imu_mounting.roll_rad, vc.imu_mounting.pitch_rad,
                              vc.imu_mounting.yaw_rad};
  if (!dataset_yaml.empty()) read_dataset_file(dataset_yaml, c);
  return c;
}

}  // namespace cahsor::dataset
