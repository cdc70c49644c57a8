#include "cahsor/daemon/config.hpp"

#include "cahsor/bridge/human/gamepad.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace cahsor::daemon {
namespace {

using std::chrono::milliseconds;

std::string where(const std::string& file, const YAML::Mark& m) {
  if (m.is_null()) return file + ": ";
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1) + ": ";
}

// Reads one mapping, remembering which keys the code asked for; finish() rejects the rest.
class Section {
 public:
  Section(const std::string& file, const std::set<std::string>& overridden, YAML::Node node,
          std::string path, YAML::Mark parent_mark)
      : file_(file),
        overridden_(overridden),
        node_(node),
        path_(std::move(path)),
        mark_(parent_mark) {
    if (node_ && !node_.IsNull() && !node_.IsMap()) fail(node_.Mark(), "", "must be a mapping");
  }

  [[noreturn]] void fail(const YAML::Mark& m, const std::string& key,
                         const std::string& what) const {
    const std::string k = dotted(key);
    const std::string at =
        overridden_.count(k) ? "command line (--set " + k + "=...): " : where(file_, m);
    throw ConfigError(at + k + (k.empty() ? "" : ": ") + what);
  }
  std::string dotted(const std::string& key) const {
    if (key.empty()) return path_;
    return path_.empty() ? key : path_ + "." + key;
  }

  Section sub(const std::string& key) {
    known_.insert(key);
    YAML::Node n = present() ? node_[key] : YAML::Node();
    return Section(file_, overridden_, n, dotted(key), n ? n.Mark() : mark_);
  }

  template <typename T>
  T number(const std::string& key, T def, T lo, T hi, bool required = false) {
    known_.insert(key);
    YAML::Node n = present() ? node_[key] : YAML::Node();
    if (!n || n.IsNull()) {
      if (required) fail(mark_, key, "missing (required)");
      return def;
    }
    if (!n.IsScalar()) fail(n.Mark(), key, "must be a number, not a " + kind(n));
    T v{};
    try {
      v = n.as<T>();
    } catch (const YAML::Exception&) {
      fail(n.Mark(), key,
           "'" + n.Scalar() + "' is not " + (std::is_integral_v<T> ? "an integer" : "a number"));
    }
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(v)) fail(n.Mark(), key, "'" + n.Scalar() + "' is not finite");
    }
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << n.Scalar() << " is out of range [" << lo << ", " << hi << "]";
      fail(n.Mark(), key, os.str());
    }
    return v;
  }
  Duration millis(const std::string& key, Duration def, std::int64_t lo, std::int64_t hi) {
    const auto d = std::chrono::duration_cast<milliseconds>(def).count();
    return milliseconds{number<std::int64_t>(key, d, lo, hi)};
  }
  bool boolean(const std::string& key, bool def) {
    known_.insert(key);
    YAML::Node n = present() ? node_[key] : YAML::Node();
    if (!n || n.IsNull()) return def;
    bool v = def;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
      fail(n.Mark(), key, "'" + (n.IsScalar() ? n.Scalar() : kind(n)) + "' is not a boolean");
    }
    return v;
  }
  std::string text(const std::string& key, const std::string& def, bool required = false,
                   const std::vector<std::string>& choices = {}) {
    known_.insert(key);
    YAML::Node n = present() ? node_[key] : YAML::Node();
    if (!n || n.IsNull()) {
      if (required) fail(mark_, key, "missing (required)");
      return def;
    }
    if (!n.IsScalar()) fail(n.Mark(), key, "must be a string, not a " + kind(n));
    const std::string v = n.Scalar();
    if (!choices.empty()) {
      bool ok = false;
      std::string all;
      for (const auto& c : choices) {
        ok = ok || c == v;
        all += (all.empty() ? "" : ", ") + c;
      }
      if (!ok) fail(n.Mark(), key, "'" + v + "' is not one of: " + all);
    }
    if (required && v.empty()) fail(n.Mark(), key, "must not be empty");
    return v;
  }

  bool has(const std::string& key) const { return present() && node_[key] && !node_[key].IsNull(); }
  // A sequence (absent: nothing): each element is handed to f(Section&, index) as "key[i]" and
  // checked for unknown keys after.
  template <typename F>
  void each(const std::string& key, F&& f) {
    known_.insert(key);
    YAML::Node n = present() ? node_[key] : YAML::Node();
    if (!n || n.IsNull()) return;
    if (!n.IsSequence()) fail(n.Mark(), key, "must be a sequence, not a " + kind(n));
    for (std::size_t i = 0; i < n.size(); ++i) {
      Section e(file_, overridden_, n[i], dotted(key) + "[" + std::to_string(i) + "]", n[i].Mark());
      f(e, i);
      e.finish();
    }
  }
  // A sequence of integers in [lo, hi] (absent: empty).
  std::vector<int> int_list(const std::string& key, int lo, int hi) {
    known_.insert(key);
    YAML::Node n = present() ? node_[key] : YAML::Node();
    std::vector<int> out;
    if (!n || n.IsNull()) return out;
    if (!n.IsSequence()) fail(n.Mark(), key, "must be a sequence, not a " + kind(n));
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string k = key + "[" + std::to_string(i) + "]";
      int v = 0;
      if (!n[i].IsScalar() || !YAML::convert<int>::decode(n[i], v))
        fail(n[i].Mark(), k, "is not an integer");
      if (v < lo || v > hi) {
        fail(n[i].Mark(), k,
             n[i].Scalar() + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                 "]");
      }
      out.push_back(v);
    }
    return out;
  }

  // Every key present but never asked for is a mistake (a typo would otherwise be ignored).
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

 private:
  bool present() const { return node_ && node_.IsMap(); }
  static std::string kind(const YAML::Node& n) {
    return n.IsMap() ? "mapping" : n.IsSequence() ? "sequence" : "scalar";
  }
  const std::string& file_;
  const std::set<std::string>& overridden_;
  YAML::Node node_;
  std::string path_;
  YAML::Mark mark_;
  std::set<std::string> known_;
};

