#include "truth_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/dataset/lcm_log.hpp"
#include "cahsor/dataset/npy.hpp"
#include "cahsor/dataset/samples.hpp"
#include "cahsor/gps_fix_t.hpp"
#include "cahsor/sim_truth_t.hpp"

namespace cahsor::dataset {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Truth {
  double t = 0;
  double x = 0, y = 0, yaw = 0;  // rear-axle centre, sim ENU
  double tilt_cos = 1;
  double forward = 0, left = 0;  // rear-axle centre velocity, body frame
  double sliding = 0, roll = 0, bump = 0;
  bool training = true, reset = false;
  int wheels = 4;
};

class Series {
 public:
  void add(double truth, double data) {
    t_.push_back(truth);
    d_.push_back(data);
  }
  Agreement result() const {
    Agreement a;
    a.n = t_.size();
    if (a.n == 0) return a;
    double se = 0, sa = 0, sb = 0, mt = 0, md = 0;
    for (std::size_t i = 0; i < a.n; ++i) {
      const double e = d_[i] - t_[i];
      se += e * e;
      sa += std::abs(e);
      sb += e;
      a.max_abs = std::max(a.max_abs, std::abs(e));
      mt += t_[i];
      md += d_[i];
    }
    const double n = static_cast<double>(a.n);
    a.mae = sa / n;
    a.rmse = std::sqrt(se / n);
    a.bias = sb / n;
    mt /= n;
    md /= n;
    double ct = 0, cd = 0, cc = 0;
    for (std::size_t i = 0; i < a.n; ++i) {
      cc += (t_[i] - mt) * (d_[i] - md);
      ct += (t_[i] - mt) * (t_[i] - mt);
      cd += (d_[i] - md) * (d_[i] - md);
    }
    a.correlation = ct > 0 && cd > 0 ? cc / std::sqrt(ct * cd) : 0.0;
    a.truth_mean = mt;
    std::vector<double> s = t_;
    std::sort(s.begin(), s.end());
    a.truth_p90 = s[std::min(s.size() - 1, static_cast<std::size_t>(0.9 * n))];
    return a;
  }

 private:
  std::vector<double> t_, d_;
};

std::vector<Truth> read_truth(const std::string& path, double ahead, std::array<double, 2>& offset,
                              const std::optional<bridge::gps::Geodetic>& dataset_origin,
                              std::vector<std::pair<double, bool>>& rtk_fixed) {
  LogFile log(path);
  LogParser& p = log.parser();
  std::vector<Truth> out;
  bool have_offset = false;
  LogEvent ev;
  while (p.next(ev)) {
    if (ev.channel == "CAHSOR_GPS") {
      gps_fix_t g{};
      if (g.decode(ev.data.data(), 0, static_cast<int>(ev.data.size())) < 0) continue;
      rtk_fixed.emplace_back(static_cast<double>(g.t_ns) * 1e-9,
                             g.fix_type == gps_fix_t::FIX_RTK_FIXED);
      if (have_offset || !dataset_origin || !g.enu_valid) continue;
      // The simulator's own ENU frame against the dataset's: one fix in both.
      const bridge::gps::LocalEnuFrame f(*dataset_origin);
      const auto e = f.to_enu({g.latitude_deg, g.longitude_deg, g.altitude_m});
      offset = {e[0] - g.enu_m[0], e[1] - g.enu_m[1]};
      have_offset = true;
      continue;
    }
    if (ev.channel != "CAHSOR_SIM_TRUTH") continue;
    sim_truth_t m{};
    if (m.decode(ev.data.data(), 0, static_cast<int>(ev.data.size())) !=
        static_cast<int>(ev.data.size()))
      throw std::runtime_error(path + ": byte " + std::to_string(ev.offset) +
                               ": undecodable sim_truth_t");
    Truth t;
    t.t = static_cast<double>(m.t_ns) * 1e-9;
    t.yaw = m.rpy_rad[2];
    t.x = m.pos_enu_m[0] - std::cos(t.yaw) * ahead;
    t.y = m.pos_enu_m[1] - std::sin(t.yaw) * ahead;
    t.tilt_cos = std::cos(m.rpy_rad[0]) * std::cos(m.rpy_rad[1]);
    t.forward = m.vel_body_mps[0];
    t.left = m.vel_body_mps[1] - m.gyro_radps[2] * ahead;
    t.sliding = m.sliding_mps;
    t.roll = m.roll_metric;
    t.bump = m.bumpiness;
    t.training = m.training_terrain;
    t.reset = m.reset;
    t.wheels = m.wheels_on_ground;
    out.push_back(t);
  }
  if (!have_offset) offset = {0, 0};
  return out;
}

std::optional<bridge::gps::Geodetic> manifest_origin(const std::string& dir) {
  std::ifstream f(fs::path(dir) / "manifest.json");
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string m = ss.str();
  const auto k = m.find("\"enu_origin\": [", m.find("\"logs\""));
  if (k == std::string::npos) return std::nullopt;
  bridge::gps::Geodetic g;
  if (std::sscanf(m.c_str() + k + 15, "%lf, %lf, %lf", &g.lat_deg, &g.lon_deg, &g.height_m) != 3)
    return std::nullopt;
  return g;
}

template <typename T>
std::vector<T> values(const NpyArray& a) {
  std::vector<T> v(a.data.size() / sizeof(T));
  std::memcpy(v.data(), a.data.data(), v.size() * sizeof(T));
  return v;
}

std::string row(const char* name, const Agreement& a, const char* unit) {
  char b[256];
  std::snprintf(
      b, sizeof b,
      "  %-18s n %5zu  MAE %8.4f  RMSE %8.4f  max %8.4f  bias %+8.4f  r %.3f  (truth mean "
      "%.4f, p90 %.4f) %s\n",
      name, a.n, a.mae, a.rmse, a.max_abs, a.bias, a.correlation, a.truth_mean, a.truth_p90, unit);
  return b;
}

std::string frow(const char* name, const FlagAgreement& f) {
  char b[200];
  std::snprintf(b, sizeof b,
                "  %-10s flagged %5zu  truth says %5zu  both %5zu  flagged without truth %5zu\n",
                name, f.flagged, f.truth, f.both, f.flagged_false);
  return b;
}

}  // namespace

