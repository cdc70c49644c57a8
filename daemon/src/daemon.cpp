#include "cahsor/daemon/daemon.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>
#include <time.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "cahsor/bridge/auth/message_auth.hpp"
#include "cahsor/bridge/camera/frame_source.hpp"
#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/human/gamepad.hpp"
#include "cahsor/bridge/human/rc_mapping.hpp"
#include "cahsor/bridge/human/teleop_lcm.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/can_rx.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/control_core.hpp"
#include "cahsor/daemon/log.hpp"
#include "cahsor/daemon/perception.hpp"
#include "cahsor/daemon/schedule.hpp"
#include "cahsor/daemon/sd_notify.hpp"
#include "cahsor/daemon/serial_sensors.hpp"
#include "cahsor/daemon/telemetry.hpp"
#include "cahsor/daemon/triple_buffer.hpp"

namespace cahsor::daemon {

namespace hunter = bridge::hunter;
namespace human = bridge::human;
using namespace std::chrono_literals;

namespace {

timespec to_timespec(MonoTime t) {
  const std::int64_t ns = to_ns(t);
  return timespec{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
}

void sleep_until(MonoTime t) {
  const timespec ts = to_timespec(t);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

#ifdef CAHSOR_TEST_HOOKS
// Test builds only (CMake CAHSOR_TEST_HOOKS): CAHSOR_TEST_STALL=<thread>:<ms>.
struct StallHook {
  std::string thread;
  Duration after{};
  static StallHook from_environment() {
    StallHook h;
    if (const char* v = std::getenv("CAHSOR_TEST_STALL")) {
      const std::string s(v);
      const auto colon = s.find(':');
      if (colon != std::string::npos) {
        h.thread = s.substr(0, colon);
        h.after = std::chrono::milliseconds{std::strtoll(s.c_str() + colon + 1, nullptr, 10)};
      }
    }
    return h;
  }
};
#endif

sigset_t stop_signals() {
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  sigaddset(&sigs, SIGHUP);
  return sigs;
}

// The operator key, when something on LCM needs it (teleop, fault clear). Throws naming the file.
std::optional<bridge::auth::Key> operator_key(const DaemonConfig& c) {
  const bool needed = c.human.source == HumanSource::kLcm || !c.fault_clear.lcm_channel.empty();
  if (!needed) return std::nullopt;
  return bridge::auth::load_key(c.auth.key_file);
}

}  // namespace

struct Daemon::Impl {
  DaemonConfig cfg;
  const Clock& clock = SteadyClock::instance();
  std::unique_ptr<Channels> ch = std::make_unique<Channels>();
  std::unique_ptr<bridge::CanPort> port;
  std::unique_ptr<ControlCore> core;
  SdNotifier sd = SdNotifier::from_environment();  // supervisor thread: READY, WATCHDOG, STATUS
  SdNotifier sd_main = SdNotifier::from_environment();  // main thread: STOPPING
  std::atomic<bool> running{true};
  std::atomic<bool> control_stopped{false};
  std::atomic<bool> watchdog_ok{false};
  std::atomic<std::uint64_t> watchdog_pings{0};
  MonoTime start{};
  AuthContext auth;
#ifdef CAHSOR_TEST_HOOKS
  StallHook stall = StallHook::from_environment();
#endif
  std::vector<pthread_t> threads;
  struct Thread {
    Impl* self;
    std::string name;
    std::function<void()> body;
  };
  std::vector<std::unique_ptr<Thread>> thread_args;
  // Camera -> perception -> (the learned filter): present only with a camera.
  struct Vision {
    PatchExtractor extractor;
    TripleBuffer<CameraImage> frames;
    TripleBuffer<PatchSet> patches;
    explicit Vision(const DaemonConfig& c) : extractor(c.camera.calibration, c.perception) {
      frames.init([&](CameraImage& f) { f.bgr.create(extractor.image_size(), CV_8UC3); });
      patches.init([&](PatchSet& p) { extractor.init(p); });
    }
  };
  std::unique_ptr<Vision> vision;

  explicit Impl(DaemonConfig c) : cfg(std::move(c)) {
    // Before anything can start a thread (OpenCV starts its pool when the camera's buffers are
    // made): every thread inherits the mask, so SIGTERM/SIGINT/SIGHUP reach only main's
    // sigtimedwait and never kill the process through a thread that does not block them.
    const sigset_t sigs = stop_signals();
    pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
    auth.epoch = bridge::auth::random_id();
    auth.key = operator_key(cfg);
    bridge::CanPortOptions opt;
    port = bridge::open_can_port(cfg.can_uri, opt);
    core = std::make_unique<ControlCore>(cfg.supervisor, *port, *ch);
    if (cfg.camera.enabled) vision = std::make_unique<Vision>(cfg);
  }

  // A thread that should stall now (test hook) sleeps without progress until stop, and reports
  // that it did: a hung thread does nothing more (the control thread sends no final frame).
  bool maybe_stall([[maybe_unused]] const char* name, [[maybe_unused]] MonoTime now) {
#ifdef CAHSOR_TEST_HOOKS
    if (stall.thread != name || now - start < stall.after) return false;
    log_warn("test fault hook: thread '%s' stalls now (CAHSOR_TEST_STALL) t_ns=%lld", name,
             static_cast<long long>(to_ns(now)));
    while (running.load())
      sleep_until(clock.now() + 50ms);
    return true;
#else
    return false;
#endif
  }

  void spawn(const std::string& name, std::size_t stack, std::function<void()> body) {
    auto arg = std::make_unique<Thread>(Thread{this, name, std::move(body)});
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, stack);
    pthread_t t;
    const int rc = pthread_create(
        &t, &attr,
        [](void* p) -> void* {
          auto* a = static_cast<Thread*>(p);
          pthread_setname_np(pthread_self(), a->name.substr(0, 15).c_str());
          a->body();
          return nullptr;
        },
        arg.get());
    pthread_attr_destroy(&attr);
    if (rc != 0) throw std::runtime_error("pthread_create(" + name + "): " + std::strerror(rc));
    threads.push_back(t);
    thread_args.push_back(std::move(arg));
  }

  // ---------------------------------------------------------------- threads
  void can_rx_thread(ThreadSlot* slot) {
    CanRxConfig rc;
    rc.rc_is_human = cfg.human.source == HumanSource::kRc;
    rc.rc = cfg.human.rc;
    rc.fault_clear_switch = cfg.fault_clear.rc_switch;
    rc.fault_clear_position = cfg.fault_clear.rc_position;
    rc.count_max_step = cfg.rolling_count_max_step;
    CanRx rx(rc, *port, *ch);
    const std::uint64_t base = thread_allocations();
    while (running.load(std::memory_order_relaxed)) {
      rx.step(20ms);
      const MonoTime now = clock.now();
      slot->progress(now);
      slot->allocations.store(static_cast<std::int64_t>(thread_allocations() - base),
                              std::memory_order_relaxed);
      maybe_stall("can_rx", now);
    }
    log_can_counters(port->counters());
  }

  // What the port saw, once its reader stopped (frames the control thread sends after this are
  // not in tx).
  void log_can_counters(const bridge::CanPortCounters& c) const {
    log_info(
        "CAN %s: rx %llu frames (%llu error frames), dropped before us %llu, malformed %llu, "
        "sequence gaps %llu, rx errors %llu; tx %llu, would block %llu, failed %llu",
        cfg.can_uri.c_str(), static_cast<unsigned long long>(c.rx_frames),
        static_cast<unsigned long long>(c.rx_error_frames),
        static_cast<unsigned long long>(c.dropped), static_cast<unsigned long long>(c.malformed),
        static_cast<unsigned long long>(c.sequence_gaps),
        static_cast<unsigned long long>(c.rx_failed), static_cast<unsigned long long>(c.tx_frames),
        static_cast<unsigned long long>(c.tx_would_block),
        static_cast<unsigned long long>(c.tx_failed));
  }

  // IMU and GPS: SerialLink -> parser -> sample ring (serial_sensors.hpp); the raw bytes go to
  // CAHSOR_IMU_RAW / CAHSOR_GPS_RAW as well. Allocations are counted from the end of the
  // reader's construction: the first open, every reopen and every lost device are "after start".
  template <typename Reader>
  void serial_sensor_thread(ThreadSlot* slot, const char* name) {
    Reader reader(cfg, *ch, clock);
    const std::uint64_t base = thread_allocations();
    while (running.load(std::memory_order_relaxed)) {
      reader.step(50);
      const MonoTime now = clock.now();
      slot->progress(now);
      slot->allocations.store(static_cast<std::int64_t>(thread_allocations() - base),
                              std::memory_order_relaxed);
      maybe_stall(name, now);
    }
  }

  void human_thread(ThreadSlot* slot) {
    std::unique_ptr<human::GamepadSource> pad;
    std::unique_ptr<human::TeleopLcmSource> teleop;
    if (cfg.human.source == HumanSource::kGamepad) {
      human::GamepadConfig g;
      g.path = cfg.human.gamepad_device;
      g.max_speed_mps = cfg.supervisor.limits.max_speed_fwd_mps;
      g.max_steer_rad = cfg.supervisor.limits.max_steer_rad;
      g.republish_period = cfg.human.gamepad_republish;
      pad = std::make_unique<human::GamepadSource>(g, clock);
    } else {
      human::TeleopConfig t;
      t.enabled = true;
      t.lcm_url = cfg.telemetry.lcm_url;
      t.channel = cfg.human.lcm_channel;
      t.max_speed_mps = cfg.human.lcm_max_speed_mps;
      t.max_steer_rad = cfg.supervisor.limits.max_steer_rad;
      t.key = *auth.key;
      t.epoch = auth.epoch;
      teleop = std::make_unique<human::TeleopLcmSource>(t, clock);
      if (!teleop->good()) log_error("LCM teleop source: %s", teleop->error().c_str());
    }
    const std::uint64_t base = thread_allocations();
    while (running.load(std::memory_order_relaxed)) {
      const std::optional<human::HumanCommand> c = pad ? pad->poll(50) : teleop->poll(50);
      if (c) {
        ch->human.write(*c);
        ch->human_ring.try_push(*c);
      }
      const MonoTime now = clock.now();
      slot->progress(now);
      slot->allocations.store(static_cast<std::int64_t>(thread_allocations() - base),
                              std::memory_order_relaxed);
      maybe_stall("human", now);
    }
  }

  std::unique_ptr<bridge::camera::FrameSource> open_camera() {
    bridge::camera::CameraConfig cc;
    if (cfg.camera.source == "video") {
      cc.kind = cfg.camera.device.starts_with("/dev/") ? bridge::camera::CameraSourceKind::kV4l2
                                                       : bridge::camera::CameraSourceKind::kFile;
      cc.uri = cfg.camera.device;
      return std::make_unique<bridge::camera::VideoCaptureSource>(cc, clock);
    }
    cc.kind = bridge::camera::CameraSourceKind::kLcm;
    cc.uri = cfg.telemetry.lcm_url;
    cc.channel = cfg.camera.channel;
    return std::make_unique<bridge::camera::LcmImageSource>(cc, clock);
  }

  // Camera: the newest frame, converted to BGR at the calibration's size, into the frame cell;
  // with camera.record_hz, that image also goes out as JPEG on the camera channel for the
  // recording (a V4L2 or file camera is otherwise seen by nobody else).
  // Not a hot thread: the JPEG codecs allocate per frame (reported, not asserted).
  void camera_thread(ThreadSlot* slot) {
    const std::unique_ptr<bridge::camera::FrameSource> src = open_camera();
    std::unique_ptr<bridge::camera::LcmImagePublisher> recorder;
    if (cfg.camera.record_hz > 0)
      recorder = std::make_unique<bridge::camera::LcmImagePublisher>(cfg.telemetry.lcm_url,
                                                                     cfg.camera.channel);
    const auto record_period = std::chrono::duration_cast<Duration>(
        std::chrono::duration<double>(cfg.camera.record_hz > 0 ? 1.0 / cfg.camera.record_hz : 0));
    MonoTime next_record{};
    bridge::camera::CameraFrame frame;
    cv::Mat color(vision->extractor.image_size(), CV_8UC3), recorded;
    const std::uint64_t base = thread_allocations();
    while (running.load(std::memory_order_relaxed)) {
      const bridge::camera::GrabStatus got = src->grab(frame, 100);
      if (got == bridge::camera::GrabStatus::kLost ||
          got == bridge::camera::GrabStatus::kEndOfStream)
        sleep_until(clock.now() + 100ms);  // these return at once: no spinning on a lost camera
      if (got == bridge::camera::GrabStatus::kFrame && !frame.image.empty()) {
        CameraImage& img = vision->frames.back();
        const cv::Mat* in = &frame.image;
        if (in->type() == CV_8UC1) {
          cv::cvtColor(*in, color, cv::COLOR_GRAY2BGR);
          in = &color;
        }
        if (in->size() == img.bgr.size())
          in->copyTo(img.bgr);
        else
          cv::resize(*in, img.bgr, img.bgr.size(), 0, 0, cv::INTER_AREA);
        img.stamp = frame.stamp;
        img.sender_t_ns = frame.sender_t_ns;
        img.seq = frame.seq;
        const bool record = recorder && frame.stamp >= next_record;
        if (record) img.bgr.copyTo(recorded);  // encoded after perception has the frame
        vision->frames.publish();
        ch->camera_t_ns.store(to_ns(frame.stamp), std::memory_order_release);
        if (record) {
          recorder->publish(recorded, frame.stamp);
          next_record = frame.stamp + record_period;
        }
      }
      const MonoTime now = clock.now();
      slot->progress(now);
      slot->allocations.store(static_cast<std::int64_t>(thread_allocations() - base),
                              std::memory_order_relaxed);
      maybe_stall("camera", now);
    }
  }

  // Perception: the newest camera frame -> every ground patch (PatchExtractor) -> the patch cell
  // for the learned filter, and a summary to telemetry. One loop count per patch set, so its rate
  // is the patch-set rate; overruns are frames replaced before perception could take them.
  void perception_thread(ThreadSlot* slot) {
    PatchExtractor& ex = vision->extractor;
    std::uint64_t seq = 0;
    const std::uint64_t base = thread_allocations();
    while (running.load(std::memory_order_relaxed)) {
      if (!vision->frames.take()) {
        sleep_until(clock.now() + 5ms);
        continue;
      }
      const CameraImage& img = vision->frames.front();
      PatchSet& out = vision->patches.back();
      const MonoTime t0 = clock.now();
      ex.extract(img.bgr, out);
      out.seq = ++seq;
      out.frame_seq = img.seq;
      out.frame_stamp = img.stamp;
      out.sender_t_ns = img.sender_t_ns;
      vision->patches.publish();
      const MonoTime t1 = clock.now();

      PerceptionRecord r;
      r.t = t1;
      r.seq = out.seq;
      r.frame_seq = out.frame_seq;
      r.frame_stamp = out.frame_stamp;
      r.sender_t_ns = out.sender_t_ns;
      r.frames_skipped = vision->frames.overwritten();
      r.extract_us = static_cast<std::int32_t>(
          std::chrono::duration_cast<std::chrono::microseconds>(t1 - t0).count());
      r.rows = static_cast<std::int16_t>(out.rows);
      r.cols = static_cast<std::int16_t>(out.cols);
      float vis = 0.0f;
      for (float v : out.grid_visible)
        vis += v;
      r.grid_visible_mean = vis / static_cast<float>(out.grid_visible.size());
      r.vehicle_visible = out.vehicle_visible;
      constexpr int kPlane = kPatchSide * kPatchSide;
      for (int c = 0; c < 3; ++c) {
        float sum = 0.0f;
        for (int i = 0; i < kPlane; ++i)
          sum += out.vehicle[static_cast<std::size_t>(c * kPlane + i)];
        r.vehicle_mean_rgb[c] = sum / kPlane;
      }
      ch->perception_ring.try_push(r);

      slot->overruns.store(r.frames_skipped, std::memory_order_relaxed);
      slot->progress(t1);
      slot->allocations.store(static_cast<std::int64_t>(thread_allocations() - base),
                              std::memory_order_relaxed);
      maybe_stall("perception", t1);
    }
  }

  void control_thread(ThreadSlot* slot) {
    if (cfg.control.cpu >= 0) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<unsigned>(cfg.control.cpu), &set);
      const int rc = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
      if (rc != 0)
        log_warn("control: CPU %d affinity refused: %s", cfg.control.cpu, std::strerror(rc));
    }
    if (cfg.control.realtime_priority > 0) {
      sched_param sp{};
      sp.sched_priority = cfg.control.realtime_priority;
      const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      if (rc == 0) {
        slot->realtime.store(true);
        log_info("control: SCHED_FIFO priority %d", sp.sched_priority);
      } else {
        log_warn(
            "control: SCHED_FIFO priority %d not permitted (%s); running SCHED_OTHER, "
            "deadlines are best effort",
            sp.sched_priority, std::strerror(rc));
      }
    } else {
      log_info("control: SCHED_OTHER (control.realtime_priority = 0)");
    }
    const Duration period = std::chrono::duration_cast<Duration>(
        std::chrono::duration<double>(1.0 / cfg.control.rate_hz));
    PeriodicSchedule sched(clock.now() + period, period);
    const std::uint64_t base = thread_allocations();
    bool hung = false;
    while (running.load(std::memory_order_relaxed)) {
      sleep_until(sched.next());
      const MonoTime wake = clock.now();
      slot->late(to_ns(wake) - to_ns(sched.next()));
      core->tick(wake, clock);
      const MonoTime done = clock.now();
      slot->progress(done);
      sched.advance(done);
      slot->overruns.store(sched.overruns(), std::memory_order_relaxed);
      slot->allocations.store(static_cast<std::int64_t>(thread_allocations() - base),
                              std::memory_order_relaxed);
      if (maybe_stall("control", done)) hung = true;
    }
    // The last frame: zero, wheel held (after the controlled stop main waited for).
    if (hung)
      log_error("control: hung; no final frame");
    else if (core->send_final_zero(clock.now()))
      log_info("control: final zero 0x111 sent");
    else if (core->supervisor().can_enabled())
      log_error("control: final zero 0x111 not sent (%llu refused, %llu failed)",
                static_cast<unsigned long long>(core->counters().tx_refused),
                static_cast<unsigned long long>(core->counters().send_failed));
    control_stopped.store(true, std::memory_order_release);
  }

