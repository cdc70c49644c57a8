#include "cahsor/sim/runner.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <stdexcept>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/human_command_t.hpp"
#include "cahsor/sim/drivers.hpp"
#include "cahsor/sim/faults.hpp"
#include "cahsor/sim/pty_link.hpp"
#include "cahsor/sim/recorder.hpp"
#include "cahsor/sim/sensors.hpp"
#include "cahsor/sim/simulation.hpp"
#include "cahsor/sim/worlds.hpp"

namespace cahsor::sim {

namespace bridge = cahsor::bridge;
namespace hunter = cahsor::bridge::hunter;

namespace {

void flip_can_bit(bridge::CanFrame& f, std::mt19937_64& rng) {
  if (f.dlc == 0) return;
  const auto byte = static_cast<std::size_t>(rng() % f.dlc);
  f.data[byte] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
}
void flip_serial_byte(std::vector<std::uint8_t>& b, std::mt19937_64& rng) {
  if (b.empty()) return;
  b[static_cast<std::size_t>(rng() % b.size())] ^= static_cast<std::uint8_t>(1 + rng() % 255);
}

double parse_speed(const std::string& s, const VehicleParams& v) {
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || !(std::abs(x) <= v.max_speed))
    throw ConfigError("driver line:SPEED: '" + s + "' is not a speed within the vehicle's limit");
  return x;
}

}  // namespace

SimConfig run_config(const RunOptions& o) {
  const std::string d = default_config_dir();
  const std::string vehicle = o.vehicle.empty() ? d + "/vehicle_hunter_se.yaml" : o.vehicle;
  const std::string sensors = o.sensors.empty() ? d + "/sensors.yaml" : o.sensors;
  SimConfig cfg;
  std::string world = o.world;
  // The dataset command records worlds of a set: the training worlds unless told otherwise.
  if (o.mode == "collect" && world.empty()) {
    if (!o.course.empty())
      throw ConfigError("collect records a world of a set (--world SET --seed N), not --course");
    world = "train";
  }
  if (world.empty()) {
    cfg = load_config(vehicle, o.course.empty() ? d + "/course_loop.yaml" : o.course, sensors,
                      o.seed, o.terrain);
  } else {
    if (!o.course.empty()) throw ConfigError("--world and --course: give one of them");
    const WorldSets w = load_worlds(o.worlds.empty() ? default_worlds_path() : o.worlds);
    cfg = load_config(vehicle, w.base_course, sensors, o.seed, o.terrain);
    cfg.course = world_course(w, world, o.seed, cfg.course);
  }
  // The explore driver goes onto held-out terrain types: only where nothing is trained on.
  if (o.driver == "explore" && cfg.course.world_set != "heldout_location")
    throw ConfigError(
        "the explore driver drives held-out terrain: only in world set "
        "'heldout_location' (--world heldout_location --seed N)");
  if (o.start) cfg.course.start = *o.start;
  return cfg;
}