bridge::human::RcSwitch rc_switch(Section& s, const std::string& key, const char* def) {
  const std::string v = s.text(key, def, false, {"none", "swa", "swb", "swc", "swd"});
  using bridge::human::RcSwitch;
  return v == "none"  ? RcSwitch::kNone
         : v == "swa" ? RcSwitch::kSwa
         : v == "swb" ? RcSwitch::kSwb
         : v == "swc" ? RcSwitch::kSwc
                      : RcSwitch::kSwd;
}

bridge::hunter::SwitchPos switch_position(Section& s, const std::string& key, const char* def) {
  const std::string v = s.text(key, def, false, {"up", "middle", "down"});
  using bridge::hunter::SwitchPos;
  return v == "up" ? SwitchPos::kUp : v == "middle" ? SwitchPos::kMiddle : SwitchPos::kDown;
}

Action action(Section& s, const std::string& key, const char* def) {
  const std::string v = s.text(key, def, false, {"fault", "controlled_stop", "speed_limit"});
  return v == "fault"         ? Action::kFault
         : v == "speed_limit" ? Action::kSpeedLimit
                              : Action::kControlledStop;
}

// model: and filter: (the learned shared-control filter; the file itself is loaded at start).
void read_model_filter(Section& top, DaemonConfig& c) {
  Section f = top.sub("filter");
  FilterConfig& fc = c.filter;
  fc.enabled = f.boolean("enabled", false);
  fc.speed_candidates = f.number<int>("speed_candidates", 41, 2, 1024);
  fc.steer_candidates = f.number<int>("steer_candidates", 25, 1, 1023);
  if (fc.steer_candidates % 2 == 0) {
    f.fail(YAML::Mark::null_mark(), "steer_candidates",
           "must be odd (the centre column is the human's steering)");
  }
  if (fc.speed_candidates * fc.steer_candidates < 1000) {
    std::string what = "speed_candidates x steer_candidates = ";
    what += std::to_string(fc.speed_candidates * fc.steer_candidates);
    what += ": at least 1000 candidates per tick";
    f.fail(YAML::Mark::null_mark(), "speed_candidates", what);
  }
  fc.steer_span_rad = f.number<double>("steer_span_rad", 0.2, 0.0, 0.8);
  fc.representation_timeout = f.millis("representation_timeout_ms", milliseconds{500}, 20, 10000);
  Section t = f.sub("limits");
  fc.max_sliding_mps = t.number<double>("sliding_mps", 0.0, 0.0, 100.0);
  fc.max_roll_radps2 = t.number<double>("roll_radps2", 0.0, 0.0, 1e4);
  fc.max_bumpiness_mps3 = t.number<double>("bumpiness_mps3", 0.0, 0.0, 1e5);
  t.finish();
  Section n = f.sub("novelty_thresholds");
  fc.novelty_vs = n.number<double>("vs", 0.0, 0.0, 1e9);
  fc.novelty_i = n.number<double>("i", 0.0, 0.0, 1e9);
  fc.novelty_vsi = n.number<double>("vsi", 0.0, 0.0, 1e9);
  n.finish();
  f.finish();

  Section m = top.sub("model");
  c.model.weights = m.text("weights", "", fc.enabled);
  c.model.allow_random = m.boolean("allow_random", false);
  m.finish();
  // Relative to the configuration file, so a clone or an install finds the file it ships.
  const std::filesystem::path w(c.model.weights);
  if (!c.model.weights.empty() && w.is_relative()) {
    const std::filesystem::path dir = std::filesystem::path(c.file).parent_path();
    if (!dir.empty()) c.model.weights = (dir / w).lexically_normal().string();
  }
}

