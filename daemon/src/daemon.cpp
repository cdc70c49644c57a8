#include "cahsor/daemon/daemon.hpp"

#include <signal.h>
#include <sys/mman.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <optional>
#include <string>

#include <opencv2/core.hpp>

#include "cahsor/bridge/auth/message_auth.hpp"
#include "cahsor/daemon/camera_reader.hpp"
#include "cahsor/daemon/can_rx.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/control_core.hpp"
#include "cahsor/daemon/control_loop.hpp"
#include "cahsor/daemon/course_receiver.hpp"
#include "cahsor/daemon/fault_clear_receiver.hpp"
#include "cahsor/daemon/human_reader.hpp"
#include "cahsor/daemon/log.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/planner/planner_module.hpp"
#include "cahsor/daemon/planner_loop.hpp"
#include "cahsor/daemon/pose_estimator.hpp"
#include "cahsor/daemon/representation.hpp"
#include "cahsor/daemon/sd_notify.hpp"
#include "cahsor/daemon/serial_sensors.hpp"
#include "cahsor/daemon/service_notifier.hpp"
#include "cahsor/daemon/telemetry.hpp"
#include "filter_telemetry.hpp"
#include "learned_model.hpp"
#include "shared_control_filter.hpp"

namespace cahsor::daemon {

using namespace std::chrono_literals;

namespace {

sigset_t stop_signals() {
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGHUP);
  return sigs;
}

// The operator key, when something on LCM needs it (teleop, fault clear, a planner course).
// Throws naming the file.
std::optional<bridge::auth::Key> operator_key(const DaemonConfig& c) {
  const bool needed = c.human.source == HumanSource::kLcm || !c.fault_clear.lcm_channel.empty() ||
                      (c.planner.enabled && !c.planner.course_channel.empty());
  if (!needed) return std::nullopt;
  return bridge::auth::load_key(c.auth.key_file);
}

CanRxConfig can_rx_config(const DaemonConfig& cfg) {
  CanRxConfig rc;
  rc.rc_is_human = cfg.human.source == HumanSource::kRc;
  rc.rc = cfg.human.rc;
  rc.fault_clear_switch = cfg.fault_clear.rc_switch;
  rc.fault_clear_position = cfg.fault_clear.rc_position;
  rc.count_max_step = cfg.rolling_count_max_step;
  return rc;
}

// Inputs are used as long as the supervisor calls them fresh. Geometry: vehicle.wheelbase_m /
// track_m (the same the representation's odometry uses).
PoseEstimatorConfig pose_config(const DaemonConfig& cfg) {
  PoseEstimatorConfig pc;
  pc.wheelbase_m = cfg.geometry.wheelbase_m;
  pc.track_m = cfg.geometry.track_m;
  pc.vehicle_timeout = cfg.supervisor.motion_feedback_timeout;
  pc.imu_timeout = cfg.supervisor.imu.timeout;
  pc.gps_timeout = cfg.supervisor.gps.timeout;
  return pc;
}

const char* human_name(HumanSource s) {
  return s == HumanSource::kRc ? "rc" : s == HumanSource::kGamepad ? "gamepad" : "lcm";
}

// Thread stacks: the hot loops need little; LCM, OpenCV and the teleop/gamepad sources more.
constexpr std::size_t kHotStack = 256 * 1024, kBigStack = 2 * 1024 * 1024;

long long ms(Duration d) {
  return static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(d).count());
}

}  // namespace

void block_stop_signals() {
  const sigset_t sigs = stop_signals();
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
}