std::string TruthReport::describe() const {
  std::string s = "samples " + std::to_string(samples) + ", compared " + std::to_string(compared) +
                  " (pose valid, no rollover, wheels on the ground, no discontinuity)\n";
  s += row("position", position_m, "m");
  s += row("position RTK fixed", position_rtk_fixed_m, "m");
  s += row("heading", heading_rad, "rad");
  s += row("speed forward", speed_forward_mps, "m/s");
  s += row("speed left", speed_left_mps, "m/s");
  s += row("sliding", sliding_mps, "m/s");
  s += row("roll", roll_radps2, "rad/s^2");
  s += row("bumpiness", bumpiness_mps3, "m/s^3");
  s += frow("rollover", rollover);
  s += frow("airborne", airborne);
  s += frow("held_out", held_out);
  return s;
}

TruthReport check_against_truth(const std::string& dataset_dir, const std::string& sim_log,
                                double horizon_s, double label_window_s, double ahead,
                                const std::string& csv) {
  std::ofstream out;
  if (!csv.empty()) {
    out.open(csv);
    out << "t,flags,pos_err,yaw_err,vf_truth,vf,vl_truth,vl,slide_truth,slide,roll_truth,roll,"
           "bump_truth,bump\n";
  }
  TruthReport r;
  std::array<double, 2> off{};
  std::vector<std::pair<double, bool>> fixed;  // (reception time, RTK fixed)
  const std::vector<Truth> truth =
      read_truth(sim_log, ahead, off, manifest_origin(dataset_dir), fixed);
  // RTK fixed throughout the last 10 s before t: the receiver's float errors are its own,
  // decimetres, and the simulated receiver's error decays with a 5 s time constant after it.
  auto rtk_fixed = [&](double t) {
    bool any = false;
    for (auto it = std::lower_bound(fixed.begin(), fixed.end(), std::make_pair(t - 10.0, false));
         it != fixed.end() && it->first <= t + 0.2; ++it) {
      if (!it->second) return false;
      any = true;
    }
    return any;
  };
  if (truth.empty()) throw std::runtime_error(sim_log + ": no CAHSOR_SIM_TRUTH");
  auto at = [&](double t) -> std::size_t {
    auto it = std::lower_bound(truth.begin(), truth.end(), t - 1e-6,
                               [](const Truth& a, double x) { return a.t < x; });
    return std::min<std::size_t>(static_cast<std::size_t>(it - truth.begin()), truth.size() - 1);
  };
  std::vector<fs::path> shards;
  for (const auto& e : fs::directory_iterator(dataset_dir))
    if (e.is_directory() && e.path().filename().string().rfind("shard-", 0) == 0)
      shards.push_back(e.path());
  std::sort(shards.begin(), shards.end());
  Series pos, pos_fixed, head, vf, vl, sl, ro, bu;
  for (const auto& d : shards) {
    const auto time = values<double>(read_npy((d / "time_s.npy").string()));
    const auto pose = values<double>(read_npy((d / "pose.npy").string()));
    const auto vel = values<float>(read_npy((d / "velocity.npy").string()));
    const auto lab = values<float>(read_npy((d / "labels.npy").string()));
    const auto flags = values<std::uint32_t>(read_npy((d / "flags.npy").string()));
    for (std::size_t i = 0; i < time.size(); ++i) {
      ++r.samples;
      const double t = time[i], tau = t + horizon_s;
      const std::size_t a = at(t), b = at(tau);
      // Truth for the flags.
      bool rolled = false, lifted = false;
      for (std::size_t k = at(t - 2.0); k <= b; ++k)
        rolled = rolled || truth[k].tilt_cos < std::cos(45.0 * kPi / 180.0) || truth[k].reset;
      // Two or more wheels off (one wheel hopping on rocks is terrain, not lift-off).
      for (std::size_t k = a; k <= b; ++k)
        lifted = lifted || truth[k].wheels <= 2;
      const bool held = !truth[b].training;
      const std::uint32_t f = flags[i];
      auto count = [](FlagAgreement& fa, bool mine, bool real) {
        fa.flagged += mine;
        fa.truth += real;
        fa.both += mine && real;
        fa.flagged_false += mine && !real;
      };
      count(r.rollover, (f & flag::kRollover) != 0, rolled);
      count(r.airborne, (f & flag::kAirborne) != 0, lifted);
      count(r.held_out, (f & flag::kHeldOut) != 0, held);
      constexpr std::uint32_t kSkip =
          flag::kRollover | flag::kAirborne | flag::kDiscontinuity | flag::kPoseInvalid;
      if ((f & kSkip) != 0 || rolled || lifted) continue;
      ++r.compared;
      const Truth& ta = truth[a];
      const double* p = &pose[i * 10];
      const double pe = std::hypot(p[0] - (ta.x + off[0]), p[1] - (ta.y + off[1]));
      pos.add(0.0, pe);
      if (rtk_fixed(t)) pos_fixed.add(0.0, pe);
      head.add(0.0, std::remainder(p[2] - ta.yaw, 2 * kPi));
      vf.add(ta.forward, vel[i * 2]);
      vl.add(ta.left, vel[i * 2 + 1]);
      // The labels' window (tau - w, tau] on the truth's own ticks.
      double left = 0;
      int n = 0;
      for (std::size_t k = at(tau - label_window_s + 1e-6); k <= b; ++k, ++n)
        left += truth[k].left;
      sl.add(n > 0 ? left / n : 0.0, lab[i * 3]);
      ro.add(truth[b].roll, lab[i * 3 + 1]);
      bu.add(truth[b].bump, lab[i * 3 + 2]);
      if (out.is_open()) {
        out << t << ',' << f << ',' << std::hypot(p[0] - (ta.x + off[0]), p[1] - (ta.y + off[1]))
            << ',' << std::remainder(p[2] - ta.yaw, 2 * kPi) << ',' << ta.forward << ','
            << vel[i * 2] << ',' << ta.left << ',' << vel[i * 2 + 1] << ','
            << (n > 0 ? left / n : 0.0) << ',' << lab[i * 3] << ',' << truth[b].roll << ','
            << lab[i * 3 + 1] << ',' << truth[b].bump << ',' << lab[i * 3 + 2] << '\n';
      }
    }
  }
  r.position_m = pos.result();
  r.position_rtk_fixed_m = pos_fixed.result();
  r.heading_rad = head.result();
  r.speed_forward_mps = vf.result();
  r.speed_left_mps = vl.result();
  r.sliding_mps = sl.result();
  r.roll_radps2 = ro.result();
  r.bumpiness_mps3 = bu.result();
  return r;
}

}  // namespace cahsor::dataset