void apply_override(YAML::Node root, const std::string& ov) {
  const auto eq = ov.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("command line: override '" + ov + "' is not KEY=VALUE");
  }
  const std::string key = ov.substr(0, eq);
  YAML::Node value;
  try {
    value = YAML::Load(ov.substr(eq + 1));
  } catch (const YAML::Exception& e) {
    throw ConfigError("command line: override '" + ov + "': " + e.msg);
  }
  std::vector<std::string> parts;
  std::string cur;
  for (char c : key) {
    if (c == '.')
      parts.push_back(cur), cur.clear();
    else
      cur += c;
  }
  parts.push_back(cur);
  // yaml-cpp nodes are handles: walk with copies of handles, assigning children in place.
  std::vector<YAML::Node> chain{root};
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next = chain.back()[parts[i]];
    if (!next.IsDefined() || next.IsNull()) {
      chain.back()[parts[i]] = YAML::Node(YAML::NodeType::Map);
      next = chain.back()[parts[i]];
    }
    if (!next.IsMap())
      throw ConfigError("command line: override '" + ov + "': '" + parts[i] + "' is not a section");
    chain.push_back(next);
  }
  chain.back()[parts.back()] = value;
}

// planner.* and waypoints (the MPPI planner of autonomous mode; PlannerConfig).
void planner_section(Section& top, DaemonConfig& c) {
  PlannerConfig& p = c.planner;
  {
    Section s = top.sub("planner");
    p.enabled = s.boolean("enabled", false);
    p.mode = s.text("mode", "cahsor", false, {"cahsor", "vanilla"}) == "vanilla"
                 ? PlannerMode::kVanilla
                 : PlannerMode::kCahsor;
    p.rate_hz = s.number<double>("rate_hz", 10.0, 1.0, 50.0);
    p.pose_timeout = s.millis("pose_timeout_ms", milliseconds{200}, 10, 5000);
    p.samples = s.number<int>("samples", 550, 16, 4096);
    p.steps = s.number<int>("steps", 8, 1, 32);
    p.step_s = s.number<double>("step_s", 0.15, 0.02, 1.0);
    p.max_speed_mps = s.number<double>("max_speed_mps", 4.8, 0.1, 4.8);
    p.min_speed_mps = s.number<double>("min_speed_mps", 0.0, 0.0, 4.8);
    if (p.min_speed_mps > p.max_speed_mps)
      s.fail(YAML::Mark::null_mark(), "min_speed_mps", "must not exceed planner.max_speed_mps");
    p.sigma_speed_mps = s.number<double>("sigma_speed_mps", 0.6, 0.01, 5.0);
    p.sigma_steer_rad = s.number<double>("sigma_steer_rad", 0.12, 0.001, 1.0);
    p.temperature = s.number<double>("temperature", 0.5, 1e-3, 1e3);
    p.goal_weight = s.number<double>("goal_weight", 1.0, 0.0, 1e3);
    p.speed_weight = s.number<double>("speed_weight", 1.0, 0.0, 1e3);
    p.smooth_weight = s.number<double>("smooth_weight", 0.5, 0.0, 1e3);
    p.unknown_weight = s.number<double>("unknown_weight", 1.0, 0.0, 1e3);
    p.heading_weight = s.number<double>("heading_weight", 2.0, 0.0, 1e3);
    p.heading_free_rad = s.number<double>("heading_free_rad", 0.785, 0.0, 3.2);
    p.approach_radius_m = s.number<double>("approach_radius_m", 2.3, 0.0, 50.0);
    p.approach_speed_mps = s.number<double>("approach_speed_mps", 3.0, 0.1, 4.8);
    p.max_lateral_accel_mps2 = s.number<double>("max_lateral_accel_mps2", 3.0, 0.0, 20.0);
    p.max_speed_lead_mps = s.number<double>("max_speed_lead_mps", 1.0, 0.0, 4.8);
    p.creep_speed_mps = s.number<double>("creep_speed_mps", 1.0, 0.0, 4.8);
    if (p.creep_speed_mps > p.max_speed_mps)
      s.fail(YAML::Mark::null_mark(), "creep_speed_mps", "must not exceed planner.max_speed_mps");
    p.unknown = s.text("unknown", "penalty", false, {"penalty", "infeasible"}) == "infeasible"
                    ? UnknownTerrain::kInfeasible
                    : UnknownTerrain::kPenalty;
    p.novel_speed_mps = s.number<double>("novel_speed_mps", 0.0, 0.0, 4.8);
    if (p.novel_speed_mps > p.max_speed_mps)
      s.fail(YAML::Mark::null_mark(), "novel_speed_mps", "must not exceed planner.max_speed_mps");
    p.novelty_threshold = s.number<double>("novelty_threshold", 0.0, 0.0, 1e9);
    p.max_sliding_mps = s.number<double>("max_sliding_mps", 0.0, 0.0, 100.0);
    p.max_roll_radps2 = s.number<double>("max_roll_radps2", 0.0, 0.0, 1e4);
    p.max_bumpiness_mps3 = s.number<double>("max_bumpiness_mps3", 0.0, 0.0, 1e5);
    p.wheelbase_m = s.number<double>("wheelbase_m", 0.55, 0.1, 5.0);
    p.track_m = s.number<double>("track_m", 0.48, 0.1, 5.0);
    p.speed_tau_s = s.number<double>("speed_tau_s", 0.35, 0.0, 5.0);
    p.waypoint_radius_m = s.number<double>("waypoint_radius_m", 1.0, 0.1, 50.0);
    p.stop_decel_mps2 = s.number<double>("stop_decel_mps2", 1.0, 0.1, 10.0);
    p.loop = s.boolean("loop", false);
    p.seed = static_cast<std::uint32_t>(s.number<std::int64_t>("seed", 1, 0, 0xFFFFFFFF));
    p.threads = s.number<int>("threads", 2, 1, 8);  // workers: health slots (health.hpp)
    p.cpus = s.int_list("cpus", 0, 1023);
    if (!p.cpus.empty() && static_cast<int>(p.cpus.size()) != p.threads)
      s.fail(YAML::Mark::null_mark(), "cpus", "needs one CPU per planner.threads");
    for (int cpu : p.cpus) {
      if (c.control.cpu >= 0 && cpu == c.control.cpu)
        s.fail(YAML::Mark::null_mark(), "cpus", "includes control.cpu (the control thread's)");
    }
    p.course_channel = s.text("course_channel", "");
    if (!p.course_channel.empty() && c.auth.key_file.empty()) {
      s.fail(YAML::Mark::null_mark(), "course_channel",
             "a course over LCM needs auth.key_file (messages are authenticated)");
    }
    p.cell_m = s.number<double>("cell_m", 0.25, 0.05, 2.0);
    p.cache_cells = s.number<int>("cache_cells", 64, 8, 512);
    p.min_visible = s.number<double>("min_visible", 0.9, 0.0, 1.0);
    p.min_patch_pixels = s.number<double>("min_patch_pixels", 256.0, 0.0, 1e7);
    p.max_new_cells = s.number<int>("max_new_cells", 128, 1, 4096);
    if (p.cache_cells * p.cell_m < 2.0 * p.max_speed_mps * p.steps * p.step_s) {
      s.fail(YAML::Mark::null_mark(), "cache_cells",
             "the cache (cache_cells x cell_m) must span twice the rollout reach "
             "(max_speed_mps x steps x step_s)");
    }
    s.finish();
  }
  top.each("waypoints", [&](Section& w, std::size_t) {
    Waypoint wp;
    const bool enu = w.has("x_m") || w.has("y_m");
    const bool geo = w.has("lat_deg") || w.has("lon_deg");
    if (enu == geo) w.fail(YAML::Mark::null_mark(), "", "needs x_m, y_m or lat_deg, lon_deg");
    if (enu) {
      wp.x_m = w.number<double>("x_m", 0, -1e6, 1e6, true);
      wp.y_m = w.number<double>("y_m", 0, -1e6, 1e6, true);
    } else {
      wp.geodetic = true;
      wp.lat_deg = w.number<double>("lat_deg", 0, -90.0, 90.0, true);
      wp.lon_deg = w.number<double>("lon_deg", 0, -180.0, 180.0, true);
    }
    c.waypoints.push_back(wp);
  });
  if (p.enabled && c.waypoints.empty())
    top.fail(YAML::Mark::null_mark(), "waypoints", "planner.enabled needs at least one waypoint");
}

