#include "cahsor/dataset/pose_track.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Dense>

#include "cahsor/features/footprint.hpp"

namespace cahsor::dataset {

namespace {

double wrap(double a) {
  return std::remainder(a, 2 * std::numbers::pi);
}

// Inputs on the grid.
struct GridInput {
  double yaw_rate_raw = 0;  // world-vertical rate from the gyro (bias not removed)
  double roll = 0, pitch = 0;
  double fx = 0, fy = 0;  // specific force, horizontal components in the level frame, m/s²
  bool wheel = false;     // wheel speed known (interpolated between 0x221 frames)
  double wheel_speed = 0, steer = 0;
};

// Per-grid index lists of the GNSS fixes and 0x221 frames that fall on it.
struct Events {
  std::vector<std::vector<std::size_t>> fixes;
  std::vector<std::vector<std::size_t>> wheels;
};

// Specific force in the level frame (R_LB f, R_LB = Ry(pitch) Rx(roll)), horizontal part.
void level_force(const ImuRecord& s, double& fx, double& fy) {
  const double cr = std::cos(s.roll), sr = std::sin(s.roll);
  const double cp = std::cos(s.pitch), sp = std::sin(s.pitch);
  const auto& f = s.accel;
  fx = cp * f[0] + sp * (sr * f[1] + cr * f[2]);
  fy = cr * f[1] - sr * f[2];
}

double world_yaw_rate(const ImuRecord& s) {
  // Z-Y-X Euler kinematics: yaw rate = (sin(roll) wy + cos(roll) wz) / cos(pitch).
  const double c = std::max(std::cos(s.pitch), 0.2);
  return (std::sin(s.roll) * s.gyro[1] + std::cos(s.roll) * s.gyro[2]) / c;
}

std::vector<GridInput> grid_inputs(const Recording& rec, double t0, double h, std::size_t n) {
  std::vector<GridInput> in(n);
  std::size_t j = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = t0 + h * static_cast<double>(k);
    while (j + 1 < rec.imu.size() && rec.imu[j + 1].t <= t)
      ++j;
    const ImuRecord& a = rec.imu[j];
    GridInput& g = in[k];
    if (j + 1 < rec.imu.size() && rec.imu[j + 1].t > a.t) {
      const ImuRecord& b = rec.imu[j + 1];
      const double f = std::clamp((t - a.t) / (b.t - a.t), 0.0, 1.0);
      g.yaw_rate_raw = (1 - f) * world_yaw_rate(a) + f * world_yaw_rate(b);
      g.roll = (1 - f) * a.roll + f * b.roll;
      g.pitch = (1 - f) * a.pitch + f * b.pitch;
      double ax = 0, ay = 0, bx = 0, by = 0;
      level_force(a, ax, ay);
      level_force(b, bx, by);
      g.fx = (1 - f) * ax + f * bx;
      g.fy = (1 - f) * ay + f * by;
    } else {
      g.yaw_rate_raw = world_yaw_rate(a);
      g.roll = a.roll;
      g.pitch = a.pitch;
      level_force(a, g.fx, g.fy);
    }
  }
  j = 0;
  const auto& w = rec.wheel;
  for (std::size_t k = 0; k < n && !w.empty(); ++k) {
    const double t = t0 + h * static_cast<double>(k);
    while (j + 1 < w.size() && w[j + 1].t <= t)
      ++j;
    if (j + 1 < w.size() && w[j].t <= t && w[j + 1].t - w[j].t <= 0.1) {
      const double f = (t - w[j].t) / (w[j + 1].t - w[j].t);
      in[k].wheel = true;
      in[k].wheel_speed = (1 - f) * w[j].speed + f * w[j + 1].speed;
      in[k].steer = (1 - f) * w[j].steer + f * w[j + 1].steer;
    } else if (std::abs(w[j].t - t) <= 0.05) {
      in[k].wheel = true;
      in[k].wheel_speed = w[j].speed;
      in[k].steer = w[j].steer;
    }
  }
  return in;
}

std::size_t grid_index(double t, double t0, double h, std::size_t n) {
  const double k = std::round((t - t0) / h);
  if (k < 0) return 0;
  return std::min(n - 1, static_cast<std::size_t>(k));
}

bool tilted(const ImuRecord& s, const PoseOptions& o) {
  return std::cos(s.roll) * std::cos(s.pitch) < std::cos(o.rollover_tilt_rad);
}

// Segment boundaries: consecutive GNSS positions farther apart than their velocities explain,
// and both ends of every rollover.
std::vector<double> segment_breaks(const Recording& rec, const PoseOptions& o) {
  std::vector<double> out;
  for (std::size_t i = 1; i < rec.imu.size(); ++i) {
    if (tilted(rec.imu[i], o) != tilted(rec.imu[i - 1], o)) out.push_back(rec.imu[i].t);
  }
  const GpsRecord* prev = nullptr;
  for (const GpsRecord& g : rec.gps) {
    if (!g.position_valid) continue;
    if (prev != nullptr) {
      const double dt = g.t - prev->t;
      double px = g.enu[0] - prev->enu[0], py = g.enu[1] - prev->enu[1];
      double slack = 0;
      if (g.velocity_valid && prev->velocity_valid) {
        px -= 0.5 * (g.vel_enu[0] + prev->vel_enu[0]) * dt;
        py -= 0.5 * (g.vel_enu[1] + prev->vel_enu[1]) * dt;
        slack = 2.0 * dt * dt;  // accelerations between the two
      } else {
        slack = 5.0 * dt;  // top speed
      }
      const double acc = std::max(g.h_acc_m, prev->h_acc_m);
      if (std::hypot(px, py) > o.jump_m + slack + 5.0 * acc) out.push_back(0.5 * (g.t + prev->t));
    }
    prev = &g;
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Steady Ackermann yaw rate of the rear-axle centre for the inner front-wheel angle `steer`.
double ackermann_yaw_rate(double v, double steer, const PoseOptions& o) {
  return features::ackermann_yaw_rate(v, steer, o.wheelbase_m, o.track_m);
}

struct HeadingOut {
  std::vector<double> yaw, sigma, bias;
};

// Heading and gyro bias of one segment [k0, k1): forward filter, then RTS.
void heading_segment(const Recording& rec, const PoseOptions& o, const std::vector<GridInput>& in,
                     const Events& ev, double h, std::size_t k0, std::size_t k1, HeadingOut& out,
                     PoseStats& st) {
  using M2 = Eigen::Matrix2d;
  using V2 = Eigen::Vector2d;
  const std::size_t n = k1 - k0;
  std::vector<V2> xp(n), xf(n);
  std::vector<M2> pp(n), pf(n);
  M2 F;
  F << 1, -h, 0, 1;
  M2 Q = M2::Zero();
  Q(0, 0) = 1e-4 * h;  // (0.01 rad/s)^2: gyro white noise and scale error
  Q(1, 1) = 1e-8 * h;  // bias random walk (1e-4 rad/s/sqrt(s))
  V2 x(0.0, 0.0);
  M2 P = M2::Zero();
  P(0, 0) = 1e4;  // heading unknown until the first course-over-ground update
  P(1, 1) = 1e-4;
  double last_gps_speed = 0;
  int refused = 0;
  const double ax = o.gps_antenna_m[0], ay = o.gps_antenna_m[1];
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = k0 + i;
    if (i > 0) {
      x(0) += h * (in[k - 1].yaw_rate_raw - x(1));
      P = F * P * F.transpose() + Q;
    }
    xp[i] = x;
    pp[i] = P;
    auto update = [&](const Eigen::RowVector2d& H, double innovation, double r) {
      const double s = (H * P * H.transpose())(0, 0) + r;
      const V2 K = P * H.transpose() / s;
      x += K * innovation;
      P = (M2::Identity() - K * H) * P;
    };
    for (std::size_t f : ev.fixes[k]) {
      const GpsRecord& g = rec.gps[f];
      if (!g.velocity_valid) continue;
      last_gps_speed = std::hypot(g.vel_enu[0], g.vel_enu[1]);
      const GridInput& gi = in[k];
      const double rate = gi.yaw_rate_raw - x(1);
      const double c = std::cos(x(0)), s = std::sin(x(0));
      const double rax = c * ax - s * ay, ray = s * ax + c * ay;
      const double vx = g.vel_enu[0] + rate * ray, vy = g.vel_enu[1] - rate * rax;
      const double speed = std::hypot(vx, vy);
      if (speed < o.cog_min_speed_mps || !gi.wheel) continue;
      const bool along =
          std::abs(speed - std::abs(gi.wheel_speed)) <= 0.15 + 0.05 * std::abs(gi.wheel_speed);
      // Tyres carry side force only by slipping sideways, so the rear axle's course equals the
      // heading only with little side force: nearly straight, at the Ackermann yaw rate.
      const double expect = ackermann_yaw_rate(gi.wheel_speed, gi.steer, o);
      const bool rolling = std::abs(rate - expect) <= 0.03 + 0.1 * std::abs(rate) &&
                           std::abs(rate * speed) <= o.cog_max_lateral_accel_mps2;
      if (!along || !rolling) {
        ++st.cog_rejected_slip;
        continue;
      }
      double z = std::atan2(vy, vx);
      if (gi.wheel_speed < 0) z += std::numbers::pi;
      const double innov = wrap(z - x(0));
      const double r = std::pow(0.05 / speed, 2) + 1e-4;
      if (P(0, 0) < 1e-2 && innov * innov > 9.0 * (P(0, 0) + r)) {
        ++st.cog_rejected_slip;
        if (++refused < o.cog_refusals_to_reset) continue;
        P(0, 0) = 1e4;  // consistently far off: the heading, not the measurement, is wrong
        ++st.heading_resets;
      }
      refused = 0;
      update(Eigen::RowVector2d(1, 0), innov, r);
      ++st.cog_updates;
    }
    const GridInput& gi = in[k];
    if (gi.wheel && std::abs(gi.wheel_speed) < 0.02 && last_gps_speed < 0.1) {
      update(Eigen::RowVector2d(0, 1), gi.yaw_rate_raw - x(1), 0.0035 * 0.0035);
      ++st.zero_rate_updates;
    }
    xf[i] = x;
    pf[i] = P;
  }
  // Rauch-Tung-Striebel.
  V2 xs = xf[n - 1];
  M2 ps = pf[n - 1];
  for (std::size_t i = n; i-- > 0;) {
    if (i + 1 < n) {
      const M2 C = pf[i] * F.transpose() * pp[i + 1].inverse();
      xs = xf[i] + C * (xs - xp[i + 1]);
      ps = pf[i] + C * (ps - pp[i + 1]) * C.transpose();
    }
    out.yaw[k0 + i] = xs(0);
    out.sigma[k0 + i] = std::sqrt(std::max(ps(0, 0), 0.0));
    out.bias[k0 + i] = xs(1);
  }
}

// Position and velocity of the rear-axle centre in one segment: forward filter from the first
// GNSS position, then RTS. Grid points before that position stay invalid.
void position_segment(const Recording& rec, const PoseOptions& o, const std::vector<GridInput>& in,
                      const Events& ev, const HeadingOut& hd, double t0, double h, std::size_t k0,
                      std::size_t k1, std::vector<Pose>& out, PoseStats& st) {
  using M4 = Eigen::Matrix4d;
  using V4 = Eigen::Vector4d;
  std::size_t start = k1;
  for (std::size_t k = k0; k < k1 && start == k1; ++k) {
    for (std::size_t f : ev.fixes[k]) {
      if (rec.gps[f].position_valid) {
        start = k;
        break;
      }
    }
  }
  if (start == k1) return;
  const std::size_t n = k1 - start;
  std::vector<V4> xp(n), xf(n);
  std::vector<M4> pp(n), pf(n);
  M4 F = M4::Identity();
  F(0, 2) = F(1, 3) = h;
  // The accelerometer drives the prediction; what it gets wrong (attitude error, bias,
  // vibration) is white acceleration noise of 0.5 m/s^2.
  const double qa = 0.25;
  M4 Q = M4::Zero();
  Q(0, 0) = Q(1, 1) = qa * h * h * h / 3;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = qa * h * h / 2;
  Q(2, 2) = Q(3, 3) = qa * h;
  const double ax = o.gps_antenna_m[0], ay = o.gps_antenna_m[1];
  auto lever = [&](std::size_t k, double& rx, double& ry) {
    const double c = std::cos(hd.yaw[k]), s = std::sin(hd.yaw[k]);
    rx = c * ax - s * ay;
    ry = s * ax + c * ay;
  };
  // The rear axle's horizontal acceleration: the IMU's (level frame turned by the heading) less
  // the IMU's motion about the rear axle (tangential from the yaw acceleration, centripetal).
  const double ix = o.imu_position_m[0], iy = o.imu_position_m[1];
  auto rear_axle_acceleration = [&](std::size_t k) {
    const double c = std::cos(hd.yaw[k]), s = std::sin(hd.yaw[k]);
    const double awx = c * in[k].fx - s * in[k].fy, awy = s * in[k].fx + c * in[k].fy;
    const double rwx = c * ix - s * iy, rwy = s * ix + c * iy;
    const double r = in[k].yaw_rate_raw - hd.bias[k];
    // Yaw acceleration over +-5 grid points (the gyro's white noise differentiated is large).
    const std::size_t lo = k >= k0 + 5 ? k - 5 : k0, hi = std::min(k1 - 1, k + 5);
    const double rdot =
        hi > lo ? (in[hi].yaw_rate_raw - in[lo].yaw_rate_raw) / (h * static_cast<double>(hi - lo))
                : 0.0;
    return Eigen::Vector2d(awx + rdot * rwy + r * r * rwx, awy - rdot * rwx + r * r * rwy);
  };
  V4 x = V4::Zero();
  M4 P = M4::Identity();
  bool init = false;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t k = start + i;
    if (i > 0) {
      const Eigen::Vector2d a = rear_axle_acceleration(k - 1);
      x = F * x;
      x(0) += 0.5 * h * h * a.x();
      x(1) += 0.5 * h * h * a.y();
      x(2) += h * a.x();
      x(3) += h * a.y();
      P = F * P * F.transpose() + Q;
    }
    xp[i] = x;
    pp[i] = P;
    const double tk = t0 + h * static_cast<double>(k);
    const double rate = in[k].yaw_rate_raw - hd.bias[k];
    for (std::size_t f : ev.fixes[k]) {
      const GpsRecord& g = rec.gps[f];
      double rx = 0, ry = 0;
      lever(k, rx, ry);
      // Velocity of the rear axle: the antenna's minus yaw rate x lever arm.
      const double gvx = g.vel_enu[0] + rate * ry, gvy = g.vel_enu[1] - rate * rx;
      if (g.position_valid) {
        // Moved from the antenna to the rear axle, and from the epoch to the grid time.
        const double dt = tk - g.t;
        const double zx = g.enu[0] - rx + (g.velocity_valid ? gvx : x(2)) * dt;
        const double zy = g.enu[1] - ry + (g.velocity_valid ? gvy : x(3)) * dt;
        const double acc = std::max(g.h_acc_m, 0.01);
        if (!init) {
          x << zx, zy, g.velocity_valid ? gvx : 0.0, g.velocity_valid ? gvy : 0.0;
          P = M4::Identity();
          P(0, 0) = P(1, 1) = acc * acc;
          init = true;
        } else {
          Eigen::Matrix<double, 2, 4> H = Eigen::Matrix<double, 2, 4>::Zero();
          H(0, 0) = H(1, 1) = 1;
          const Eigen::Matrix2d S = H * P * H.transpose() + Eigen::Matrix2d::Identity() * acc * acc;
          const Eigen::Matrix<double, 4, 2> K = P * H.transpose() * S.inverse();
          x += K * (Eigen::Vector2d(zx, zy) - H * x);
          P = (M4::Identity() - K * H) * P;
        }
        ++st.gps_position_updates;
      }
      if (g.velocity_valid && init) {
        Eigen::Matrix<double, 2, 4> H = Eigen::Matrix<double, 2, 4>::Zero();
        H(0, 2) = H(1, 3) = 1;
        const Eigen::Matrix2d S = H * P * H.transpose() + Eigen::Matrix2d::Identity() * 0.05 * 0.05;
        const Eigen::Matrix<double, 4, 2> K = P * H.transpose() * S.inverse();
        x += K * (Eigen::Vector2d(gvx, gvy) - H * x);
        P = (M4::Identity() - K * H) * P;
        ++st.gps_velocity_updates;
      }
    }
    if (init && !ev.wheels[k].empty() && in[k].wheel) {
      // The wheel speed measures the velocity along the heading (it spins or locks: gated).
      const double v = in[k].wheel_speed;
      const Eigen::RowVector4d H(0, 0, std::cos(hd.yaw[k]), std::sin(hd.yaw[k]));
      const double innov = v - (H * x)(0);
      const double r = std::pow(0.05 + 0.05 * std::abs(v), 2);
      if (std::abs(innov) < 0.5) {
        const double s = (H * P * H.transpose())(0, 0) + r;
        const V4 K = P * H.transpose() / s;
        x += K * innov;
        P = (M4::Identity() - K * H) * P;
        ++st.wheel_updates;
      }
    }
    xf[i] = x;
    pf[i] = P;
  }
  V4 xs = xf[n - 1];
  M4 ps = pf[n - 1];
  for (std::size_t i = n; i-- > 0;) {
    if (i + 1 < n) {
      const M4 C = pf[i] * F.transpose() * pp[i + 1].inverse();
      xs = xf[i] + C * (xs - xp[i + 1]);
      ps = pf[i] + C * (ps - pp[i + 1]) * C.transpose();
    }
    Pose& p = out[start + i];
    p.x = xs(0);
    p.y = xs(1);
    p.vx = xs(2);
    p.vy = xs(3);
    p.valid = p.yaw_sigma <= o.max_heading_sigma_rad;
  }
}

}  // namespace

