#include "cahsor/sim/recorder.hpp"

#include <cmath>

#include "cahsor/can_frame_batch_t.hpp"
#include "cahsor/filtered_command_t.hpp"
#include "cahsor/gps_fix_t.hpp"
#include "cahsor/human_command_t.hpp"
#include "cahsor/image_t.hpp"
#include "cahsor/imu_sample_t.hpp"
#include "cahsor/serial_chunk_t.hpp"
#include "cahsor/sim_fault_event_t.hpp"
#include "cahsor/sim_surface_t.hpp"
#include "cahsor/sim_truth_t.hpp"
#include "cahsor/vehicle_state_t.hpp"

namespace cahsor::sim {

Recorder::Recorder(const std::string& url) {
  if (url.rfind("file://", 0) == 0) {
    std::string path = url.substr(7);
    if (const auto q = path.find('?'); q != std::string::npos) path.resize(q);
    log_ = std::make_unique<lcm::LogFile>(path, "w");
  } else {
    lcm_ = std::make_unique<lcm::LCM>(url);
  }
}

Recorder::~Recorder() = default;

bool Recorder::good() const {
  return log_ ? log_->good() : (lcm_ && lcm_->good());
}

template <typename Msg>
void Recorder::put(const std::string& channel, double t, const Msg& msg) {
  const int n = msg.getEncodedSize();
  buf_.resize(static_cast<std::size_t>(n));
  msg.encode(buf_.data(), 0, n);
  if (log_) {
    lcm::LogEvent ev{};
    ev.eventnum = static_cast<int64_t>(events_);
    ev.timestamp = sim_utc(t).unix_ns / 1000;
    ev.channel = channel;
    ev.datalen = n;
    ev.data = buf_.data();
    log_->writeEvent(&ev);
  } else {
    lcm_->publish(channel, buf_.data(), static_cast<unsigned>(n));
  }
  ++events_;
  bytes_ += static_cast<std::uint64_t>(n);
}

void Recorder::imu(double t, std::int64_t seq, const ImuReading& r,
                   const std::vector<std::uint8_t>& raw) {
  cahsor::imu_sample_t m{};
  m.t_ns = sim_mono_ns(t);
  m.seq = seq;
  const double a[3] = {r.accel.x, r.accel.y, r.accel.z}, g[3] = {r.gyro.x, r.gyro.y, r.gyro.z};
  for (int i = 0; i < 3; ++i) {
    m.accel_mps2[i] = a[i];
    m.gyro_radps[i] = g[i];
    m.mag[i] = 0;
  }
  m.euler_rad[0] = r.roll;
  m.euler_rad[1] = r.pitch;
  m.euler_rad[2] = r.yaw;
  for (int i = 0; i < 4; ++i)
    m.quat_wxyz[i] = r.quat[static_cast<std::size_t>(i)];
  m.temperature_c = r.temperature_c;
  put("CAHSOR_IMU", t, m);
  cahsor::serial_chunk_t c{};
  c.t_ns = m.t_ns;
  c.device = "sim:imu";
  c.offset = imu_off_;
  c.num_bytes = static_cast<int32_t>(raw.size());
  c.data = raw;
  imu_off_ += c.num_bytes;
  put("CAHSOR_IMU_RAW", t, c);
}

void Recorder::gps(double t, const GpsReading& r, const bridge::gps::LocalEnuFrame& frame,
                   const std::vector<std::uint8_t>& raw) {
  cahsor::gps_fix_t m{};
  m.t_ns = sim_mono_ns(t);
  m.gps_time_ns = sim_utc(r.t).unix_ns;
  m.fix_type = r.fix == FixState::kRtkFixed     ? cahsor::gps_fix_t::FIX_RTK_FIXED
               : r.fix == FixState::kRtkFloat   ? cahsor::gps_fix_t::FIX_RTK_FLOAT
               : r.fix == FixState::kAutonomous ? cahsor::gps_fix_t::FIX_3D
                                                : cahsor::gps_fix_t::FIX_NONE;
  m.num_sv = static_cast<int16_t>(r.num_sv);
  m.latitude_deg = r.lat_deg;
  m.longitude_deg = r.lon_deg;
  m.altitude_m = r.height_m;
  m.h_acc_m = r.h_acc;
  m.v_acc_m = r.v_acc;
  m.vel_ned_mps[0] = r.vel_enu[1];
  m.vel_ned_mps[1] = r.vel_enu[0];
  m.vel_ned_mps[2] = -r.vel_enu[2];
  m.ground_speed_mps = std::hypot(r.vel_enu[0], r.vel_enu[1]);
  m.heading_rad = std::atan2(r.vel_enu[0], r.vel_enu[1]);
  const auto enu = frame.to_enu({r.lat_deg, r.lon_deg, r.height_m});
  for (int i = 0; i < 3; ++i)
    m.enu_m[i] = enu[static_cast<std::size_t>(i)];
  m.enu_valid = r.fix != FixState::kNone;
  put("CAHSOR_GPS", t, m);
  cahsor::serial_chunk_t c{};
  c.t_ns = m.t_ns;
  c.device = "sim:gps";
  c.offset = gps_off_;
  c.num_bytes = static_cast<int32_t>(raw.size());
  c.data = raw;
  gps_off_ += c.num_bytes;
  put("CAHSOR_GPS_RAW", t, c);
}

void Recorder::camera(double t, std::int64_t seq, int w, int h,
                      const std::vector<std::uint8_t>& jpeg) {
  cahsor::image_t m{};
  m.t_ns = sim_mono_ns(t);
  m.seq = seq;
  m.frame_id = "front";
  m.width = w;
  m.height = h;
  m.encoding = cahsor::image_t::ENCODING_JPEG;
  m.size = static_cast<int32_t>(jpeg.size());
  m.data.assign(jpeg.begin(), jpeg.end());
  put("CAHSOR_CAMERA", t, m);
}

void Recorder::vehicle(double t, const VehicleEcu& ecu, const TruthState& s, std::int64_t rx,
                       std::int64_t tx) {
  cahsor::vehicle_state_t m{};
  m.t_ns = m.motion_t_ns = sim_mono_ns(t);
  m.system_t_ns = sim_mono_ns(std::floor(t * 10.0) / 10.0);
  m.linear_velocity_mps = s.speed;
  m.steering_angle_rad = s.steer_inner;
  const EcuStatus& st = ecu.status();
  m.vehicle_state = static_cast<int8_t>(st.vehicle_state_raw);
  m.control_mode = static_cast<int8_t>(st.mode_raw);
  m.error_code = st.error_code;
  m.battery_voltage_v = std::round(st.battery_v * 10.0) / 10.0;
  const double to_rpm = 4.0 * 60.0 / (2 * M_PI);
  m.motor_rpm[0] = 0;
  m.motor_rpm[1] = std::round(s.rear_omega[1] * to_rpm);
  m.motor_rpm[2] = std::round(s.rear_omega[0] * to_rpm);
  m.motor_current_a[0] = 0;
  m.motor_current_a[1] = s.rear_torque[1] / 4.0 / 0.12;
  m.motor_current_a[2] = s.rear_torque[0] / 4.0 / 0.12;
  for (int i = 0; i < 3; ++i) {
    m.driver_state[i] = 0x40;
    m.driver_temp_c[i] = 35;
    m.motor_temp_c[i] = 40;
  }
  m.odometry_left_mm = std::llround(s.odometer[0] * 1000);
  m.odometry_right_mm = std::llround(s.odometer[1] * 1000);
  m.bms_soc_pct = std::round(st.soc);
  m.bus_state = 0;
  m.rx_frames = rx;
  m.tx_frames = tx;
  put("CAHSOR_VEHICLE_STATE", t, m);
}

void Recorder::command(double t, std::int64_t tick, std::int8_t source, const DriveCommand& c,
                       bool sent) {
  cahsor::human_command_t h{};
  h.t_ns = sim_mono_ns(t);
  h.seq = ++cmd_seq_;
  h.source = source;
  h.speed_mps = c.speed;
  h.steering_rad = c.steer;
  h.engage = true;
  put("CAHSOR_HUMAN_CMD", t, h);
  cahsor::filtered_command_t f{};
  f.t_ns = h.t_ns;
  f.tick = tick;
  f.state = 0;
  f.filter_name = "sim-passthrough";
  f.human_t_ns = h.t_ns;
  f.human_speed_mps = f.filter_speed_mps = c.speed;
  f.human_steering_rad = f.filter_steering_rad = c.steer;
  f.out_speed_mps = sent ? c.speed : 0.0;
  f.out_steering_rad = sent ? c.steer : 0.0;
  f.frame_sent = sent;
  f.speed_cap_mps = 4.8;
  f.clamp_mask = 0;
  f.num_reasons = 0;
  put("CAHSOR_CMD", t, f);
}

void Recorder::can(double t, bool tx, const std::vector<bridge::CanFrame>& frames) {
  if (frames.empty()) return;
  cahsor::can_frame_batch_t b{};
  b.t_ns = sim_mono_ns(t);
  b.direction = tx ? cahsor::can_frame_batch_t::DIR_TX : cahsor::can_frame_batch_t::DIR_RX;
  b.dropped = 0;
  b.num_frames = static_cast<int16_t>(frames.size());
  b.frames.resize(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    auto& o = b.frames[i];
    o.t_ns = b.t_ns;
    o.id = static_cast<int32_t>(frames[i].can_id);
    o.dlc = static_cast<int8_t>(frames[i].dlc);
    for (int k = 0; k < 8; ++k)
      o.data[k] = static_cast<int8_t>(frames[i].data[static_cast<std::size_t>(k)]);
  }
  put(tx ? "CAHSOR_CAN_TX" : "CAHSOR_CAN_RX", t, b);
}

namespace {
cahsor::sim_surface_t to_msg(const SurfaceProps& p) {
  cahsor::sim_surface_t m{};
  m.terrain_id = static_cast<int8_t>(p.type);
  m.training = p.training;
  m.friction = static_cast<float>(p.friction);
  m.rolling_resistance = static_cast<float>(p.rolling_resistance);
  m.roughness_rms_m = static_cast<float>(p.roughness_rms);
  m.roughness_wavelength_m = static_cast<float>(p.roughness_wavelength);
  m.contact_timeconst_s = static_cast<float>(p.contact_timeconst);
  m.contact_dampratio = static_cast<float>(p.contact_dampratio);
  m.stone_height_m = static_cast<float>(p.stone_height);
  m.stone_spacing_m = static_cast<float>(p.stone_spacing);
  m.wetness = static_cast<float>(p.wetness);
  m.density = static_cast<float>(p.density);
  m.dust = static_cast<float>(p.dust);
  return m;
}
}  // namespace

void Recorder::truth(double t, const TruthState& s, const Metrics& mt, const WorldId& world,
                     bool reset) {
  cahsor::sim_truth_t m{};
  m.t_ns = sim_mono_ns(t);
  m.pos_enu_m[0] = s.pos.x;
  m.pos_enu_m[1] = s.pos.y;
  m.pos_enu_m[2] = s.pos.z;
  for (int i = 0; i < 4; ++i)
    m.quat_wxyz[i] = s.quat[static_cast<std::size_t>(i)];
  m.rpy_rad[0] = s.roll;
  m.rpy_rad[1] = s.pitch;
  m.rpy_rad[2] = s.yaw;
  m.vel_body_mps[0] = s.vel_body.x;
  m.vel_body_mps[1] = s.vel_body.y;
  m.vel_body_mps[2] = s.vel_body.z;
  m.gyro_radps[0] = s.gyro.x;
  m.gyro_radps[1] = s.gyro.y;
  m.gyro_radps[2] = s.gyro.z;
  m.accel_mps2[0] = s.accel.x;
  m.accel_mps2[1] = s.accel.y;
  m.accel_mps2[2] = s.accel.z;
  m.sliding_mps = mt.sliding;
  m.roll_metric = mt.roll;
  m.bumpiness = mt.bumpiness;
  m.terrain = terrain_name(s.centre_surface.type);
  m.training_terrain = s.centre_surface.training;
  m.wheels_on_ground = static_cast<int8_t>(s.wheels_on_ground);
  m.reset = reset;
  m.world_set = world.set;
  m.world_seed = static_cast<int64_t>(world.seed);
  m.terrain_id = static_cast<int8_t>(s.centre_surface.type);
  m.centre = to_msg(s.centre_surface);
  for (std::size_t w = 0; w < 4; ++w) {
    m.wheel[w] = to_msg(s.wheel_surface[w]);
    m.wheel_load_n[w] = s.wheel_load[w];
  }
  put("CAHSOR_SIM_TRUTH", t, m);
}

void Recorder::fault(double t, std::int64_t t_ns, const std::string& spec, bool active) {
  cahsor::sim_fault_event_t m{};
  m.t_ns = t_ns;
  m.sim_t = t;
  m.spec = spec;
  m.active = active;
  put("CAHSOR_SIM_FAULT", t, m);
}

}  // namespace cahsor::sim