// Autonomous mode (the planner drives): off unless enabled; engaged by the human's autonomy switch,
// which must be a control of its own. Disabled, no switch is mapped at all.
void autonomy(Section& top, DaemonConfig& c) {
  using bridge::human::RcSwitch;
  Section a = top.sub("autonomy");
  SupervisorConfig& s = c.supervisor;
  s.autonomy_enabled = a.boolean("enabled", false);
  // A planner cycle is ~70 ms (15 Hz); a few missed cycles stop the vehicle.
  s.planner_timeout = a.millis("planner_timeout_ms", milliseconds{250}, 20, 1000);
  c.human.rc.autonomy_switch = rc_switch(a, "rc_switch", "swd");
  c.human.rc.autonomy_position = switch_position(a, "rc_position", "down");
  c.human.gamepad_autonomy_button = a.number<int>("gamepad_button", 5, -1, 1023);
  a.finish();
  if (!s.autonomy_enabled) {
    c.human.rc.autonomy_switch = RcSwitch::kNone;
    c.human.gamepad_autonomy_button = -1;
    return;
  }
  const RcSwitch sw = c.human.rc.autonomy_switch;
  switch (c.human.source) {
    case HumanSource::kRc:
      if (sw == RcSwitch::kNone)
        a.fail(YAML::Mark::null_mark(), "rc_switch", "none: RC has no autonomy switch");
      if (sw == c.human.rc.enable_switch)
        a.fail(YAML::Mark::null_mark(), "rc_switch",
               "is the engage switch (human.rc.enable_switch)");
      if (sw == c.human.rc.speed_range_switch)
        a.fail(YAML::Mark::null_mark(), "rc_switch", "is the speed range switch (SWC)");
      if (sw == c.fault_clear.rc_switch)
        a.fail(YAML::Mark::null_mark(), "rc_switch",
               "is the fault-clear switch (fault_clear.rc_switch)");
      break;
    case HumanSource::kGamepad:
      if (c.human.gamepad_autonomy_button < 0)
        a.fail(YAML::Mark::null_mark(), "gamepad_button", "-1: the gamepad has no autonomy button");
      if (c.human.gamepad_autonomy_button == bridge::human::GamepadConfig{}.deadman_button)
        a.fail(YAML::Mark::null_mark(), "gamepad_button", "is the deadman button");
      break;
    case HumanSource::kLcm:
    case HumanSource::kNone:
      a.fail(YAML::Mark::null_mark(), "enabled",
             "human.source lcm: teleop_cmd_t has no autonomy switch");
  }
}