double Pose::v_forward() const {
  return std::cos(yaw) * vx + std::sin(yaw) * vy;
}
double Pose::v_left() const {
  return -std::sin(yaw) * vx + std::cos(yaw) * vy;
}

PoseTrack PoseTrack::estimate(const Recording& rec, const PoseOptions& o) {
  PoseTrack tr;
  tr.dt_ = 1.0 / o.grid_hz;
  if (rec.imu.size() < 2) return tr;
  tr.t0_ = rec.imu.front().t;
  const double h = tr.dt_;
  const auto n = static_cast<std::size_t>(std::floor((rec.imu.back().t - tr.t0_) / h)) + 1;
  const std::vector<GridInput> in = grid_inputs(rec, tr.t0_, h, n);
  Events ev;
  ev.fixes.resize(n);
  ev.wheels.resize(n);
  for (std::size_t i = 0; i < rec.gps.size(); ++i) {
    if (rec.gps[i].t < tr.t0_ - h || rec.gps[i].t > tr.t0_ + h * static_cast<double>(n)) continue;
    ev.fixes[grid_index(rec.gps[i].t, tr.t0_, h, n)].push_back(i);
  }
  for (std::size_t i = 0; i < rec.wheel.size(); ++i) {
    if (rec.wheel[i].t < tr.t0_ || rec.wheel[i].t > tr.t0_ + h * static_cast<double>(n)) continue;
    ev.wheels[grid_index(rec.wheel[i].t, tr.t0_, h, n)].push_back(i);
  }
  const std::vector<double> breaks = segment_breaks(rec, o);
  tr.grid_.assign(n, Pose{});
  HeadingOut hd;
  hd.yaw.assign(n, 0.0);
  hd.sigma.assign(n, 1e9);
  hd.bias.assign(n, 0.0);
  std::size_t k0 = 0;
  std::int32_t seg = 0;
  for (std::size_t b = 0; b <= breaks.size(); ++b) {
    const std::size_t k1 =
        b < breaks.size() ? std::min(n, grid_index(breaks[b], tr.t0_, h, n) + 1) : n;
    if (k1 <= k0) continue;
    heading_segment(rec, o, in, ev, h, k0, k1, hd, tr.stats_);
    for (std::size_t k = k0; k < k1; ++k) {
      Pose& p = tr.grid_[k];
      p.yaw = hd.yaw[k];
      p.yaw_sigma = hd.sigma[k];
      p.yaw_rate = in[k].yaw_rate_raw - hd.bias[k];
      p.roll = in[k].roll;
      p.pitch = in[k].pitch;
      p.segment = seg;
    }
    position_segment(rec, o, in, ev, hd, tr.t0_, h, k0, k1, tr.grid_, tr.stats_);
    ++seg;
    k0 = k1;
  }
  // No pose while rolled over.
  for (std::size_t k = 0, j = 0; k < n; ++k) {
    const double t = tr.t0_ + h * static_cast<double>(k);
    while (j + 1 < rec.imu.size() && rec.imu[j + 1].t <= t)
      ++j;
    if (tilted(rec.imu[j], o)) tr.grid_[k].valid = false;
  }
  tr.stats_.grid_points = n;
  tr.stats_.segments = static_cast<std::size_t>(seg);
  tr.stats_.gyro_bias_radps = hd.bias[n - 1];
  return tr;
}

Pose PoseTrack::at(double t) const {
  if (grid_.empty()) return {};
  const double u = (t - t0_) / dt_;
  if (u < 0 || u > static_cast<double>(grid_.size() - 1)) return {};
  const auto k = std::min(static_cast<std::size_t>(u), grid_.size() - 1);
  if (k + 1 >= grid_.size()) return grid_[k];
  const Pose& a = grid_[k];
  const Pose& b = grid_[k + 1];
  if (a.segment != b.segment) return u - static_cast<double>(k) < 0.5 ? a : b;
  const double f = u - static_cast<double>(k);
  Pose p = a;
  p.x += f * (b.x - a.x);
  p.y += f * (b.y - a.y);
  p.yaw += f * (b.yaw - a.yaw);
  p.vx += f * (b.vx - a.vx);
  p.vy += f * (b.vy - a.vy);
  p.yaw_rate += f * (b.yaw_rate - a.yaw_rate);
  p.roll += f * (b.roll - a.roll);
  p.pitch += f * (b.pitch - a.pitch);
  p.yaw_sigma = std::max(a.yaw_sigma, b.yaw_sigma);
  p.valid = a.valid && b.valid;
  return p;
}

}  // namespace cahsor::dataset