struct Daemon::Impl {
  DaemonConfig cfg;
  bridge::CanPort& port;
  const Clock& clock;
  Pacer& pacer;
  std::unique_ptr<Channels> ch = std::make_unique<Channels>();
  std::unique_ptr<ControlCore> core;
  SdNotifier sd = SdNotifier::from_environment();  // supervisor thread: READY, WATCHDOG, STATUS
  SdNotifier sd_main = SdNotifier::from_environment();  // main thread: STOPPING
  std::atomic<bool> control_stopped{false};
  AuthContext auth;
  // Camera -> perception -> (the learned filter): present only with a camera.
  std::unique_ptr<PatchExtractor> extractor;
  std::unique_ptr<VisionBuffers> vision;
  // The learned model (model.weights), loaded at start when the shared-control filter or the
  // planner's cahsor mode needs it, so a bad weight file stops the daemon before any thread runs.
  std::unique_ptr<const models::Model> model;
  // The CAHSOR shared-control filter before the envelope (filter.enabled).
  std::unique_ptr<SharedControlFilter> filter;
  CommandFilter* filters[1] = {nullptr};
  // Autonomous mode (planner.enabled): made at start, stepped by the planner thread.
  std::unique_ptr<planner::PlannerModule> planner;
  // The terrain representation (model.weights, with a camera or the filter): on the one loaded
  // model, made before any thread starts.
  std::unique_ptr<RepresentationEstimator> representation;

  Impl(DaemonConfig c, bridge::CanPort& p, const Clock& k, Pacer& pc)
      : cfg(std::move(c)), port(p), clock(k), pacer(pc) {
    // Before anything can start a thread (OpenCV starts its pool when the camera's buffers are
    // made): every thread inherits the mask, so SIGTERM/SIGINT/SIGHUP reach only run()'s
    // sigtimedwait and never kill the process through a thread that does not block them.
    block_stop_signals();
    auth.epoch = bridge::auth::random_id();
    auth.key = operator_key(cfg);
    core = std::make_unique<ControlCore>(cfg.supervisor, port, *ch);
    const bool planner_needs_model =
        cfg.planner.enabled && cfg.planner.mode == PlannerMode::kCahsor;
    // Perception's representation needs it whenever there is a camera and a weight file.
    const bool representation_needs_model = cfg.camera.enabled && !cfg.model.weights.empty();
    if (cfg.filter.enabled || planner_needs_model || representation_needs_model)
      model = load_model(cfg);  // ConfigError naming the profile, model.weights and the file
    if (cfg.filter.enabled) start_filter();
    if (cfg.camera.enabled) {
      extractor = std::make_unique<PatchExtractor>(cfg.camera.calibration, cfg.perception,
                                                   cfg.planner.enabled);
      vision = std::make_unique<VisionBuffers>(*extractor);
    }
    // With a camera for telemetry and the filter; without one, ψI alone for the filter.
    if (model && (cfg.camera.enabled || cfg.filter.enabled))
      representation = std::make_unique<RepresentationEstimator>(cfg, *model, *ch, clock);
    slots = register_threads();  // the daemon's own first; the planner's pool workers after
    if (cfg.planner.enabled) make_planner();
  }

  // The planner reads the pose estimate and, with a camera, perception's patch sets (it is their
  // one reader), and writes ch.plan. Throws (the daemon does not start) when it cannot run.
  void make_planner() {
    planner::GridGeometry grid;
    if (cfg.camera.enabled)
      grid = planner::grid_geometry(to_calibration(cfg.camera.calibration), cfg.perception);
    planner::PlannerPorts ports;
    ports.pose = &ch->pose;
    ports.patches = vision ? &vision->patches : nullptr;
    ports.plan = &ch->plan;
    ports.course_request = cfg.planner.course_channel.empty() ? nullptr : &ch->course_request;
    ports.health = &ch->health;
    planner =
        std::make_unique<planner::PlannerModule>(cfg, model.get(), std::move(grid), ports, clock);
    log_info("planner: %s MPPI, %d x %d rollouts, max %.1f m/s, %zu waypoints%s",
             cfg.planner.mode == PlannerMode::kCahsor ? "cahsor" : "vanilla", cfg.planner.samples,
             cfg.planner.steps, cfg.planner.max_speed_mps, cfg.waypoints.size(),
             cfg.planner.loop ? " (loop)" : "");
  }

