#include "cahsor/daemon/control_core.hpp"

#include "cahsor/bridge/can/hunter_codec.hpp"

namespace cahsor::daemon {

namespace hunter = bridge::hunter;

ControlCore::ControlCore(const SupervisorConfig& cfg, bridge::CanPort& port, Channels& ch)
    : sup_(cfg), port_(port), ch_(ch) {}

bridge::SendResult ControlCore::send(const bridge::CanFrame& f, MonoTime t) {
  const bridge::SendResult r = port_.send(f);
  switch (r.status) {
    case bridge::SendStatus::kOk:
      tx_down_ = false;
      ch_.can_tx.try_push(StampedFrame{t, f});
      break;
    case bridge::SendStatus::kWouldBlock:
      // Queue full: this frame is lost, the next period sends a fresh one (never a backlog).
      ++counters_.send_would_block;
      break;
    case bridge::SendStatus::kInterfaceDown:
    case bridge::SendStatus::kError:
      ++counters_.send_failed;
      tx_down_ = true;
      break;
  }
  return r;
}

MonoTime ControlCore::tick(MonoTime now, const Clock& clock) {
  SupervisorInputs in;
  in.now = now;
  ch_.human.read(in.human);
  ch_.vehicle.read(in.vehicle);
  auto t_of = [](const std::atomic<std::int64_t>& a) {
    const std::int64_t ns = a.load(std::memory_order_acquire);
    return ns == 0 ? MonoTime{} : from_ns(ns);
  };
  in.sensors.imu = t_of(ch_.imu_t_ns);
  in.sensors.gps = t_of(ch_.gps_t_ns);
  in.sensors.camera = t_of(ch_.camera_t_ns);
  in.bus_state = static_cast<std::uint8_t>(port_.bus_state());
  in.tx_down = tx_down_;
  in.stalled_threads = ch_.stalled.load(std::memory_order_acquire);
  in.shutdown = ch_.shutdown.load(std::memory_order_acquire);
  // A new version of a request mailbox is a new operator request (one per tick is enough).
  const std::uint64_t lcm_v = ch_.fault_clear_lcm.version();
  const std::uint64_t rc_v = ch_.fault_clear_rc.version();
  if (lcm_v != fault_clear_lcm_seen_) {
    in.fault_clear_request = FaultClearSource::kLcm;
  } else if (rc_v != fault_clear_rc_seen_) {
    in.fault_clear_request = FaultClearSource::kRc;
  }
  fault_clear_lcm_seen_ = lcm_v;
  fault_clear_rc_seen_ = rc_v;

  const State before = sup_.state();
  const TickResult r = sup_.tick(in);
  MonoTime written{};
  if (r.send_enable) {
    const auto e = hunter::HunterCodec::encode(hunter::ControlModeCommand{hunter::kControlModeCan});
    if (send(e.frame, now).ok()) ++counters_.enable_frames;
  }
  if (r.send_fault_clear) {
    const auto e = hunter::HunterCodec::encode(hunter::FaultClearCommand{r.fault_clear_code});
    if (send(e.frame, now).ok()) ++counters_.fault_clear_frames;
  }
  bool motion_sent = false;
  if (r.send_motion) {
    const auto e = hunter::HunterCodec::encode(
        hunter::MotionCommand{r.motion.speed_mps, r.motion.steering_rad});
    if (send(e.frame, now).ok()) {
      written = clock.now();
      motion_sent = true;
      ++counters_.motion_frames;
      if (counters_.first_motion_tick == 0) counters_.first_motion_tick = tick_ + 1;
    }
  }
  ++counters_.ticks;
  ++tick_;
  ch_.state.store(static_cast<std::int8_t>(r.state), std::memory_order_relaxed);
  ch_.ticks.store(tick_, std::memory_order_relaxed);

  rec_.t = now;
  rec_.tick = tick_;
  rec_.result = r;
  rec_.human = in.human;
  rec_.vehicle = in.vehicle;
  rec_.state_since = sup_.state_since();
  rec_.transitions = sup_.transitions();
  rec_.previous_state = before;
  rec_.can_enabled = sup_.can_enabled();
  rec_.motion_sent = motion_sent;
  if (!ch_.ticks_ring.try_push(rec_)) ++counters_.records_dropped;
  return written;
}

}  // namespace cahsor::daemon