  // Type=notify readiness means healthy: READY=1 once the supervisor has been READY (vehicle
  // feedback and the required sensors fresh) with every critical thread progressing. Until then,
  // while the threads progress, the start timeout is extended, so a vehicle that powers on late
  // is waited for but a daemon that hangs at start is still killed. True when READY=1 went out.
  bool announce_start(Duration check_period) {
    const auto st = static_cast<State>(ch->state.load(std::memory_order_relaxed));
    if (st == State::kBoot || st == State::kWaitingForSensors) {
      char msg[48];
      const auto us = std::chrono::duration_cast<std::chrono::microseconds>(4 * check_period);
      std::snprintf(msg, sizeof msg, "EXTEND_TIMEOUT_USEC=%lld",
                    static_cast<long long>(us.count()));
      sd.send(msg);
      return false;
    }
    log_info("healthy (%s): READY=1", to_string(st));
    return sd.ready();
  }

  void supervisor_thread(ThreadSlot* slot) {
    ProgressGate gate(ch->health);
    const Duration wd = sd.watchdog_interval();
    // Check progress at a quarter of the interval, so a ping goes out well within half of it.
    const Duration check_period = wd > Duration::zero() ? wd / 4 : Duration{250ms};
    MonoTime next_check = clock.now() + check_period;
    std::int8_t last_state = -1;
    std::uint32_t last_stalled = 0;
    bool ready_sent = false;
    while (running.load(std::memory_order_relaxed)) {
      sleep_until(clock.now() + 20ms);
      const MonoTime now = clock.now();
      const std::uint32_t stalled = ch->health.stalled(now, cfg.watchdog.stall_timeout, start);
      ch->stalled.store(stalled, std::memory_order_release);
      if (stalled != last_stalled) {
        for (std::size_t i = 0; i < ch->health.size(); ++i) {
          if ((stalled & ~last_stalled) & (1U << i)) {
            log_error("thread '%s' stalled: no progress for > %lld ms", ch->health[i].name.data(),
                      static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                                 cfg.watchdog.stall_timeout)
                                                 .count()));
          }
        }
        last_stalled = stalled;
      }
      if (now >= next_check) {
        next_check += check_period;
        if (next_check < now) next_check = now + check_period;
        const bool ok = gate.check() && stalled == 0;
        watchdog_ok.store(ok, std::memory_order_relaxed);
        if (ok && wd > Duration::zero()) {
          if (sd.watchdog()) watchdog_pings.fetch_add(1, std::memory_order_relaxed);
        }
        if (!ready_sent && ok) ready_sent = announce_start(check_period);
      }
      const std::int8_t st = ch->state.load(std::memory_order_relaxed);
      if (st != last_state) {
        last_state = st;
        char text[96];
        std::snprintf(text, sizeof text, "%s, control %.0f Hz, CAN %s",
                      to_string(static_cast<State>(st)), cfg.control.rate_hz, cfg.can_uri.c_str());
        sd.status(text);
      }
      slot->progress(now);
    }
  }

  void telemetry_thread(ThreadSlot* slot, Telemetry* tel) {
    while (running.load(std::memory_order_relaxed)) {
      sleep_until(clock.now() + 10ms);
      const MonoTime now = clock.now();
      tel->step(now, watchdog_ok.load(), watchdog_pings.load());
      slot->progress(now);
    }
    // Last records, once the control thread has made its last tick (every 0x111 it wrote is in
    // the log).
    while (!control_stopped.load(std::memory_order_acquire))
      sleep_until(clock.now() + 1ms);
    tel->step(clock.now(), false, watchdog_pings.load());
  }

  int run() {
    const sigset_t sigs = stop_signals();  // blocked since construction; main waits for them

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
    if (!tel.good()) log_error("telemetry: %s; continuing without telemetry", tel.error().c_str());

    start = clock.now();
    HealthRegistry& reg = ch->health;
    ThreadSlot* s_control = reg.add("control", true);
    ThreadSlot* s_can = reg.add("can_rx", true);
    ThreadSlot* s_imu = cfg.imu.enabled ? reg.add("imu", true) : nullptr;
    ThreadSlot* s_gps = cfg.gps.enabled ? reg.add("gps", true) : nullptr;
    ThreadSlot* s_human = cfg.human.source != HumanSource::kRc ? reg.add("human", true) : nullptr;
    ThreadSlot* s_camera = cfg.camera.enabled ? reg.add("camera", false) : nullptr;
    // Registered either way so health says whether it runs (it needs the camera).
    ThreadSlot* s_perception = reg.add("perception", false, cfg.camera.enabled);
    ThreadSlot* s_sup = reg.add("supervisor", false);
    ThreadSlot* s_tel = reg.add("telemetry", false);

    constexpr std::size_t kHotStack = 256 * 1024, kBigStack = 2 * 1024 * 1024;
    spawn("cahsor-can-rx", kHotStack, [this, s_can] { can_rx_thread(s_can); });
    if (s_imu) {
      spawn("cahsor-imu", kHotStack,
            [this, s_imu] { serial_sensor_thread<ImuReader>(s_imu, "imu"); });
    }
    if (s_gps) {
      spawn("cahsor-gps", kHotStack,
            [this, s_gps] { serial_sensor_thread<GpsReader>(s_gps, "gps"); });
    }
    if (s_human) spawn("cahsor-human", kBigStack, [this, s_human] { human_thread(s_human); });
    if (s_camera) spawn("cahsor-camera", kBigStack, [this, s_camera] { camera_thread(s_camera); });
    if (cfg.camera.enabled) {
      spawn("cahsor-percept", kBigStack, [this, s_perception] { perception_thread(s_perception); });
    } else {
      log_info("perception: not started (camera.enabled = false)");
    }
    spawn("cahsor-control", kHotStack, [this, s_control] { control_thread(s_control); });
    spawn("cahsor-super", kHotStack, [this, s_sup] { supervisor_thread(s_sup); });
    spawn("cahsor-telem", kBigStack, [this, s_tel, &tel] { telemetry_thread(s_tel, &tel); });

    log_info(
        "running: config %s, CAN %s, human %s, imu %s, gps %s, watchdog %lld ms", cfg.file.c_str(),
        cfg.can_uri.c_str(),
        cfg.human.source == HumanSource::kRc        ? "rc"
        : cfg.human.source == HumanSource::kGamepad ? "gamepad"
                                                    : "lcm",
        cfg.imu.enabled ? cfg.imu.device.c_str() : "off",
        cfg.gps.enabled ? cfg.gps.device.c_str() : "off",
        static_cast<long long>(
            std::chrono::duration_cast<std::chrono::milliseconds>(sd.watchdog_interval()).count()));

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
      sleep_until(clock.now() + 10ms);
    if (ch->safe_to_exit.load())
      log_info("shutdown: controlled stop complete (state %s)",
               to_string(static_cast<State>(ch->state.load())));
    else
      log_error("shutdown: no measured standstill within %lld ms (state %s); stopping anyway",
                static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                           cfg.control.shutdown_timeout)
                                           .count()),
                to_string(static_cast<State>(ch->state.load())));
    running.store(false);
    for (pthread_t t : threads)
      pthread_join(t, nullptr);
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
    return 0;
  }
};

Daemon::Daemon(DaemonConfig cfg) : impl_(std::make_unique<Impl>(std::move(cfg))) {}
Daemon::~Daemon() = default;
int Daemon::run() {
  return impl_->run();
}

}  // namespace cahsor::daemon