  void start_filter() {
    filter =
        std::make_unique<SharedControlFilter>(*model, shared_control_config(cfg, *model), clock);
    filters[0] = filter.get();
    core->supervisor().set_filters(filters);
    core->set_filter_report(filter.get());
    const SharedControlConfig& f = filter->config();
    log_info(
        "filter: CAHSOR shared control, %s (%s), %d candidates, limits sliding %.3g m/s "
        "roll %.3g rad/s2 bumpiness %.3g m/s3",
        cfg.model.weights.c_str(), model_id(model->metadata()).c_str(), filter->candidates(),
        static_cast<double>(f.limits[0]), static_cast<double>(f.limits[1]),
        static_cast<double>(f.limits[2]));
  }

  // Health slots, registered before any thread runs (null: not started).
  struct Slots {
    ThreadSlot *control, *can, *imu, *gps, *human, *camera, *perception, *sup, *tel, *fault_clear,
        *pose;
    ThreadSlot *planner, *course;
  };
  Slots slots{};  // registered in the constructor
  Slots register_threads() {
    HealthRegistry& reg = ch->health;
    Slots s{};
    s.control = reg.add("control", true);
    s.can = reg.add("can_rx", true);
    s.imu = cfg.imu.enabled ? reg.add("imu", true) : nullptr;
    s.gps = cfg.gps.enabled ? reg.add("gps", true) : nullptr;
    s.human = cfg.human.source != HumanSource::kRc ? reg.add("human", true) : nullptr;
    s.camera = cfg.camera.enabled ? reg.add("camera", false) : nullptr;
    // Registered either way so health says whether it runs (a camera, or the filter's ψI).
    s.perception = reg.add("perception", false, cfg.camera.enabled || representation != nullptr);
    s.sup = reg.add("supervisor", false);
    s.tel = reg.add("telemetry", false);
    s.pose = reg.add("pose", false);
    s.fault_clear = !cfg.fault_clear.lcm_channel.empty() ? reg.add("fault_clear", false) : nullptr;
    // Not critical: a stalled planner is a stale plan, which the safety core stops on.
    s.planner = reg.add("planner", false, cfg.planner.enabled);
    s.course = cfg.planner.enabled && !cfg.planner.course_channel.empty() ? reg.add("course", false)
                                                                          : nullptr;
    return s;
  }

