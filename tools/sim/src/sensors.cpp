#include "cahsor/sim/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cahsor/bridge/gps/nmea.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"

namespace cahsor::sim {

namespace wit = cahsor::bridge::imu::witmotion;
namespace ubx = cahsor::bridge::gps::ubx;
namespace nmea = cahsor::bridge::gps::nmea;

// ---------------------------------------------------------------- IMU
ImuModel::ImuModel(const ImuNoise& n, std::uint64_t seed) : n_(n), rng_(hash64(seed ^ 0x1A1Aull)) {
  ab_ = {n_.accel_bias * g_(rng_), n_.accel_bias * g_(rng_), n_.accel_bias * g_(rng_)};
  gb_ = {n_.gyro_bias * g_(rng_), n_.gyro_bias * g_(rng_), n_.gyro_bias * g_(rng_)};
}

ImuReading ImuModel::sample(const TruthState& s) {
  const double dt = last_t_ < 0 ? 1.0 / n_.rate_hz : std::max(0.0, s.t - last_t_);
  last_t_ = s.t;
  const double aw = n_.accel_bias_walk * std::sqrt(dt), gw = n_.gyro_bias_walk * std::sqrt(dt);
  ab_ = {ab_.x + aw * g_(rng_), ab_.y + aw * g_(rng_), ab_.z + aw * g_(rng_)};
  gb_ = {gb_.x + gw * g_(rng_), gb_.y + gw * g_(rng_), gb_.z + gw * g_(rng_)};
  ImuReading r;
  r.t = s.t;
  const double an = n_.accel_noise, gn = n_.gyro_noise;
  r.accel = {s.accel.x + ab_.x + an * g_(rng_), s.accel.y + ab_.y + an * g_(rng_),
             s.accel.z + ab_.z + an * g_(rng_)};
  r.gyro = {s.gyro.x + gb_.x + gn * g_(rng_), s.gyro.y + gb_.y + gn * g_(rng_),
            s.gyro.z + gb_.z + gn * g_(rng_)};
  const double en = n_.angle_noise_deg * M_PI / 180.0;
  r.roll = s.roll + en * g_(rng_);
  r.pitch = s.pitch + en * g_(rng_);
  r.yaw = s.yaw + en * g_(rng_);
  r.quat = s.quat;
  r.temperature_c = 25.0;
  return r;
}

std::vector<std::uint8_t> ImuModel::encode(const ImuReading& r) {
  std::vector<std::uint8_t> out;
  out.reserve(4 * wit::kPacketSize);
  auto add = [&](const wit::PacketBytes& p) { out.insert(out.end(), p.begin(), p.end()); };
  add(wit::encode_accel({r.accel.x, r.accel.y, r.accel.z}, r.temperature_c));
  add(wit::encode_gyro({r.gyro.x, r.gyro.y, r.gyro.z}));
  add(wit::encode_angle(r.roll, r.pitch, r.yaw));
  add(wit::encode_quaternion(r.quat));
  return out;
}

// ---------------------------------------------------------------- time
UtcStamp sim_utc(double t) {
  // 2024-05-10 14:30:00 UTC = Unix 1715351400; GPS time of week at that instant (18 leap s):
  // Friday (day 5) 14:30:18 -> 484218 s.
  const double unix0 = 1715351400.0;
  UtcStamp u{};
  const double total = 14 * 3600.0 + 30 * 60.0 + t;
  const int days = static_cast<int>(std::floor(total / 86400.0));
  double sod = total - days * 86400.0;
  u.year = 2024;
  u.month = 5;
  u.day = 10 + days;  // runs are hours long at most: stays in May
  u.hour = static_cast<int>(sod / 3600.0);
  sod -= u.hour * 3600.0;
  u.minute = static_cast<int>(sod / 60.0);
  u.second = sod - u.minute * 60.0;
  u.itow_ms = static_cast<std::uint32_t>(std::llround((484218.0 + t) * 1000.0)) % 604800000u;
  u.unix_ns = static_cast<std::int64_t>(std::llround((unix0 + t) * 1e9));
  return u;
}

// ---------------------------------------------------------------- GPS
GpsModel::GpsModel(const GpsNoise& n, const CourseParams& course, std::uint64_t seed)
    : n_(n),
      frame_(bridge::gps::Geodetic{course.origin_lat, course.origin_lon, course.origin_alt}),
      rng_(hash64(seed ^ 0x6A55ull)) {}

std::vector<GpsReading> GpsModel::update(const TruthState& s) {
  std::vector<GpsReading> out;
  if (s.t + 1e-9 >= next_t_) {
    const double period = 1.0 / n_.rate_hz;
    next_t_ = std::max(next_t_ + period, s.t);
    // Fix-type changes: a Markov chain fixed <-> float, plus forced states from fault injection.
    if (fix_ == FixState::kRtkFixed && u_(rng_) < n_.fix_change_rate * period)
      fix_ = FixState::kRtkFloat;
    if (fix_ == FixState::kRtkFloat && u_(rng_) < period / n_.float_recover_s)
      fix_ = FixState::kRtkFixed;
    const FixState f = forced_.value_or(fix_);
    const double sigma = f == FixState::kRtkFixed   ? n_.rtk_fixed_sigma
                         : f == FixState::kRtkFloat ? n_.rtk_float_sigma
                                                    : n_.autonomous_sigma;
    const double a = std::exp(-period / 5.0);  // 5 s correlated error + white part
    for (auto& w : walk_)
      w = a * w + std::sqrt(1 - a * a) * sigma * 0.7 * g_(rng_);
    GpsReading r;
    r.t = s.t;
    r.fix = f;
    r.enu = {s.pos.x + walk_[0] + 0.7 * sigma * g_(rng_),
             s.pos.y + walk_[1] + 0.7 * sigma * g_(rng_),
             s.pos.z + walk_[2] + 1.5 * sigma * g_(rng_)};
    r.vel_enu = {s.vel_world.x + n_.vel_sigma * g_(rng_), s.vel_world.y + n_.vel_sigma * g_(rng_),
                 s.vel_world.z + n_.vel_sigma * g_(rng_)};
    const auto geo = frame_.to_geodetic(r.enu);
    r.lat_deg = geo.lat_deg;
    r.lon_deg = geo.lon_deg;
    r.height_m = geo.height_m;
    r.h_acc = sigma;
    r.v_acc = 1.5 * sigma;
    r.num_sv = f == FixState::kNone ? 0 : 18 + static_cast<int>(u_(rng_) * 10);
    pending_.push_back(r);
  }
  while (!pending_.empty() && pending_.front().t + n_.latency_s <= s.t + 1e-9) {
    out.push_back(pending_.front());
    pending_.pop_front();
  }
  return out;
}

ubx::NavPvt GpsModel::to_nav_pvt(const GpsReading& r) {
  ubx::NavPvt m;
  const UtcStamp u = sim_utc(r.t);
  m.itow_ms = u.itow_ms;
  m.year = static_cast<std::uint16_t>(u.year);
  m.month = static_cast<std::uint8_t>(u.month);
  m.day = static_cast<std::uint8_t>(u.day);
  m.hour = static_cast<std::uint8_t>(u.hour);
  m.min = static_cast<std::uint8_t>(u.minute);
  const double whole = std::floor(u.second);
  m.sec = static_cast<std::uint8_t>(whole);
  m.nano_ns = static_cast<std::int32_t>(std::lround((u.second - whole) * 1e9));
  m.valid = 0x07;
  m.t_acc_ns = 20;
  const bool fix = r.fix != FixState::kNone;
  m.fix_type = fix ? 3 : 0;
  std::uint8_t carr = r.fix == FixState::kRtkFixed ? 2 : r.fix == FixState::kRtkFloat ? 1 : 0;
  m.flags = static_cast<std::uint8_t>((fix ? 0x01 : 0) | (carr ? 0x02 : 0) | (carr << 6));
  m.flags2 = 0xE0;
  m.num_sv = static_cast<std::uint8_t>(r.num_sv);
  m.lon_1e7deg = static_cast<std::int32_t>(std::llround(r.lon_deg * 1e7));
  m.lat_1e7deg = static_cast<std::int32_t>(std::llround(r.lat_deg * 1e7));
  m.height_mm = static_cast<std::int32_t>(std::llround(r.height_m * 1000));
  m.hmsl_mm = static_cast<std::int32_t>(std::llround((r.height_m + 33.1) * 1000));
  m.h_acc_mm = static_cast<std::uint32_t>(std::llround(r.h_acc * 1000));
  m.v_acc_mm = static_cast<std::uint32_t>(std::llround(r.v_acc * 1000));
  m.vel_n_mmps = static_cast<std::int32_t>(std::llround(r.vel_enu[1] * 1000));
  m.vel_e_mmps = static_cast<std::int32_t>(std::llround(r.vel_enu[0] * 1000));
  m.vel_d_mmps = static_cast<std::int32_t>(std::llround(-r.vel_enu[2] * 1000));
  const double gs = std::hypot(r.vel_enu[0], r.vel_enu[1]);
  m.g_speed_mmps = static_cast<std::int32_t>(std::llround(gs * 1000));
  double head = std::atan2(r.vel_enu[0], r.vel_enu[1]) * 180.0 / M_PI;  // from north, clockwise
  if (head < 0) head += 360.0;
  m.head_mot_1e5deg = static_cast<std::int32_t>(std::llround(head * 1e5));
  m.s_acc_mmps = 30;
  m.head_acc_1e5deg = static_cast<std::uint32_t>(gs > 0.3 ? 200000 : 18000000);
  m.p_dop_0_01 = 101;
  m.flags3 = static_cast<std::uint8_t>(carr ? (1 << 1) : 0);
  return m;
}

std::vector<std::uint8_t> GpsModel::encode(const GpsReading& r, bool with_nmea) {
  std::vector<std::uint8_t> out = ubx::encode_nav_pvt(to_nav_pvt(r));
  if (!with_nmea) return out;
  const UtcStamp u = sim_utc(r.t);
  nmea::UtcTime tm{u.hour, u.minute, u.second};
  nmea::Gga gga;
  gga.time = tm;
  const bool fix = r.fix != FixState::kNone;
  if (fix) {
    gga.lat_deg = r.lat_deg;
    gga.lon_deg = r.lon_deg;
    gga.alt_msl_m = r.height_m + 33.1;
    gga.geoid_sep_m = -33.1;
    gga.hdop = 0.6;
  }
  gga.quality = r.fix == FixState::kRtkFixed ? 4 : r.fix == FixState::kRtkFloat ? 5 : fix ? 1 : 0;
  gga.num_sv = r.num_sv;
  if (r.fix == FixState::kRtkFixed || r.fix == FixState::kRtkFloat) {
    gga.diff_age_s = 1.0;
    gga.diff_station = "0000";
  }
  nmea::Rmc rmc;
  rmc.time = tm;
  rmc.valid = fix;
  if (fix) {
    rmc.lat_deg = r.lat_deg;
    rmc.lon_deg = r.lon_deg;
    const double gs = std::hypot(r.vel_enu[0], r.vel_enu[1]);
    rmc.speed_knots = gs / 0.514444;
    double head = std::atan2(r.vel_enu[0], r.vel_enu[1]) * 180.0 / M_PI;
    if (head < 0) head += 360.0;
    rmc.course_deg = head;
  }
  rmc.date = nmea::Date{u.year, u.month, u.day};
  rmc.pos_mode = r.fix == FixState::kRtkFixed   ? 'R'
                 : r.fix == FixState::kRtkFloat ? 'F'
                 : fix                          ? 'A'
                                                : 'N';
  rmc.nav_status = 'V';
  const std::string s = nmea::encode_gga(gga) + nmea::encode_rmc(rmc);
  out.insert(out.end(), s.begin(), s.end());
  return out;
}

// ---------------------------------------------------------------- camera
Camera::Camera(const CameraParams& p, const Terrain& terrain) : p_(p), terrain_(terrain) {}

Camera::Pose Camera::pose(const TruthState& s) const {
  Pose c;
  // World <- body rotation from the quaternion.
  const double w = s.quat[0], x = s.quat[1], y = s.quat[2], z = s.quat[3];
  const double R[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  const double pos[3] = {s.pos.x, s.pos.y, s.pos.z};
  for (int i = 0; i < 3; ++i) {
    c.origin[i] = pos[i] + R[i][0] * p_.mount[0] + R[i][1] * p_.mount[1] + R[i][2] * p_.mount[2];
    for (int k = 0; k < 3; ++k)
      c.R[i][k] = R[i][k];
  }
  c.f = (p_.width / 2.0) / std::tan(p_.hfov_deg * M_PI / 360.0);
  const double tilt = p_.pitch_deg * M_PI / 180.0;
  c.ct = std::cos(tilt);
  c.st = std::sin(tilt);
  return c;
}

bool Camera::hit(const Pose& c, int u, int v, double& gx, double& gy) const {
  const double left = -(u + 0.5 - p_.width / 2.0) / c.f, up = -(v + 0.5 - p_.height / 2.0) / c.f;
  // Direction in the body frame: camera forward (cos, 0, -sin), up (sin, 0, cos), left y.
  const double bx = c.ct + c.st * up, by = left, bz = -c.st + c.ct * up;
  double dw[3];
  for (int i = 0; i < 3; ++i)
    dw[i] = c.R[i][0] * bx + c.R[i][1] * by + c.R[i][2] * bz;
  if (dw[2] > -1e-6) return false;  // above the horizon
  const double k = -c.origin[2] / dw[2];
  gx = c.origin[0] + k * dw[0];
  gy = c.origin[1] + k * dw[1];
  return true;
}

std::optional<std::array<double, 2>> Camera::ground_point(const TruthState& s, int u, int v) const {
  double x = 0, y = 0;
  if (!hit(pose(s), u, v, x, y)) return std::nullopt;
  return std::array<double, 2>{x, y};
}

Image Camera::render(const TruthState& s, double t) const {
  Image img;
  img.width = p_.width;
  img.height = p_.height;
  img.bgr.resize(static_cast<std::size_t>(p_.width * p_.height * 3));
  const Pose c = pose(s);
  for (int v = 0; v < p_.height; ++v) {
    for (int u = 0; u < p_.width; ++u) {
      std::uint8_t* px = &img.bgr[static_cast<std::size_t>((v * p_.width + u) * 3)];
      double gx = 0, gy = 0;
      if (!hit(c, u, v, gx, gy)) {  // sky
        px[0] = 235;
        px[1] = 200;
        px[2] = 170;
        continue;
      }
      const Rgb col = terrain_.color_at(gx, gy, t);
      px[0] = static_cast<std::uint8_t>(col.b * 255.0f);
      px[1] = static_cast<std::uint8_t>(col.g * 255.0f);
      px[2] = static_cast<std::uint8_t>(col.r * 255.0f);
    }
  }
  return img;
}

std::vector<std::uint8_t> Camera::jpeg(const Image& img, int quality) {
  const cv::Mat m(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.bgr.data()));
  std::vector<std::uint8_t> out;
  cv::imencode(".jpg", m, out, {cv::IMWRITE_JPEG_QUALITY, quality});
  return out;
}

}  // namespace cahsor::sim
