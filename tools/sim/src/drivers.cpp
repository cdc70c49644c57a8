#include "cahsor/sim/drivers.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace cahsor::sim {

std::vector<Segment> ManeuverDriver::parse(const std::string& spec) {
  std::vector<Segment> out;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    Segment s{};
    char c1 = 0, c2 = 0;
    std::stringstream is(item);
    if (!(is >> s.duration >> c1 >> s.speed >> c2 >> s.steer) || c1 != ':' || c2 != ':' ||
        s.duration <= 0) {
      throw std::invalid_argument("maneuver segment '" + item + "': expected DURATION:SPEED:STEER");
    }
    out.push_back(s);
  }
  if (out.empty()) throw std::invalid_argument("maneuver: no segments");
  return out;
}

DriveCommand ManeuverDriver::command(const TruthState&, double t) {
  double t0 = 0;
  for (const auto& s : segs_) {
    if (t < t0 + s.duration) return {s.speed, s.steer};
    t0 += s.duration;
  }
  return {0, 0};
}

bool ManeuverDriver::done(double t) const {
  double total = 0;
  for (const auto& s : segs_)
    total += s.duration;
  return t >= total;
}

double pursuit_steer(const TruthState& s, double tx, double ty, double wheelbase,
                     double max_steer) {
  const double dx = tx - s.pos.x, dy = ty - s.pos.y;
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  const double fx = c * dx + sn * dy, fy = -sn * dx + c * dy;
  const double ld = std::max(1.0, std::hypot(fx, fy));
  const double alpha = std::atan2(fy, fx);
  const double steer = std::atan(2.0 * wheelbase * std::sin(alpha) / std::min(ld, 3.0));
  return std::clamp(steer, -max_steer, max_steer);
}

DriveCommand LineDriver::command(const TruthState& s, double) {
  if (!started_) {
    started_ = true;
    x0_ = s.pos.x;
    y0_ = s.pos.y;
    yaw0_ = s.yaw;
  }
  // The point 3 m ahead of the vehicle's projection onto the line.
  const double c = std::cos(yaw0_), sn = std::sin(yaw0_);
  const double along = (s.pos.x - x0_) * c + (s.pos.y - y0_) * sn + 3.0;
  return {speed_,
          pursuit_steer(s, x0_ + along * c, y0_ + along * sn, v_.wheelbase, v_.max_steer_inner)};
}

// ---------------------------------------------------------------- data collection
CollectDriver::CollectDriver(const Terrain& terrain, const VehicleParams& v, std::uint64_t seed)
    : terrain_(terrain), v_(v), rng_(hash64(seed ^ 0xC011ull)) {}

void CollectDriver::pick_target(const TruthState& s) {
  std::uniform_real_distribution<double> ux(2.0, terrain_.width() - 2.0),
      uy(2.0, terrain_.depth() - 2.0);
  for (int attempt = 0; attempt < 64; ++attempt) {
    const double x = ux(rng_), y = uy(rng_);
    if (!terrain_.kind_at(x, y).training) continue;
    const double d = std::hypot(x - s.pos.x, y - s.pos.y);
    if (d < 6.0) continue;
    bool clear = true;  // the straight route must stay on training terrain
    for (double f = 0; f <= 1.0 && clear; f += 0.5 / d) {
      clear = terrain_.kind_at(s.pos.x + f * (x - s.pos.x), s.pos.y + f * (y - s.pos.y)).training;
    }
    if (!clear && attempt < 60) continue;
    tx_ = x;
    ty_ = y;
    break;
  }
  std::uniform_real_distribution<double> sp(1.5, v_.max_speed);
  cruise_ = sp(rng_);
}

void CollectDriver::pick_manoeuvre(double t) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double r = u(rng_);
  kind_ = r < 0.45 ? 0 : r < 0.7 ? 1 : r < 0.9 ? 2 : 3;
  m_dir_ = u(rng_) < 0.5 ? -1.0 : 1.0;
  m_freq_ = 0.3 + 0.9 * u(rng_);
  const double len = kind_ == 0   ? 3.0 + 5.0 * u(rng_)
                     : kind_ == 1 ? 0.6 + 1.2 * u(rng_)
                                  : 1.5 + 2.5 * u(rng_);
  m_end_ = t + len;
  // Hard turns and slaloms mostly near full speed: that is where the failure modes live.
  std::uniform_real_distribution<double> sp(kind_ == 1 || kind_ == 2 ? 3.5 : 1.5, v_.max_speed);
  cruise_ = sp(rng_);
}

