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
CollectDriver::CollectDriver(const Terrain& terrain, const VehicleParams& v, std::uint64_t seed,
                             bool every_terrain)
    : terrain_(terrain),
      v_(v),
      rng_(hash64(seed ^ (every_terrain ? 0xE4B1ull : 0xC011ull))),
      every_terrain_(every_terrain) {}

bool CollectDriver::drivable(double x, double y) const {
  return every_terrain_ || terrain_.kind_at(x, y).training;
}

bool CollectDriver::route_clear(double x0, double y0, double x1, double y1) const {
  const double d = std::hypot(x1 - x0, y1 - y0);
  for (double f = 0; f <= 1.0; f += 0.5 / std::max(d, 0.5)) {
    if (!drivable(x0 + f * (x1 - x0), y0 + f * (y1 - y0))) return false;
  }
  return true;
}

void CollectDriver::nearest_training_cell(const TruthState& s, double& x, double& y) const {
  const double cs = terrain_.cell_size();
  double best = 1e18;
  for (int cell = 0; cell < terrain_.rows() * terrain_.cols(); ++cell) {
    if (!every_terrain_ && !terrain_.kind_of_cell(cell).training) continue;
    const double cx = (cell % terrain_.cols() + 0.5) * cs, cy = (cell / terrain_.cols() + 0.5) * cs;
    const double d = std::hypot(cx - s.pos.x, cy - s.pos.y);
    if (d < best) {
      best = d;
      x = cx;
      y = cy;
    }
  }
}

void CollectDriver::pick_target(const TruthState& s) {
  std::uniform_real_distribution<double> ux(2.0, terrain_.width() - 2.0),
      uy(2.0, terrain_.depth() - 2.0);
  // A target on training terrain at least 6 m away whose straight route stays on training
  // terrain; failing that (cornered by held-out cells), the nearest training cell's centre.
  bool found = false;
  if (every_terrain_) {
    // Exploring: every other target inside a held-out cell, so that an evaluation drive sees
    // as much unknown terrain as known.
    std::vector<int> held;
    for (int cell = 0; cell < terrain_.rows() * terrain_.cols(); ++cell)
      if (!terrain_.kind_of_cell(cell).training) held.push_back(cell);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (!held.empty() && u(rng_) < 0.5) {
      const int cell =
          held[static_cast<std::size_t>(u(rng_) * static_cast<double>(held.size())) % held.size()];
      const double cs = terrain_.cell_size();
      tx_ = (cell % terrain_.cols() + 0.15 + 0.7 * u(rng_)) * cs;
      ty_ = (cell / terrain_.cols() + 0.15 + 0.7 * u(rng_)) * cs;
      found = std::hypot(tx_ - s.pos.x, ty_ - s.pos.y) >= 3.0;
    }
  }
  for (int attempt = 0; attempt < 200 && !found; ++attempt) {
    const double x = ux(rng_), y = uy(rng_);
    if (std::hypot(x - s.pos.x, y - s.pos.y) < 6.0 || !route_clear(s.pos.x, s.pos.y, x, y))
      continue;
    tx_ = x;
    ty_ = y;
    found = true;
  }
  if (!found) nearest_training_cell(s, tx_, ty_);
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

double CollectDriver::held_out_ahead(const TruthState& s) const {
  // Straight on and 45 degrees either way (where a hard turn or a slide would go), farther at
  // speed.
  const double look = 1.5 + 0.7 * std::abs(s.speed);
  double out_at = 1e9;
  for (const double off : {0.0, 0.8, -0.8}) {
    for (double d = 0.5; d <= look && d < out_at; d += 0.5) {
      if (!drivable(s.pos.x + d * std::cos(s.yaw + off), s.pos.y + d * std::sin(s.yaw + off)))
        out_at = d;
    }
  }
  return out_at;
}

DriveCommand CollectDriver::leave_held_out(const TruthState& s) {
  // Out the shortest way, to 2 m inside the nearest training ground, at walking pace; backing
  // out straight when that is behind (it drove in head first), as a driver would.
  double best = 1e9;
  for (int k = 0; k < 16; ++k) {
    const double a = k * M_PI / 8;
    for (double d = 0.5; d < best && d < 20; d += 0.5) {
      const double x = s.pos.x + d * std::cos(a), y = s.pos.y + d * std::sin(a);
      if (terrain_.cell_at(x, y) >= 0 && drivable(x, y)) {
        best = d;
        tx_ = s.pos.x + (d + 2) * std::cos(a);
        ty_ = s.pos.y + (d + 2) * std::sin(a);
      }
    }
  }
  if (best >= 1e9) nearest_training_cell(s, tx_, ty_);
  if (behind(s, tx_, ty_)) return {-1.0, 0.0};
  return {1.5, pursuit_steer(s, tx_, ty_, v_.wheelbase, v_.max_steer_inner)};
}

bool CollectDriver::behind(const TruthState& s, double x, double y) {
  const double b = std::atan2(y - s.pos.y, x - s.pos.x) - s.yaw;
  return std::abs(std::atan2(std::sin(b), std::cos(b))) > 1.75;
}

DriveCommand CollectDriver::command(const TruthState& s, double t) {
  if (t >= m_end_) pick_manoeuvre(t);
  // On held-out terrain or off the course (a slide carried it there): leave it first, then a
  // fresh target.
  if (!drivable(s.pos.x, s.pos.y) || terrain_.cell_at(s.pos.x, s.pos.y) < 0) {
    leaving_ = true;
    return leave_held_out(s);
  }
  if (leaving_ || std::hypot(tx_ - s.pos.x, ty_ - s.pos.y) < 3.0 || (tx_ == 0 && ty_ == 0)) {
    leaving_ = false;
    pick_target(s);
  }
  const double margin = 4.0;  // near the border: head for the target
  const bool unsafe = s.pos.x < margin || s.pos.y < margin || s.pos.x > terrain_.width() - margin ||
                      s.pos.y > terrain_.depth() - margin;
  // Held-out ground ahead: the manoeuvre is cut short; the vehicle brakes (to a crawl a metre
  // off it) and steers for a target whose route is clear, backing away first when the target
  // is behind and the held-out ground close.
  const double out_at = held_out_ahead(s);
  if (out_at < 1e9) {
    if (!route_clear(s.pos.x, s.pos.y, tx_, ty_)) pick_target(s);
    if (out_at <= 1.5 && behind(s, tx_, ty_)) return {-1.0, 0.0};
    const double brake = std::sqrt(2.0 * 0.75 * v_.max_decel * std::max(0.0, out_at - 1.0));
    return {std::clamp(brake, 0.5, std::min(cruise_, 2.0)),
            pursuit_steer(s, tx_, ty_, v_.wheelbase, v_.max_steer_inner)};
  }
  const double track = pursuit_steer(s, tx_, ty_, v_.wheelbase, v_.max_steer_inner);
  if (unsafe || kind_ == 0) return {cruise_, track};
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