  void start_sensor_threads(ThreadRunner& r, const Slots& s) {
    r.spawn("cahsor-can-rx", kHotStack, [this, &r, s] {
      CanRx rx(can_rx_config(cfg), port, *ch);
      r.loop(*s.can, {"can_rx"}, [&] {
        rx.step(20ms);
        return LoopStep{};
      });
      log_can_counters(port);
    });
    if (s.imu) {
      r.spawn("cahsor-imu", kHotStack, [this, &r, s] {
        ImuReader reader(cfg, *ch, clock, pacer);
        r.loop(*s.imu, {"imu"}, [&] {
          reader.step(50);
          return LoopStep{};
        });
      });
    }
    if (s.gps) {
      r.spawn("cahsor-gps", kHotStack, [this, &r, s] {
        GpsReader reader(cfg, *ch, clock, pacer);
        r.loop(*s.gps, {"gps"}, [&] {
          reader.step(50);
          return LoopStep{};
        });
      });
    }
    if (s.human) {
      r.spawn("cahsor-human", kBigStack, [this, &r, s] {
        const std::unique_ptr<HumanInput> in = open_human_input(cfg, auth.key, auth.epoch, clock);
        HumanReader reader(*in, *ch);
        r.loop(*s.human, {"human"}, [&] {
          reader.step(50);
          return LoopStep{};
        });
      });
    }
    if (s.camera) {
      r.spawn("cahsor-camera", kBigStack, [this, &r, s] {
        const std::unique_ptr<bridge::camera::FrameSource> src = open_camera(cfg, clock);
        std::optional<LcmFrameRecorder> rec;
        if (cfg.camera.record_hz > 0) rec.emplace(cfg.telemetry.lcm_url, cfg.camera.channel);
        CameraReader reader(*src, vision->frames, *ch, clock, pacer, rec ? &*rec : nullptr,
                            cfg.camera.record_hz, cfg.camera.jpeg_quality);
        r.loop(*s.camera, {"camera"}, [&] {
          reader.step(100);
          return LoopStep{};
        });
        log_info(
            "camera: %llu frames (%llu the previous image again), %llu recorded, %llu dropped "
            "by a failed JPEG pass",
            static_cast<unsigned long long>(reader.frames()),
            static_cast<unsigned long long>(reader.repeats()),
            static_cast<unsigned long long>(reader.recorded()),
            static_cast<unsigned long long>(reader.jpeg_failures()));
      });
    }
    if (s.fault_clear) {
      r.spawn("cahsor-fclear", kBigStack, [this, &r, s] {
        FaultClearReceiver receiver(cfg, auth, *ch, clock, pacer);
        r.loop(*s.fault_clear, {"fault_clear", false}, [&] {
          receiver.step(50);
          return LoopStep{};
        });
      });
    }
    if (s.course) {
      r.spawn("cahsor-course", kBigStack, [this, &r, s] {
        CourseReceiver receiver(cfg, auth, *ch, clock, pacer);
        r.loop(*s.course, {"course", false}, [&] {
          receiver.step(50);
          return LoopStep{};
        });
      });
    }
    if (planner) {
      r.spawn("cahsor-planner", kBigStack, [this, &r, s] {
        PlannerLoop loop(*planner, cfg.planner.rate_hz, clock, pacer);
        r.loop(*s.planner, {"planner"}, [&] { return loop.step(); });
      });
    } else {
      log_info("planner: not started (planner.enabled = false)");
    }
    if (cfg.camera.enabled) {
      r.spawn("cahsor-percept", kBigStack, [this, &r, s] {
        Perception perception(*extractor, *vision, *ch, clock, pacer, representation.get());
        r.loop(*s.perception, {"perception"}, [&] {
          const bool made = perception.step();
          return LoopStep{made, perception.overruns()};
        });
      });
      if (!representation) log_info("perception: no representation (model.weights not set)");
    } else if (representation) {
      r.spawn("cahsor-percept", kBigStack, [this, &r, s] {
        InertialPerception perception(*representation, clock, pacer);
        r.loop(*s.perception, {"perception"}, [&] { return LoopStep{perception.step(), 0}; });
      });
      log_info("perception: the inertial representation only (camera.enabled = false)");
    } else {
      log_info("perception: not started (camera.enabled = false)");
    }
  }

  void start_control_threads(ThreadRunner& r, const Slots& s, ServiceNotifier& notifier,
                             Telemetry& tel) {
    r.spawn("cahsor-control", kHotStack, [this, &r, s] {
      apply_realtime(cfg.control, *s.control);
      ControlLoop loop(*core, cfg.control.rate_hz, clock, pacer);
      const bool hung = r.loop(*s.control, {"control"}, [&] { return loop.step(); });
      loop.finish(hung);
      control_stopped.store(true, std::memory_order_release);
    });
    r.spawn("cahsor-pose", kHotStack, [this, &r, s] {
      PoseEstimator pose(pose_config(cfg), *ch);
      r.loop(*s.pose, {"pose", true, 20ms}, [&] {
        pose.step(clock.now());
        return LoopStep{};
      });
    });
    r.spawn("cahsor-super", kHotStack, [this, &r, s, &notifier] {
      r.loop(*s.sup, {"supervisor", false, 20ms}, [&] {
        notifier.step(clock.now());
        return LoopStep{};
      });
    });
    r.spawn("cahsor-telem", kBigStack, [this, &r, s, &notifier, &tel] {
      r.loop(*s.tel, {"telemetry", false, 10ms}, [&] {
        tel.step(clock.now(), notifier.watchdog_ok(), notifier.pings());
        return LoopStep{};
      });
      // Last records, once the control thread has made its last tick (every 0x111 it wrote is
      // in the log).
      while (!control_stopped.load(std::memory_order_acquire))
        pacer.sleep_until(clock.now() + 1ms);
      tel.step(clock.now(), false, notifier.pings());
    });
  }