DriveCommand CollectDriver::command(const TruthState& s, double t) {
  if (t >= m_end_) pick_manoeuvre(t);
  if (std::hypot(tx_ - s.pos.x, ty_ - s.pos.y) < 3.0 || (tx_ == 0 && ty_ == 0)) pick_target(s);
  const double margin = 4.0;  // near the border or on held-out terrain: head for the target
  const bool unsafe = s.pos.x < margin || s.pos.y < margin || s.pos.x > terrain_.width() - margin ||
                      s.pos.y > terrain_.depth() - margin;
  // Look 2 m ahead: a manoeuvre that would carry the vehicle onto held-out terrain is cut short.
  const double ax = s.pos.x + 2.0 * std::cos(s.yaw), ay = s.pos.y + 2.0 * std::sin(s.yaw);
  const bool heading_out =
      !terrain_.kind_at(ax, ay).training || !terrain_.kind_at(s.pos.x, s.pos.y).training;
  const double track = pursuit_steer(s, tx_, ty_, v_.wheelbase, v_.max_steer_inner);
  if (unsafe || heading_out || kind_ == 0) return {cruise_, track};
  switch (kind_) {
    case 1:
      return {cruise_, m_dir_ * v_.max_steer_inner};
    case 2:
      return {cruise_, m_dir_ * v_.max_steer_inner * std::sin(2 * M_PI * m_freq_ * t)};
    default: {
      // Brake hard to a crawl, then full throttle.
      const double phase = std::fmod(t, 2.0);
      return {phase < 0.8 ? 0.3 : v_.max_speed, track};
    }
  }
}

// ---------------------------------------------------------------- aggressive human
AggressiveHuman::AggressiveHuman(const Terrain& terrain, const VehicleParams& v, int laps)
    : terrain_(terrain), v_(v), laps_(laps) {}

DriveCommand AggressiveHuman::command(const TruthState& s, double) {
  const auto& wps = terrain_.course().waypoints;
  if (wps.empty()) return {0, 0};
  const auto& w = wps[wp_ % wps.size()];
  if (std::hypot(w[0] - s.pos.x, w[1] - s.pos.y) < 3.0) {
    wp_ = (wp_ + 1) % wps.size();
    if (wp_ == 1 % wps.size()) ++lap_;
  }
  const auto& tw = wps[wp_ % wps.size()];
  // Aggressive: twice the pursuit gain, so corners are taken at full lock without slowing.
  const double steer =
      std::clamp(2.0 * pursuit_steer(s, tw[0], tw[1], v_.wheelbase, v_.max_steer_inner),
                 -v_.max_steer_inner, v_.max_steer_inner);
  // Only when the waypoint is close and well off the nose (about to orbit it on a slippery
  // surface) does the human lift off.
  const double dx = tw[0] - s.pos.x, dy = tw[1] - s.pos.y;
  const double bearing = std::atan2(dy, dx) - s.yaw;
  const double off = std::abs(std::atan2(std::sin(bearing), std::cos(bearing)));
  const bool orbiting = std::hypot(dx, dy) < 6.0 && off > 1.2;
  return {orbiting ? 2.0 : v_.max_speed, steer};
}

// ---------------------------------------------------------------- joystick replay
JoystickReplay::JoystickReplay(const std::string& csv_path, const VehicleParams& v) : v_(v) {
  std::ifstream in(csv_path);
  if (!in) throw ConfigError(csv_path + ": cannot open");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#' || line[0] == 't') continue;
    std::array<double, 3> r{};
    char c1 = 0, c2 = 0;
    std::stringstream ss(line);
    if (!(ss >> r[0] >> c1 >> r[1] >> c2 >> r[2]) || c1 != ',' || c2 != ',') {
      throw ConfigError(csv_path + ":" + std::to_string(n) + ": expected t,throttle,steer");
    }
    if (!rows_.empty() && r[0] < rows_.back()[0]) {
      throw ConfigError(csv_path + ":" + std::to_string(n) + ": time goes backwards");
    }
    rows_.push_back(r);
  }
  if (rows_.empty()) throw ConfigError(csv_path + ": no samples");
}

DriveCommand JoystickReplay::command(const TruthState&, double t) {
  auto it = std::lower_bound(rows_.begin(), rows_.end(), t,
                             [](const std::array<double, 3>& r, double x) { return r[0] < x; });
  std::array<double, 3> r;
  if (it == rows_.begin()) {
    r = rows_.front();
  } else if (it == rows_.end()) {
    r = rows_.back();
  } else {
    const auto& a = *(it - 1);
    const auto& b = *it;
    const double f = b[0] > a[0] ? (t - a[0]) / (b[0] - a[0]) : 0.0;
    r = {t, a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])};
  }
  return {std::clamp(r[1], -1.0, 1.0) * v_.max_speed,
          std::clamp(r[2], -1.0, 1.0) * v_.max_steer_inner};
}

}  // namespace cahsor::sim