DaemonConfig build(YAML::Node root, const std::string& file,
                   const std::set<std::string>& overridden) {
  DaemonConfig c;
  c.file = file;
  Section top(file, overridden, root, "", root.Mark());
  SupervisorConfig& s = c.supervisor;

  {
    Section can = top.sub("can");
    c.can_uri = can.text("uri", "", true);
    can.finish();
  }
  {
    Section ctl = top.sub("control");
    // 10 Hz at the least: a period well inside the vehicle's own 500 ms command timeout.
    c.control.rate_hz = ctl.number<double>("rate_hz", 50.0, 10.0, 200.0);
    c.control.realtime_priority = ctl.number<int>("realtime_priority", 80, 0, 99);
    c.control.lock_memory = ctl.boolean("lock_memory", true);
    c.control.cpu = ctl.number<int>("cpu", -1, -1, 1023);
    c.control.shutdown_timeout = ctl.millis("shutdown_timeout_ms", milliseconds{3000}, 100, 30000);
    ctl.finish();
    s.control_period_s = 1.0 / c.control.rate_hz;
  }
  {
    Section h = top.sub("human");
    const std::string src = h.text("source", "rc", true, {"rc", "gamepad", "lcm"});
    c.human.source = src == "rc"        ? HumanSource::kRc
                     : src == "gamepad" ? HumanSource::kGamepad
                                        : HumanSource::kLcm;
    s.human_source = c.human.source;
    // Well under the vehicle's own 500 ms timeout: a human who is gone must stop the vehicle
    // before the vehicle would.
    s.human_timeout = h.millis("timeout_ms", milliseconds{100}, 20, 250);
    c.human.gamepad_device = h.text("gamepad_device", c.human.gamepad_device);
    c.human.gamepad_republish = h.millis("gamepad_republish_ms", milliseconds{20}, 5, 100);
    if (c.human.gamepad_republish >= s.human_timeout) {
      h.fail(YAML::Mark::null_mark(), "gamepad_republish_ms",
             "must be shorter than human.timeout_ms");
    }
    c.human.lcm_channel = h.text("lcm_channel", c.human.lcm_channel);
    c.human.lcm_max_speed_mps = h.number<double>("lcm_max_speed_mps", 1.5, 0.0, 4.8);
    Section rc = h.sub("rc");
    c.human.rc.enable_switch = rc_switch(rc, "enable_switch", "swa");
    c.human.rc.enable_position = switch_position(rc, "enable_position", "down");
    c.human.rc.deadband = rc.number<double>("deadband", 0.05, 0.0, 0.5);
    c.human.rc.max_steer_rad = rc.number<double>("max_steer_rad", 0.4, 0.0, 0.4);
    rc.finish();
    h.finish();
  }
  auto sensor = [&](const char* name, SerialSensorConfig& out, SensorWatch& w, int def_timeout,
                    bool def_required, auto&& sensor_specific) {
    Section x = top.sub(name);
    out.enabled = x.boolean("enabled", true);
    out.device = x.text("device", "", out.enabled);
    out.baud = x.number<int>("baud", 115200, 1200, 4000000);
    w.enabled = out.enabled;
    w.required = x.boolean("required", def_required);
    w.timeout = x.millis("timeout_ms", milliseconds{def_timeout}, 5, 10000);
    sensor_specific(x);
    x.finish();
  };
  sensor("imu", c.imu, s.imu, 50, true, [&](Section& x) {
    Section m = x.sub("mounting");
    constexpr double kPi = 3.14159265358979323846;
    c.imu_mounting.roll_rad = m.number<double>("roll_rad", 0.0, -kPi, kPi);
    c.imu_mounting.pitch_rad = m.number<double>("pitch_rad", 0.0, -kPi, kPi);
    c.imu_mounting.yaw_rad = m.number<double>("yaw_rad", 0.0, -kPi, kPi);
    m.finish();
  });
  sensor("gps", c.gps, s.gps, 500, false, [](Section&) {});
  {
    Section cam = top.sub("camera");
    c.camera.enabled = cam.boolean("enabled", false);
    c.camera.source = cam.text("source", "lcm", false, {"lcm", "video"});
    c.camera.device = cam.text("device", "", c.camera.enabled && c.camera.source == "video");
    c.camera.channel = cam.text("channel", c.camera.channel);
    c.camera.record_hz = cam.number<double>("record_hz", 0.0, 0.0, 30.0);
    if (c.camera.record_hz > 0 && c.camera.source != "video") {
      cam.fail(YAML::Mark::null_mark(), "record_hz",
               "only for camera.source video (an LCM camera's frames are on the bus already)");
    }
    if (c.camera.source == "video") {
      c.camera.jpeg_quality = cam.number<int>("jpeg_quality", 90, 1, 100);
    } else if (cam.has("jpeg_quality")) {
      cam.fail(YAML::Mark::null_mark(), "jpeg_quality",
               "only for camera.source video (an LCM camera's frames are used as they come)");
    }
    s.camera.enabled = c.camera.enabled;
    s.camera.required = cam.boolean("required", false);
    s.camera.timeout = cam.millis("timeout_ms", milliseconds{300}, 5, 10000);
    s.camera_freeze.timeout = cam.millis("freeze_timeout_ms", milliseconds{500}, 0, 10000);
    // Shorter than a frame period would call a healthy camera frozen between two frames.
    if (s.camera_freeze.timeout > Duration::zero() && s.camera_freeze.timeout < s.camera.timeout) {
      cam.fail(YAML::Mark::null_mark(), "freeze_timeout_ms",
               "must be 0 (off) or at least camera.timeout_ms");
    }
    s.camera_freeze.min_distance_m = cam.number<double>("freeze_min_distance_m", 0.25, 0.05, 10.0);
    // The calibration is required with the camera: perception cuts its patches through it.
    Section k = cam.sub("calibration");
    CameraCalibrationConfig& cc = c.camera.calibration;
    const bool need = c.camera.enabled;
    cc.width = k.number<int>("width", 0, need ? 16 : 0, 8192, need);
    cc.height = k.number<int>("height", 0, need ? 16 : 0, 8192, need);
    cc.fx = k.number<double>("fx", 0, need ? 1.0 : 0.0, 1e5, need);
    cc.fy = k.number<double>("fy", 0, need ? 1.0 : 0.0, 1e5, need);
    cc.cx = k.number<double>("cx", 0, 0.0, 8192.0, need);
    cc.cy = k.number<double>("cy", 0, 0.0, 8192.0, need);
    cc.k1 = k.number<double>("k1", 0, -10.0, 10.0);
    cc.k2 = k.number<double>("k2", 0, -10.0, 10.0);
    cc.p1 = k.number<double>("p1", 0, -1.0, 1.0);
    cc.p2 = k.number<double>("p2", 0, -1.0, 1.0);
    cc.k3 = k.number<double>("k3", 0, -10.0, 10.0);
    cc.x_m = k.number<double>("x_m", 0, -2.0, 2.0, need);
    cc.y_m = k.number<double>("y_m", 0, -1.0, 1.0);
    cc.z_m = k.number<double>("z_m", 0, need ? 0.05 : 0.0, 3.0, need);
    cc.pitch_deg = k.number<double>("pitch_deg", 0, -10.0, 89.0, need);
    cc.yaw_deg = k.number<double>("yaw_deg", 0, -180.0, 180.0);
    k.finish();
    cam.finish();
  }
  {
    Section p = top.sub("perception");
    PerceptionConfig& pc = c.perception;
    pc.grid_rows = p.number<int>("grid_rows", 15, 1, 64);
    pc.grid_cols = p.number<int>("grid_cols", 51, 1, 128);
    pc.grid_near_m = p.number<double>("grid_near_m", 1.5, 0.0, 20.0);
    pc.grid_row_step_m = p.number<double>("grid_row_step_m", 0.25, 0.01, 5.0);
    pc.grid_col_step_m = p.number<double>("grid_col_step_m", 0.1, 0.01, 5.0);
    pc.patch_length_m = p.number<double>("patch_length_m", 1.0, 0.05, 5.0);
    pc.patch_width_m = p.number<double>("patch_width_m", 0.66, 0.05, 5.0);
    pc.vehicle_patch_ahead_m = p.number<double>("vehicle_patch_ahead_m", 1.5, 0.0, 20.0);
    pc.predict_ahead_s = p.number<double>("predict_ahead_s", pc.predict_ahead_s, 0.0, 2.0);
    pc.footprint_centre_x_m =
        p.number<double>("footprint_centre_x_m", pc.footprint_centre_x_m, -2.0, 2.0);
    pc.min_visible = p.number<double>("min_visible", pc.min_visible, 0.05, 1.0);
    pc.history_s = p.number<double>("history_s", pc.history_s, 0.1, 30.0);
    pc.max_view_distance_m =
        p.number<double>("max_view_distance_m", pc.max_view_distance_m, 0.5, 50.0);
    pc.history_frames = p.number<int>("history_frames", pc.history_frames, 1, 400);
    p.finish();
  }
  {
    Section v = top.sub("vehicle");
    s.motion_feedback_timeout = v.millis("motion_feedback_timeout_ms", milliseconds{100}, 20, 1000);
    s.system_feedback_timeout =
        v.millis("system_feedback_timeout_ms", milliseconds{500}, 100, 5000);
    s.fault_mask = static_cast<std::uint16_t>(v.number<int>("fault_mask", 0x07FB, 0, 0xFFFF));
    s.driver_fault_mask = static_cast<std::uint8_t>(
        v.number<int>("driver_fault_mask", bridge::hunter::kDriverFaultMask, 0,
                      bridge::hunter::kDriverFaultMask));
    s.driver_fault_action = action(v, "driver_fault_action", "controlled_stop");
    s.bms_alarm_action = action(v, "bms_alarm_action", "controlled_stop");
    s.enable.retry = v.millis("enable_retry_ms", milliseconds{1000}, 100, 60000);
    s.mode_grace = v.millis("mode_grace_ms", milliseconds{1000}, 0, 60000);
    c.rolling_count_max_step =
        static_cast<std::uint8_t>(v.number<int>("rolling_count_max_step", 3, 1, 16));
    s.foreign_command_hold = v.millis("foreign_command_hold_ms", milliseconds{1000}, 100, 60000);
    s.tx_block_limit = static_cast<std::uint32_t>(v.number<int>("tx_block_limit", 5, 1, 100));
    c.geometry.wheelbase_m = v.number<double>("wheelbase_m", c.geometry.wheelbase_m, 0.1, 5.0);
    c.geometry.track_m = v.number<double>("track_m", c.geometry.track_m, 0.1, 5.0);
    v.finish();
  }
  {
    // Limits have no defaults: a profile must state every one.
    Section l = top.sub("limits");
    EnvelopeLimits& e = s.limits;
    e.max_speed_fwd_mps = l.number<double>("max_speed_fwd_mps", 0, 0.0, 4.8, true);
    e.max_speed_rev_mps = l.number<double>("max_speed_rev_mps", 0, 0.0, 4.8, true);
    e.max_steer_rad = l.number<double>("max_steer_rad", 0, 0.0, 0.4, true);
    e.max_accel_mps2 = l.number<double>("max_accel_mps2", 0, 0.01, 10.0, true);
    e.max_decel_mps2 = l.number<double>("max_decel_mps2", 0, 0.01, 10.0, true);
    e.max_jerk_mps3 = l.number<double>("max_jerk_mps3", 0, 0.1, 1000.0, true);
    e.max_steer_rate_radps = l.number<double>("max_steer_rate_radps", 0, 0.01, 10.0, true);
    e.stop_decel_mps2 = l.number<double>("stop_decel_mps2", 0, 0.1, 10.0, true);
    // Above zero: a measured speed is never exactly 0, so standstill would never be reached.
    s.standstill_mps = l.number<double>("standstill_mps", 0.05, 0.005, 0.5);
    e.ramp_resync_mps = l.number<double>("ramp_resync_mps", 0.2, 0.01, 2.0);
    l.finish();
  }
  {
    Section d = top.sub("degradation");
    s.imu_stale_cap_mps = d.number<double>("imu_stale_cap_mps", 1.0, 0.0, 4.8);
    s.camera_stale_cap_mps = d.number<double>("camera_stale_cap_mps", 1.0, 0.0, 4.8);
    s.gps_stale_cap_mps = d.number<double>("gps_stale_cap_mps", 0.0, 0.0, 4.8);
    s.no_representation_cap_mps = d.number<double>("no_representation_cap_mps", 0.5, 0.0, 4.8);
    s.unknown_terrain_cap_mps = d.number<double>("unknown_terrain_cap_mps", 0.5, 0.0, 4.8);
    s.unknown_terrain_hold = d.millis("unknown_terrain_hold_ms", milliseconds{1000}, 0, 60000);
    s.vehicle_warning_cap_mps = d.number<double>("vehicle_warning_cap_mps", 1.0, 0.0, 4.8);
    s.fault_clear_hold = d.millis("fault_clear_hold_ms", milliseconds{1000}, 0, 60000);
    d.finish();
  }
  read_model_filter(top, c);
  {
    Section t = top.sub("telemetry");
    c.telemetry.lcm_url = t.text("lcm_url", c.telemetry.lcm_url);
    c.telemetry.health_period = t.millis("health_period_ms", milliseconds{1000}, 100, 60000);
    c.telemetry.supervisor_period = t.millis("supervisor_period_ms", milliseconds{100}, 20, 10000);
    c.telemetry.raw_can = t.boolean("raw_can", true);
    c.telemetry.raw_serial = t.boolean("raw_serial", true);
    t.finish();
  }
  {
    Section a = top.sub("auth");
    c.auth.key_file = a.text("key_file", "");
    a.finish();
    if (c.human.source == HumanSource::kLcm && c.auth.key_file.empty()) {
      top.fail(YAML::Mark::null_mark(), "human.source",
               "lcm teleop needs auth.key_file (messages are authenticated)");
    }
  }
  {
    Section f = top.sub("fault_clear");
    c.fault_clear.lcm_channel = f.text("lcm_channel", "");
    if (!c.fault_clear.lcm_channel.empty() && c.auth.key_file.empty()) {
      f.fail(YAML::Mark::null_mark(), "lcm_channel",
             "fault clear over LCM needs auth.key_file (messages are authenticated)");
    }
    c.fault_clear.rc_switch = rc_switch(f, "rc_switch", "none");
    c.fault_clear.rc_position = switch_position(f, "rc_position", "up");
    if (c.fault_clear.rc_switch != bridge::human::RcSwitch::kNone &&
        c.fault_clear.rc_switch == c.human.rc.enable_switch) {
      f.fail(YAML::Mark::null_mark(), "rc_switch", "is the engage switch (human.rc.enable_switch)");
    }
    s.fault_clear.retry = f.millis("retry_ms", milliseconds{1000}, 100, 60000);
    s.fault_clear.code = static_cast<std::uint8_t>(f.number<int>("code", 0x00, 0, 0xFF));
    f.finish();
  }
  autonomy(top, c);
  {
    Section w = top.sub("watchdog");
    c.watchdog.stall_timeout = w.millis("stall_timeout_ms", milliseconds{200}, 40, 10000);
    w.finish();
  }
  planner_section(top, c);
  top.finish();
  return c;
}

DaemonConfig parse_node(YAML::Node root, const std::string& name,
                        const std::vector<std::string>& overrides) {
  if (!root.IsMap() && !root.IsNull())
    throw ConfigError(name + ": the top level must be a mapping");
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  std::set<std::string> overridden;
  for (const auto& ov : overrides) {
    apply_override(root, ov);
    overridden.insert(ov.substr(0, ov.find('=')));
  }
  return build(root, name, overridden);
}

}  // namespace

DaemonConfig parse_config(std::string_view yaml_text, const std::string& name,
                          const std::vector<std::string>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(where(name, e.mark) + e.msg);
  }
  return parse_node(root, name, overrides);
}

DaemonConfig load_config(const std::string& path, const std::vector<std::string>& overrides) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open configuration file");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_config(ss.str(), path, overrides);
}

}  // namespace cahsor::daemon
