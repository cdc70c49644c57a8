#include "cahsor/daemon/telemetry.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cahsor/can_frame_batch_t.hpp>
#include <cahsor/filtered_command_t.hpp>
#include <cahsor/gps_fix_t.hpp>
#include <cahsor/human_command_t.hpp>
#include <cahsor/imu_sample_t.hpp>
#include <cahsor/perception_t.hpp>
#include <cahsor/plan_t.hpp>
#include <cahsor/pose_t.hpp>
#include <cahsor/representation_t.hpp>
#include <cahsor/serial_chunk_t.hpp>
#include <cahsor/supervisor_state_t.hpp>
#include <cahsor/thread_health_t.hpp>
#include <cahsor/vehicle_state_t.hpp>
#include <cstdio>
#include <optional>

#include "cahsor/bridge/auth/lcm_auth.hpp"
#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/daemon/log.hpp"
#include "cahsor/daemon/representation.hpp"
#include "filter_telemetry.hpp"

namespace cahsor::daemon {

namespace {
std::int64_t ns_or_zero(MonoTime t) {
  return t == MonoTime{} ? 0 : to_ns(t);
}
reason_t to_lcm(const Reason& r) {
  reason_t o;
  o.code = static_cast<std::int16_t>(r.code);
  o.text = std::string(r.view());
  return o;
}
// gps_fix_t.FIX_* from the receiver's fix type and solution status.
std::int8_t lcm_fix_type(const bridge::gps::GnssFix& f) {
  using bridge::gps::FixStatus;
  using bridge::gps::FixType;
  if (!f.position_valid) return gps_fix_t::FIX_NONE;
  if (f.status == FixStatus::kRtkFixed) return gps_fix_t::FIX_RTK_FIXED;
  if (f.status == FixStatus::kRtkFloat) return gps_fix_t::FIX_RTK_FLOAT;
  if (f.fix_type == FixType::k2D) return gps_fix_t::FIX_2D;
  if (f.fix_type == FixType::k3D || f.fix_type == FixType::kGnssDeadReckoning)
    return gps_fix_t::FIX_3D;
  return gps_fix_t::FIX_NONE;
}
}  // namespace

void to_lcm(const TickRecord& r, const std::string& filter_name, filtered_command_t& o) {
  const TickResult& t = r.result;
  o.t_ns = to_ns(r.t);
  o.tick = static_cast<std::int64_t>(r.tick);
  o.state = static_cast<std::int8_t>(t.state);
  o.filter_name = filter_name;
  o.command_source = static_cast<std::int8_t>(t.source);
  o.human_t_ns = ns_or_zero(r.human.stamp);
  o.human_speed_mps = r.human.speed_mps;
  o.human_steering_rad = r.human.steer_rad;
  o.filter_speed_mps = t.filtered.speed_mps;
  o.filter_steering_rad = t.filtered.steer_rad;
  o.frame_sent = r.motion_sent;
  o.out_speed_mps = r.motion_sent ? t.motion.speed_mps : 0.0;
  o.out_steering_rad = r.motion_sent ? t.motion.steer_rad : 0.0;
  o.speed_cap_mps = t.speed_cap_mps;
  o.clamp_mask = 0;
  o.reasons.clear();
  for (const Reason& c : t.clamps) {
    o.clamp_mask |= 1 << static_cast<int>(c.code);
    o.reasons.push_back(to_lcm(c));
  }
  o.num_reasons = static_cast<std::int16_t>(o.reasons.size());
}

void to_lcm(const TickRecord& r, supervisor_state_t& o) {
  const TickResult& t = r.result;
  o.t_ns = to_ns(r.t);
  o.state = static_cast<std::int8_t>(t.state);
  o.previous_state = static_cast<std::int8_t>(r.previous_state);
  o.state_since_ns = ns_or_zero(r.state_since);
  o.transitions = static_cast<std::int64_t>(r.transitions);
  o.flags = static_cast<std::int64_t>(t.flags);
  o.action = static_cast<std::int8_t>(t.action);
  o.representation = static_cast<std::int8_t>(t.representation);
  o.speed_cap_mps = t.speed_cap_mps;
  o.can_enabled = r.can_enabled;
  o.engaged = t.state == State::kActive || t.state == State::kDegraded;
  o.command_source = static_cast<std::int8_t>(t.source);
  o.autonomous = t.autonomous;
  o.active.clear();
  for (const Reason& a : t.active)
    o.active.push_back(to_lcm(a));
  o.num_active = static_cast<std::int16_t>(o.active.size());
}

void to_lcm(const VehicleFeedback& v, MonoTime t, vehicle_state_t& o) {
  o.t_ns = ns_or_zero(v.t == MonoTime{} ? t : v.t);
  o.motion_t_ns = ns_or_zero(v.motion_t);
  o.system_t_ns = ns_or_zero(v.system_t);
  o.linear_velocity_mps = v.linear_velocity_mps;
  o.steering_angle_rad = v.steering_angle_rad;
  o.vehicle_state = static_cast<std::int8_t>(v.vehicle_state_raw);
  o.control_mode = static_cast<std::int8_t>(v.control_mode_raw);
  o.error_code = v.error_code;
  o.battery_voltage_v = v.battery_voltage_v;
  for (int i = 0; i < 3; ++i) {
    o.motor_rpm[i] = v.motor_rpm[i];
    o.motor_current_a[i] = v.motor_current_a[i];
    o.driver_state[i] = v.driver_state[i];
    o.driver_temp_c[i] = v.driver_temp_c[i];
    o.motor_temp_c[i] = v.motor_temp_c[i];
  }
  o.odometry_left_mm = v.odometry_left_mm;
  o.odometry_right_mm = v.odometry_right_mm;
  o.bms_soc_pct = v.bms_soc_pct;
  o.bus_state = static_cast<std::int8_t>(v.bus_state);
  o.bus_off_count = static_cast<std::int64_t>(v.bus_off_count);
  o.system_count_faults = static_cast<std::int64_t>(v.system_count.bad_frames);
  o.rc_count_faults = static_cast<std::int64_t>(v.rc_count.bad_frames);
}

void to_lcm(const bridge::CanPortCounters& c, vehicle_state_t& o) {
  o.rx_frames = static_cast<std::int64_t>(c.rx_frames);
  o.tx_frames = static_cast<std::int64_t>(c.tx_frames);
  o.tx_failed = static_cast<std::int64_t>(c.tx_failed);
  o.transport_lost = static_cast<std::int64_t>(c.sequence_gaps);
  o.rx_dropped = static_cast<std::int64_t>(c.dropped);
  o.rx_malformed = static_cast<std::int64_t>(c.malformed);
}

void to_lcm(const HumanCommand& h, human_command_t& o) {
  o.t_ns = ns_or_zero(h.stamp);
  o.seq = static_cast<std::int64_t>(h.seq);
  o.source = static_cast<std::int8_t>(h.source);
  o.speed_mps = h.speed_mps;
  o.steering_rad = h.steer_rad;
  o.engage = h.enabled;
  o.autonomy = h.autonomy;
}

void to_lcm(const bridge::imu::ImuSample& s, imu_sample_t& o) {
  o.t_ns = ns_or_zero(s.rx_time);
  o.seq = static_cast<std::int64_t>(s.seq);
  for (int i = 0; i < 3; ++i) {
    o.accel_mps2[i] = s.accel_mps2[static_cast<std::size_t>(i)];
    o.gyro_radps[i] = s.gyro_rads[static_cast<std::size_t>(i)];
    o.mag[i] = s.mag_raw[static_cast<std::size_t>(i)];
  }
  o.euler_rad[0] = s.roll_rad;
  o.euler_rad[1] = s.pitch_rad;
  o.euler_rad[2] = s.yaw_rad;
  for (int i = 0; i < 4; ++i)
    o.quat_wxyz[i] = s.quat_wxyz[static_cast<std::size_t>(i)];
  o.temperature_c = s.temperature_c;
}

void to_lcm(const PoseEstimate& p, pose_t& o) {
  o.t_ns = ns_or_zero(p.stamp);
  o.seq = static_cast<std::int64_t>(p.seq);
  o.valid = p.valid;
  o.gnss = p.gnss;
  o.x_m = p.x_m;
  o.y_m = p.y_m;
  o.yaw_rad = p.yaw_rad;
  o.course_rad = p.course_rad;
  o.vx_mps = p.vx_mps;
  o.vy_mps = p.vy_mps;
  o.yaw_rate_rads = p.yaw_rate_rads;
  o.roll_rad = p.roll_rad;
  o.pitch_rad = p.pitch_rad;
  o.origin_set = p.origin_set;
  o.origin_lat_deg = p.origin_lat_deg;
  o.origin_lon_deg = p.origin_lon_deg;
  o.origin_height_m = p.origin_height_m;
}

void to_lcm(const bridge::gps::GnssFix& fx, const bridge::gps::LocalEnuFrame* enu, gps_fix_t& gf) {
  gf.t_ns = ns_or_zero(fx.rx_time);
  gf.gps_time_ns = 0;
  gf.fix_type = lcm_fix_type(fx);
  gf.num_sv = static_cast<std::int16_t>(fx.num_sv);
  gf.latitude_deg = fx.lat_deg;
  gf.longitude_deg = fx.lon_deg;
  gf.altitude_m = fx.height_valid ? fx.height_ellipsoid_m : 0.0;
  gf.h_acc_m = fx.h_acc_m;
  gf.v_acc_m = fx.v_acc_m;
  for (int i = 0; i < 3; ++i)
    gf.vel_ned_mps[i] = fx.vel_ned_mps[static_cast<std::size_t>(i)];
  gf.ground_speed_mps = fx.ground_speed_mps;
  gf.heading_rad = fx.motion_heading_rad;
  gf.enu_valid = false;
  for (double& e : gf.enu_m)
    e = 0.0;
  if (fx.position_valid && enu != nullptr) {
    const bridge::gps::Geodetic g{fx.lat_deg, fx.lon_deg,
                                  fx.height_valid ? fx.height_ellipsoid_m : 0.0};
    const auto e = enu->to_enu(g);
    for (int i = 0; i < 3; ++i)
      gf.enu_m[i] = e[static_cast<std::size_t>(i)];
    gf.enu_valid = true;
  }
}

struct Telemetry::Impl {
  const DaemonConfig& cfg;
  Channels& ch;
  lcm::LCM lcm;
  MonoTime next_supervisor{};
  MonoTime next_health{};
  MonoTime last_health{};
  std::uint64_t last_loops[HealthRegistry::kMaxThreads] = {};
  std::optional<bridge::gps::LocalEnuFrame> enu;  // the pose estimator's, once it has one
  std::uint64_t pose_seen = 0;                    // ch.pose version last published
  TickRecord last_tick{};
  std::uint64_t plan_version = 0;  // the last plan published
  bool have_tick = false;
  std::string filter_model;  // "" = the envelope only
  std::uint64_t rx_dropped_seen = 0;