RunResult run(const RunOptions& o, const std::atomic<bool>* stop) {
  const SimConfig cfg = run_config(o);
  const WorldId world_id{cfg.course.world_set, cfg.seed};
  if (o.csv_every < 1) throw ConfigError("--csv-every: must be >= 1");
  FaultSchedule faults(o.scenario.empty() ? std::vector<Fault>{} : load_faults(o.scenario));
  for (const auto& f : o.faults)
    faults.add(parse_fault(f));

  Simulation sim(cfg);
  Terrain& terrain = sim.terrain();
  World& world = sim.world();
  VehicleEcu& ecu = sim.ecu();
  ImuModel imu(cfg.sensors.imu, cfg.seed);
  GpsModel gps(cfg.sensors.gps, cfg.course, cfg.seed);
  Camera camera(cfg.sensors.camera, terrain);
  std::mt19937_64 reset_rng(hash64(cfg.seed ^ 0x5E7ull));

  std::unique_ptr<Driver> driver;
  if (o.driver == "human")
    driver = std::make_unique<AggressiveHuman>(terrain, cfg.vehicle, o.laps);
  else if (o.driver == "collect" || o.driver == "explore")
    driver = std::make_unique<CollectDriver>(terrain, cfg.vehicle, cfg.seed, o.driver == "explore");
  else if (o.driver.rfind("replay:", 0) == 0)
    driver = std::make_unique<JoystickReplay>(o.driver.substr(7), cfg.vehicle);
  else if (o.driver.rfind("line:", 0) == 0)
    driver =
        std::make_unique<LineDriver>(parse_speed(o.driver.substr(5), cfg.vehicle), cfg.vehicle);
  else if (o.driver.rfind("maneuver:", 0) == 0)
    driver = std::make_unique<ManeuverDriver>(ManeuverDriver::parse(o.driver.substr(9)));
  else if (o.driver != "none")
    throw ConfigError("unknown driver '" + o.driver + "'");
  const bool hil = o.mode == "hil";
  // The collection drivers: stuck or rolled-over runs are put back (on training ground for
  // collect, anywhere for explore).
  const bool collecting = driver && (driver->name() == "collect" || driver->name() == "explore");
  // Without a daemon the scripted human drives the vehicle directly in RC mode; in HIL the RC
  // is in command mode (SWB up) so the daemon reads the sticks on 0x241 and commands on 0x111.
  const bool via_rc = hil || (driver && driver->name() == "human");
  const bool rc_direct = o.rc_direct || (!hil && via_rc);

  std::unique_ptr<bridge::CanPort> port;
  if (hil) port = bridge::open_can_port(o.can_uri);
  std::unique_ptr<PtyLink> imu_pty, gps_pty;
  if (!o.imu_link.empty()) {
    imu_pty = std::make_unique<PtyLink>(o.imu_link);
    imu_pty->plug();
  }
  if (!o.gps_link.empty()) {
    gps_pty = std::make_unique<PtyLink>(o.gps_link);
    gps_pty->plug();
  }
  std::unique_ptr<Recorder> rec, live;
  if (!o.log.empty()) rec = std::make_unique<Recorder>("file://" + o.log);
  if (hil && !o.lcm_url.empty()) live = std::make_unique<Recorder>(o.lcm_url);
  if ((rec && !rec->good()) || (live && !live->good()))
    throw std::runtime_error("LCM output not ready");
  std::ofstream csv;
  if (!o.csv.empty()) {
    csv.open(o.csv);
    if (!csv) throw std::runtime_error(o.csv + ": cannot write");
    csv << "t,x,y,z,roll,pitch,yaw,speed,v_lat,cmd_speed,cmd_steer,steer,sliding,roll_metric,"
           "bumpiness,terrain,training,wheels,mode,error_code,reset,mu,rolling_resistance,"
           "roughness_rms,roughness_wavelength,contact_timeconst,stone_height,stone_spacing,"
           "wetness,density,dust,wheel_mu_min,wheel_load_min,ax,ay,az,gx,gy,gz\n";
  }
  if (!hil && !via_rc) ecu.enable_can_mode(0);

  FaultyChannel<bridge::CanFrame> can_ch(FaultTarget::kCan, faults, hash64(cfg.seed ^ 1),
                                         flip_can_bit);
  FaultyChannel<std::vector<std::uint8_t>> imu_ch(FaultTarget::kImu, faults, hash64(cfg.seed ^ 2),
                                                  flip_serial_byte);
  FaultyChannel<std::vector<std::uint8_t>> gps_ch(FaultTarget::kGps, faults, hash64(cfg.seed ^ 3),
                                                  flip_serial_byte);

  std::vector<bridge::CanFrame> fb, host_rx;
  std::vector<std::uint8_t> last_jpeg;
  DriveCommand cmd;
  std::int64_t gps_count = 0;
  std::int64_t imu_seq = 0, cam_seq = 0, tick = 0, can_rx = 0, can_tx = 0;
  double next_cam = 1.0 / cfg.sensors.camera.rate_hz, next_cmd = 0, stuck_since = -1.0,
         released_at = -1.0;
  bool bus_off = false;
  std::vector<bool> fault_on(faults.all().size(), false);
  std::optional<bridge::CanFrame> held_rc;  // the 0x241 a frozen RC receiver repeats
  double next_foreign = 0;                  // the second commander's next 0x111
  double progress_t = 0, progress_x = cfg.course.start[0], progress_y = cfg.course.start[1];
  const auto wall0 = std::chrono::steady_clock::now();
  timespec ts0{};
  clock_gettime(CLOCK_MONOTONIC, &ts0);

  // Whole ticks, counted: summing tick lengths would drift by one tick over a run.
  const auto total_ticks = static_cast<std::int64_t>(std::llround(o.duration / sim.tick_s()));
  // HIL: after the run the world stays up for --linger seconds (or until a signal), the operator's
  // sticks centred and the autonomy switch up, recording and CSV off, so that the daemon can be
  // stopped under control against a vehicle that still answers. -1: the run goes on.
  std::int64_t linger_end = -1;
  RunResult res;
  res.world_set = world_id.set;
  res.seed = world_id.seed;
  bool closed = false;
  // The run's figures, taken when it ends: the linger after it is not part of them.
  auto close_run = [&] {
    res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    res.sim_s = sim.t();
    res.resets = sim.resets();
    res.can_rx = can_rx;
    res.can_tx = can_tx;
    res.imu_packets = imu_seq;
    res.gps_messages = gps_count;
    res.camera_frames = cam_seq;
    res.serial_bytes_dropped =
        (imu_pty ? imu_pty->dropped_bytes() : 0) + (gps_pty ? gps_pty->dropped_bytes() : 0);
    closed = true;
  };
  while (!(stop != nullptr && *stop)) {
    if (linger_end < 0 && (tick >= total_ticks || (driver && driver->done(sim.t())))) {
      close_run();
      if (!hil || o.linger_s <= 0) break;
      linger_end = tick + static_cast<std::int64_t>(std::llround(o.linger_s / sim.tick_s()));
      std::printf(
          "hunter-sim: run over at %.2f s; the world stays up for %.1f s (a signal "
          "ends it)\n",
          res.sim_s, o.linger_s);
      std::fflush(stdout);
    }
    if (linger_end >= 0 && tick >= linger_end) break;
    const bool lingering = linger_end >= 0;
    Recorder* const recorder = lingering ? nullptr : rec.get();
    const double t = sim.t();
    // ---- faults starting or ending now, announced on LCM with the host's monotonic time (the
    // daemon's clock) so that a recording times injection -> detection
    for (std::size_t i = 0; i < fault_on.size(); ++i) {
      const Fault& f = faults.all()[i];
      const bool on = t >= f.start && t < f.end;
      if (on == fault_on[i]) continue;
      fault_on[i] = on;
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      if (recorder) recorder->fault(t, sim_mono_ns(t), to_string(f), on);
      if (live) live->fault(t, now.tv_sec * 1000000000LL + now.tv_nsec, to_string(f), on);
    }
    // ---- CAN from the host
    const bool off_now = faults.active(FaultKind::kBusOff, FaultTarget::kCan, t).has_value();
    if (port) {
      if (off_now != bus_off) {
        port->send(bridge::error_frame_for(off_now ? bridge::BusEvent::kBusOff
                                                   : bridge::BusEvent::kRestarted));
        bus_off = off_now;
      }
      host_rx.clear();
      while (auto f = port->receive(cahsor::Duration::zero())) {
        if (bus_off) continue;  // a bus-off controller hears nothing
        ecu.on_frame(f->frame, t);
        host_rx.push_back(f->frame);
      }
      if (recorder) recorder->can(t, true, host_rx);
      // A second commander on the bus: the vehicle and the host both receive its 0x111.
      const auto foreign = faults.active(FaultKind::kCommander, FaultTarget::kCan, t);
      if (foreign && !bus_off && t + 1e-9 >= next_foreign) {
        next_foreign = t + 0.02;
        const bridge::CanFrame f =
            hunter::HunterCodec::encode(hunter::MotionCommand{*foreign, 0.0}).frame;
        ecu.on_frame(f, t);
        port->send(f);
      }
    }
    // ---- driver, every 20 ms
    if (driver && t + 1e-9 >= next_cmd) {
      next_cmd += 0.02;
      cmd = lingering ? DriveCommand{} : driver->command(world.state(), t);
      if (via_rc) {
        RcInput rc = ecu.rc();
        rc.swb = rc_direct ? hunter::SwitchPos::kMiddle : hunter::SwitchPos::kUp;
        // The deadman SWA: a person flips it down to engage after power-on, and flips it up and
        // down again when the daemon has stopped the vehicle (it needs a rising edge after any
        // stop or fault) while they still want to drive.
        // Under autonomy (--rc-autonomy) the operator wants the vehicle to move although the
        // sticks are centred.
        const bool autonomy = !lingering && o.rc_autonomy_s >= 0 && t >= o.rc_autonomy_s;
        const bool stuck =
            !rc_direct && (cmd.speed > 0.5 || autonomy) && std::abs(world.state().speed) < 0.1;
        stuck_since = stuck ? (stuck_since < 0 ? t : stuck_since) : -1.0;
        if (t < 1.0 || (stuck_since >= 0 && t - stuck_since > 1.5)) {
          rc.swa = hunter::SwitchPos::kUp;
          released_at = t;
          stuck_since = -1.0;
        } else if (t - released_at > 0.3) {
          rc.swa = hunter::SwitchPos::kDown;
        }
        // SWD down 0.7 s after the deadman went down (the daemon engaged in between).
        rc.swd =
            autonomy && t - released_at > 1.0 ? hunter::SwitchPos::kDown : hunter::SwitchPos::kUp;
        rc.throttle = cmd.speed / 4.8;
        rc.steer = cmd.steer / cfg.vehicle.max_steer_inner;
        ecu.set_rc(rc);
      } else {
        ecu.command(cmd.speed, cmd.steer, t);
        if (recorder)
          recorder->can(
              t, true,
              {hunter::HunterCodec::encode(hunter::MotionCommand{cmd.speed, cmd.steer}).frame});
      }
      if (recorder) {
        recorder->command(
            t, tick,
            via_rc ? cahsor::human_command_t::SOURCE_RC : cahsor::human_command_t::SOURCE_LCM, cmd,
            !via_rc);
      }
    }
    // ---- injected faults on the vehicle, the RC link and the receiver
    if (via_rc) {
      RcInput rc = ecu.rc();
      rc.connected = !faults.active(FaultKind::kUnplug, FaultTarget::kRc, t).has_value();
      ecu.set_rc(rc);
    }
    ecu.set_injected_faults(static_cast<std::uint16_t>(
        faults.active(FaultKind::kVehicle, FaultTarget::kVehicle, t).value_or(0)));
    if (auto f = faults.active(FaultKind::kFix, FaultTarget::kGps, t)) {
      gps.force_fix(*f < 0.5   ? FixState::kNone
                    : *f < 1.5 ? FixState::kAutonomous
                               : FixState::kRtkFloat);
    } else {
      gps.force_fix(std::nullopt);
    }
    // ---- physics
    sim.tick();
    ++tick;
    const double tn = sim.t();
    bool reset = false;
    if (o.recover_s > 0) {
      std::uniform_real_distribution<double> ux(4.0, terrain.width() - 4.0),
          uy(4.0, terrain.depth() - 4.0), uyaw(-M_PI, M_PI);
      double rx = world.state().pos.x, ry = world.state().pos.y;
      if (collecting && driver->name() == "collect") {
        for (int k = 0; k < 32; ++k) {
          rx = ux(reset_rng);
          ry = uy(reset_rng);
          if (terrain.kind_at(rx, ry).training) break;
        }
      }
      rx = std::clamp(rx, 2.0, terrain.width() - 2.0);
      ry = std::clamp(ry, 2.0, terrain.depth() - 2.0);
      const double ryaw = uyaw(reset_rng);
      reset = sim.recover_if_rolled(o.recover_s, rx, ry, ryaw);
      // A collection run that wedges the vehicle between stones or high-centres it on one would
      // record minutes of standing still: after 5 s with under 1 m of progress it is carried
      // off, like one that rolled over.
      if (collecting && tn - progress_t >= 5.0) {
        const auto& p = world.state().pos;
        const bool stuck = !reset && std::hypot(p.x - progress_x, p.y - progress_y) < 1.0;
        if (stuck) {
          sim.put_back(rx, ry, ryaw);
          reset = true;
        }
        progress_t = tn;
        progress_x = world.state().pos.x;
        progress_y = world.state().pos.y;
      }
    }
    const TruthState& s = world.state();
    // ---- IMU
    const ImuReading ir = imu.sample(s);
    auto ib = ImuModel::encode(ir);
    if (recorder) recorder->imu(tn, imu_seq, ir, ib);
    ++imu_seq;
    if (imu_pty) {
      const bool unplug = faults.active(FaultKind::kUnplug, FaultTarget::kImu, tn).has_value();
      if (unplug && imu_pty->plugged()) imu_pty->unplug();
      if (!unplug && !imu_pty->plugged()) imu_pty->plug();
      imu_ch.push(tn, std::move(ib));
      for (auto& b : imu_ch.ready(tn))
        imu_pty->write(b);
    }
    // ---- GPS
    for (const auto& g : gps.update(s)) {
      ++gps_count;
      auto gb = GpsModel::encode(g, cfg.sensors.gps.nmea);
      if (recorder) recorder->gps(tn, g, gps.frame(), gb);
      if (gps_pty) gps_ch.push(tn, std::move(gb));
    }
    if (gps_pty) {
      const bool unplug = faults.active(FaultKind::kUnplug, FaultTarget::kGps, tn).has_value();
      if (unplug && gps_pty->plugged()) gps_pty->unplug();
      if (!unplug && !gps_pty->plugged()) gps_pty->plug();
      for (auto& b : gps_ch.ready(tn))
        gps_pty->write(b);
    }
    // ---- CAN feedback
    fb.clear();
    ecu.feedback(tn, fb);
    const bool rc_frozen = faults.active(FaultKind::kFreeze, FaultTarget::kRc, tn).has_value();
    for (auto& f : fb) {
      if (f.can_id != hunter::kIdRcState) continue;
      if (rc_frozen && held_rc)
        f = *held_rc;
      else
        held_rc = f;
    }
    if (recorder) recorder->can(tn, false, fb);
    if (port) {
      for (auto& f : fb)
        can_ch.push(tn, f);
      for (auto& f : can_ch.ready(tn)) {
        if (bus_off) continue;
        if (port->send(f).ok()) ++can_tx;
      }
    }
    can_rx += static_cast<std::int64_t>(host_rx.size());
    // ---- camera
    const bool cam_due = (recorder || live) && tn + 1e-9 >= next_cam;
    if (cam_due) next_cam += 1.0 / cfg.sensors.camera.rate_hz;
    // An unplugged camera sends nothing; a frozen one repeats its last frame.
    if (cam_due && !faults.active(FaultKind::kUnplug, FaultTarget::kCamera, tn)) {
      if (!faults.active(FaultKind::kFreeze, FaultTarget::kCamera, tn) || last_jpeg.empty()) {
        last_jpeg = Camera::jpeg(camera.render(s, tn), cfg.sensors.camera.jpeg_quality);
      }
      if (recorder)
        recorder->camera(tn, cam_seq, cfg.sensors.camera.width, cfg.sensors.camera.height,
                         last_jpeg);
      if (live)
        live->camera(tn, cam_seq, cfg.sensors.camera.width, cfg.sensors.camera.height, last_jpeg);
      ++cam_seq;
    }
    if (recorder) {
      if (tick % 4 == 0) recorder->vehicle(tn, ecu, s, can_rx, can_tx);
      recorder->truth(tn, s, sim.metrics(), world_id, reset);
    }
    if (csv.is_open() && !lingering && (tick % o.csv_every == 0 || reset)) {
      const Metrics& m = sim.metrics();
      const SurfaceProps& p = s.centre_surface;
      double mu_min = p.friction, load_min = s.wheel_load[0];
      for (std::size_t w = 0; w < 4; ++w) {
        mu_min = std::min(mu_min, s.wheel_surface[w].friction);
        load_min = std::min(load_min, s.wheel_load[w]);
      }
      char line[1024];
      std::snprintf(
          line, sizeof line,
          "%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.3f,%.3f,%"
          "s,%d,%d,%d,%d,%d,%.4f,%.4f,%.5f,%.3f,%.4f,%.4f,%.3f,%.3f,%.3f,%.3f,%.4f,%.1f,"
          "%.4f,%.4f,%.4f,%.5f,%.5f,%.5f\n",
          tn, s.pos.x, s.pos.y, s.pos.z, s.roll, s.pitch, s.yaw, s.speed, s.vel_body.y, cmd.speed,
          cmd.steer, s.steer_inner, m.sliding, m.roll, m.bumpiness, terrain_name(p.type),
          p.training ? 1 : 0, s.wheels_on_ground, ecu.status().mode_raw, ecu.status().error_code,
          reset ? 1 : 0, p.friction, p.rolling_resistance, p.roughness_rms, p.roughness_wavelength,
          p.contact_timeconst, p.stone_height, p.stone_spacing, p.wetness, p.density, p.dust,
          mu_min, load_min, ir.accel.x, ir.accel.y, ir.accel.z, ir.gyro.x, ir.gyro.y, ir.gyro.z);
      csv << line;
    }
    // ---- pacing
    if (o.realtime) {
      timespec ts = ts0;
      const auto ns = static_cast<long long>(tn * 1e9);
      ts.tv_sec += static_cast<time_t>(ns / 1000000000LL);
      ts.tv_nsec += static_cast<long>(ns % 1000000000LL);
      if (ts.tv_nsec >= 1000000000L) {
        ts.tv_sec += 1;
        ts.tv_nsec -= 1000000000L;
      }
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    }
  }
  if (!closed) close_run();  // stopped by a signal before the run was over
  if (rec) {
    res.log_events = rec->events();
    res.log_bytes = rec->bytes();
  }
  return res;
}

}  // namespace cahsor::sim