  // Until a stop signal; then the controlled stop, as long as control.shutdown_timeout allows.
  void wait_for_stop() {
    const sigset_t sigs = stop_signals();  // blocked since construction
    int sig = 0;
    const timespec poll_ts{0, 200 * 1000 * 1000};
    while (sig <= 0)
      sig = sigtimedwait(&sigs, nullptr, &poll_ts);
    log_info("signal %d: stopping under control", sig);
    sd_main.stopping();
    ch->shutdown.store(true);
    // The supervisor stops under control in every state (a FAULT ramp included) and says when
    // the command is zero at measured standstill; then the control thread sends its final zero.
    const MonoTime deadline = clock.now() + cfg.control.shutdown_timeout;
    while (!ch->safe_to_exit.load(std::memory_order_acquire) && clock.now() < deadline)
      pacer.sleep_until(clock.now() + 10ms);
    const char* st = to_string(static_cast<State>(ch->state.load()));
    if (ch->safe_to_exit.load())
      log_info("shutdown: controlled stop complete (state %s)", st);
    else
      log_error("shutdown: no measured standstill within %lld ms (state %s); stopping anyway",
                ms(cfg.control.shutdown_timeout), st);
  }

  void log_stopped() const {
    const ControlCounters& cc = core->counters();
    log_info(
        "stopped: %llu ticks, %llu motion frames, %llu enable frames, %llu send failures, "
        "first motion frame at tick %llu, %llu overruns, %llu fault clear frames, "
        "%llu frames refused by the final check, %llu contended topic reads",
        static_cast<unsigned long long>(cc.ticks),
        static_cast<unsigned long long>(cc.motion_frames),
        static_cast<unsigned long long>(cc.enable_frames),
        static_cast<unsigned long long>(cc.send_failed),
        static_cast<unsigned long long>(cc.first_motion_tick),
        static_cast<unsigned long long>(ch->health[0].overruns.load()),
        static_cast<unsigned long long>(cc.fault_clear_frames),
        static_cast<unsigned long long>(cc.tx_refused),
        static_cast<unsigned long long>(cc.mailbox_contended));
  }

  int run() {
    if (cfg.control.lock_memory) {
      if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
        log_info("memory locked (mlockall)");
      else
        log_warn("mlockall refused (%s): pages may fault in the control loop",
                 std::strerror(errno));
    }
    if (!sd.error().empty()) log_warn("sd_notify: %s", sd.error().c_str());
    // OpenCV (camera conversions) runs in the caller's thread: no pool spreading work over the
    // control thread's core.
    cv::setNumThreads(0);
    Telemetry tel(cfg, *ch, auth);
    if (filter) tel.set_filter_model(model_id(model->metadata()));
    if (!tel.good()) log_error("telemetry: %s; continuing without telemetry", tel.error().c_str());

    const MonoTime start = clock.now();
    ServiceNotifier notifier({cfg.watchdog.stall_timeout, cfg.control.rate_hz, cfg.can_uri}, sd,
                             *ch, start);
    ThreadRunner runner(clock, pacer, start, StallHook::from_environment());
    start_sensor_threads(runner, slots);
    start_control_threads(runner, slots, notifier, tel);
    log_info("running: config %s, CAN %s, human %s, imu %s, gps %s, watchdog %lld ms",
             cfg.file.c_str(), cfg.can_uri.c_str(), human_name(cfg.human.source),
             cfg.imu.enabled ? cfg.imu.device.c_str() : "off",
             cfg.gps.enabled ? cfg.gps.device.c_str() : "off", ms(sd.watchdog_interval()));

    wait_for_stop();
    runner.request_stop();
    runner.join();
    log_stopped();
    return 0;
  }
};

Daemon::Daemon(DaemonConfig cfg, bridge::CanPort& port, const Clock& clock, Pacer& pacer)
    : impl_(std::make_unique<Impl>(std::move(cfg), port, clock, pacer)) {}
Daemon::~Daemon() = default;
int Daemon::run() {
  return impl_->run();
}

}  // namespace cahsor::daemon