  AuthContext auth;
  MonoTime next_epoch{};

  Impl(const DaemonConfig& c, Channels& channels, const AuthContext& a)
      : cfg(c), ch(channels), lcm(c.telemetry.lcm_url), auth(a) {}
};

Telemetry::Telemetry(const DaemonConfig& cfg, Channels& ch, const AuthContext& auth)
    : impl_(std::make_unique<Impl>(cfg, ch, auth)) {
  if (!impl_->lcm.good()) error_ = "LCM could not be opened on " + cfg.telemetry.lcm_url;
}

Telemetry::~Telemetry() = default;

void Telemetry::set_filter_model(const std::string& model_id) {
  impl_->filter_model = model_id;
}

bool Telemetry::good() const {
  return impl_->lcm.good();
}

void Telemetry::step(MonoTime now, bool watchdog_ok, std::uint64_t watchdog_pings) {
  Impl& m = *impl_;
  if (!m.lcm.good()) return;
  auto pub = [&](const char* channel, const auto& msg) {
    if (m.lcm.publish(channel, &msg) == 0)
      ++published_;
    else
      ++failed_;
  };

  // Control ticks: every tick a filtered command and a vehicle state; a supervisor state on every
  // change and at the configured period, and one per fault-clear event (its reason).
  filtered_command_t fc;
  supervisor_state_t ss;
  vehicle_state_t vs;
  filter_decision_t fd;
  bridge::CanPortCounters can_port;
  m.ch.can_port.read(can_port);
  while (m.ch.ticks_ring.try_pop(m.last_tick)) {
    const TickRecord& r = m.last_tick;
    m.have_tick = true;
    to_lcm(r, m.filter_model.empty() ? "envelope" : "cahsor+envelope", fc);
    pub("CAHSOR_CMD", fc);
    if (r.filter.outcome != FilterOutcome::kNotRun) {
      to_lcm(r.filter, r.t, r.tick, m.filter_model, fd);
      pub(kFilterChannel, fd);
    }
    to_lcm(r.vehicle, r.t, vs);
    to_lcm(can_port, vs);
    pub("CAHSOR_VEHICLE_STATE", vs);
    if (r.result.state_changed || now >= m.next_supervisor) {
      to_lcm(r, ss);
      ss.reason = to_lcm(r.result.state_changed ? r.result.transition : Reason{});
      pub("CAHSOR_SUPERVISOR", ss);
      m.next_supervisor = now + m.cfg.telemetry.supervisor_period;
      if (r.result.state_changed) {
        log_info("state %s -> %s: %s", to_string(r.previous_state), to_string(r.result.state),
                 r.result.transition.text.data());
      }
    }
    // Events of the tick, each as its own supervisor message with its reason.
    for (const Reason* e :
         {&r.result.fault_clear, &r.result.engage_refused, &r.result.autonomy, &r.tx_refused}) {
      if (e->code == ReasonCode::kNone) continue;
      to_lcm(r, ss);
      ss.reason = to_lcm(*e);
      pub("CAHSOR_SUPERVISOR", ss);
      if (e->code == ReasonCode::kTxRefused)
        log_error("final transmit check: %s", e->text.data());
      else
        log_info("%s", e->text.data());
    }
  }

  // Raw CAN, batched per direction.
  auto drain_frames = [&](auto& ring, std::int8_t dir, const char* channel) {
    can_frame_batch_t b;
    b.direction = dir;
    b.t_ns = to_ns(now);
    StampedFrame f;
    while (ring.try_pop(f)) {
      can_frame_t cf;
      cf.t_ns = to_ns(f.t);
      cf.id = static_cast<std::int32_t>(f.frame.can_id);
      cf.dlc = static_cast<std::int8_t>(f.frame.dlc);
      for (int i = 0; i < 8; ++i)
        cf.data[i] = static_cast<std::int8_t>(f.frame.data[static_cast<std::size_t>(i)]);
      b.frames.push_back(cf);
    }
    b.dropped = static_cast<std::int64_t>(ring.counters().dropped);
    b.num_frames = static_cast<std::int16_t>(b.frames.size());
    if (m.cfg.telemetry.raw_can && b.num_frames > 0) pub(channel, b);
  };
  drain_frames(m.ch.can_rx, can_frame_batch_t::DIR_RX, "CAHSOR_CAN_RX");
  drain_frames(m.ch.can_tx, can_frame_batch_t::DIR_TX, "CAHSOR_CAN_TX");

  HumanCommand h;
  human_command_t hc;
  while (m.ch.human_ring.try_pop(h)) {
    to_lcm(h, hc);
    pub("CAHSOR_HUMAN_CMD", hc);
  }
  bridge::imu::ImuSample s;
  imu_sample_t is;
  while (m.ch.imu_ring.try_pop(s)) {
    to_lcm(s, is);
    pub("CAHSOR_IMU", is);
  }
  // The pose, on each new estimate; its ENU origin, once set, places every fix.
  PoseEstimate pose;
  const std::uint64_t pose_version = m.ch.pose.read(pose);
  if (pose_version != m.pose_seen) {
    m.pose_seen = pose_version;
    if (!m.enu && pose.origin_set)
      m.enu.emplace(
          bridge::gps::Geodetic{pose.origin_lat_deg, pose.origin_lon_deg, pose.origin_height_m});
    pose_t pt;
    to_lcm(pose, pt);
    pub("CAHSOR_POSE", pt);
  }
  bridge::gps::GnssFix fx;
  gps_fix_t gf;
  while (m.ch.gps_ring.try_pop(fx)) {
    to_lcm(fx, m.enu ? &*m.enu : nullptr, gf);
    pub("CAHSOR_GPS", gf);
  }
  auto drain_raw = [&](auto& ring, const std::string& device, const char* channel) {
    SerialChunk c;
    serial_chunk_t sc;
    sc.device = device;
    while (ring.try_pop(c)) {
      sc.t_ns = to_ns(c.t);
      sc.offset = static_cast<std::int64_t>(c.offset);
      sc.data.assign(c.bytes, c.bytes + c.size);
      sc.num_bytes = static_cast<std::int32_t>(c.size);
      if (m.cfg.telemetry.raw_serial) pub(channel, sc);
    }
  };
  PerceptionRecord pr;
  perception_t pe;
  while (m.ch.perception_ring.try_pop(pr)) {
    pe.t_ns = to_ns(pr.t);
    pe.seq = static_cast<std::int64_t>(pr.seq);
    pe.frame_seq = static_cast<std::int64_t>(pr.frame_seq);
    pe.frame_t_ns = ns_or_zero(pr.frame_stamp);
    pe.sender_t_ns = pr.sender_t_ns;
    pe.frames_skipped = static_cast<std::int64_t>(pr.frames_skipped);
    pe.extract_us = pr.extract_us;
    pe.rows = pr.rows;
    pe.cols = pr.cols;
    pe.grid_visible_mean = pr.grid_visible_mean;
    pe.vehicle_visible = pr.vehicle_visible;
    for (int i = 0; i < 3; ++i)
      pe.vehicle_mean_rgb[i] = pr.vehicle_mean_rgb[i];
    pub("CAHSOR_PERCEPTION", pe);
  }
  RepresentationRecord rr;
  while (m.ch.representation_ring.try_pop(rr))
    pub("CAHSOR_REPRESENTATION", to_lcm(rr));
  // The planner's newest plan (a latest-value topic: one message per plan seen).
  PlanCommand plan;
  const std::uint64_t pv = m.ch.plan.read(plan);
  if (pv != 0 && pv != Mailbox<PlanCommand>::kContended && pv != m.plan_version) {
    m.plan_version = pv;
    plan_t pl;
    pl.t_ns = to_ns(plan.stamp);
    pl.pose_t_ns = ns_or_zero(plan.pose_stamp);
    pl.seq = static_cast<std::int64_t>(plan.seq);
    pl.speed_mps = plan.speed_mps;
    pl.steer_rad = plan.steer_rad;
    pl.waypoint = plan.waypoint;
    pl.course_done = plan.course_done;
    pl.cost = plan.cost;
    pl.samples = plan.samples;
    pl.feasible_samples = plan.feasible_samples;
    pl.creep = plan.creep;
    pl.queries = plan.queries;
    pl.unknown_steps = plan.unknown_steps;
    pl.novel_steps = plan.novel_steps;
    pl.infeasible_sliding = plan.infeasible_sliding;
    pl.infeasible_roll = plan.infeasible_roll;
    pl.infeasible_bumpiness = plan.infeasible_bumpiness;
    pl.new_cells = plan.new_cells;
    pl.cycle_us = plan.cycle_us;
    pub("CAHSOR_PLAN", pl);
  }
  drain_raw(m.ch.imu_raw, m.cfg.imu.device, "CAHSOR_IMU_RAW");
  drain_raw(m.ch.gps_raw, m.cfg.gps.device, "CAHSOR_GPS_RAW");

  // The authentication epoch, for operator tools (auth_epoch_t).
  if (now >= m.next_epoch) {
    auth_epoch_t ae;
    ae.t_ns = to_ns(now);
    ae.epoch = m.auth.epoch;
    pub(bridge::auth::kEpochChannel, ae);
    m.next_epoch = now + std::chrono::seconds{1};
  }

  // Health at its period.
  if (now >= m.next_health) {
    const double dt = m.last_health == MonoTime{}
                          ? 0.0
                          : std::chrono::duration<double>(now - m.last_health).count();
    thread_health_t th;
    th.t_ns = to_ns(now);
    th.watchdog_ok = watchdog_ok;
    th.watchdog_pings = static_cast<std::int64_t>(watchdog_pings);
    th.lcm_publish_failed = static_cast<std::int64_t>(failed_);
    for (std::size_t i = 0; i < m.ch.health.size(); ++i) {
      ThreadSlot& slot = m.ch.health[i];
      thread_stat_t t;
      t.name = std::string(slot.view());
      t.critical = slot.critical;
      t.started = slot.started;
      t.realtime = slot.realtime.load(std::memory_order_relaxed);
      const std::uint64_t loops = slot.loops.load(std::memory_order_relaxed);
      t.loops = static_cast<std::int64_t>(loops);
      t.rate_hz = dt > 0.0 ? static_cast<double>(loops - m.last_loops[i]) / dt : 0.0;
      m.last_loops[i] = loops;
      t.overruns = static_cast<std::int64_t>(slot.overruns.load(std::memory_order_relaxed));
      t.max_late_ns = slot.max_late_ns.exchange(0, std::memory_order_relaxed);
      t.last_progress_ns = slot.last_progress_ns.load(std::memory_order_relaxed);
      t.allocations = slot.allocations.load(std::memory_order_relaxed);
      th.threads.push_back(t);
    }
    th.num_threads = static_cast<std::int16_t>(th.threads.size());
    const QueueInfo queues[] = {
        {"ticks", m.ch.ticks_ring.counters()},
        {"can_tx", m.ch.can_tx.counters()},
        {"can_rx", m.ch.can_rx.counters()},
        {"human", m.ch.human_ring.counters()},
        {"imu", m.ch.imu_ring.counters()},
        {"imu_raw", m.ch.imu_raw.counters()},
        {"gps", m.ch.gps_ring.counters()},
        {"gps_raw", m.ch.gps_raw.counters()},
        {"perception", m.ch.perception_ring.counters()},
        {"representation", m.ch.representation_ring.counters()},
    };
    for (const QueueInfo& q : queues) {
      queue_stat_t qs;
      qs.name = q.name;
      qs.capacity = static_cast<std::int32_t>(q.counters.capacity);
      qs.high_water = static_cast<std::int32_t>(q.counters.high_water);
      qs.pushed = static_cast<std::int64_t>(q.counters.pushed);
      qs.dropped = static_cast<std::int64_t>(q.counters.dropped);
      th.queues.push_back(qs);
    }
    th.num_queues = static_cast<std::int16_t>(th.queues.size());
    pub("CAHSOR_HEALTH", th);
    m.last_health = now;
    m.next_health = now + m.cfg.telemetry.health_period;
  }
}

}  // namespace cahsor::daemon
