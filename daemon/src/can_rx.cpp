#include "cahsor/daemon/can_rx.hpp"

#include <type_traits>
#include <variant>

#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

namespace hunter = bridge::hunter;

CanRx::CanRx(const CanRxConfig& cfg, bridge::CanPort& port, Channels& ch)
    : cfg_(cfg),
      port_(port),
      ch_(ch),
      rc_(cfg.rc),
      system_count_(cfg.count_max_step),
      rc_count_(cfg.count_max_step) {}

void CanRx::count_fault(CountHealth& h, hunter::CountStep s, std::uint8_t count, MonoTime t) {
  h.last_bad_t = t;
  h.last_fault = s == hunter::CountStep::kRepeated ? CountFault::kRepeated : CountFault::kJumped;
  h.last_count = count;
  ++h.bad_frames;
}

bool CanRx::on_system(const hunter::SystemState& m, MonoTime t) {
  const hunter::CountStep s = system_count_.next(m.count);
  if (!hunter::RollingCount::good(s)) {
    count_fault(fb_.system_count, s, m.count, t);
    return true;
  }
  fb_.system_t = t;
  fb_.vehicle_state = m.vehicle_state;
  fb_.vehicle_state_raw = m.vehicle_state_raw;
  fb_.control_mode = m.control_mode;
  fb_.control_mode_raw = m.control_mode_raw;
  fb_.error_code = m.error_code;
  fb_.battery_voltage_v = m.battery_voltage_v;
  return true;
}

bool CanRx::on_rc(const hunter::RcState& m, MonoTime t) {
  const hunter::CountStep s = rc_count_.next(m.count);
  if (!hunter::RollingCount::good(s)) {
    count_fault(fb_.rc_count, s, m.count, t);
    return true;
  }
  fault_clear_gesture(m, t);
  if (cfg_.rc_is_human) {
    const HumanCommand h = rc_.on_rc_state(m, t);
    ch_.human.write(h);
    ch_.human_ring.try_push(h);
  }
  return false;
}

// The operator's fault-clear gesture: the configured switch moved into the configured position.
void CanRx::fault_clear_gesture(const hunter::RcState& m, MonoTime t) {
  if (cfg_.fault_clear_switch == bridge::human::RcSwitch::kNone) return;
  const hunter::SwitchPos p = bridge::human::switch_of(m, cfg_.fault_clear_switch);
  if (gesture_seen_ && p == cfg_.fault_clear_position && gesture_prev_ != p) {
    ch_.fault_clear_rc.write(FaultClearRequest{t, ++gesture_count_});
  }
  gesture_prev_ = p;
  gesture_seen_ = true;
}

// Our own frames never come back (SocketCAN does not loop a socket's frames back to it; the UDP
// peer does not echo): a command frame on the bus is somebody else's.
bool CanRx::on_foreign(std::uint32_t id, MonoTime t) {
  fb_.foreign_command_t = t;
  fb_.foreign_command_id = id;
  ++fb_.foreign_commands;
  return true;
}

bool CanRx::fold(const hunter::HunterMessage& msg, std::uint32_t id, MonoTime t) {
  return std::visit(
      [&](const auto& m) -> bool {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, hunter::SystemState>) {
          return on_system(m, t);
        } else if constexpr (std::is_same_v<T, hunter::MotionState>) {
          fb_.motion_t = t;
          fb_.linear_velocity_mps = m.speed_mps;
          fb_.steering_angle_rad = m.steer_rad;
        } else if constexpr (std::is_same_v<T, hunter::ActuatorHs>) {
          const std::size_t i = static_cast<std::size_t>(m.motor - 1) % 3;
          fb_.motor_rpm[i] = m.speed_rpm;
          fb_.motor_current_a[i] = m.current_a;
        } else if constexpr (std::is_same_v<T, hunter::ActuatorLs>) {
          const std::size_t i = static_cast<std::size_t>(m.motor - 1) % 3;
          fb_.driver_state[i] = m.driver_state;
          fb_.driver_temp_c[i] = m.driver_temp_c;
          fb_.motor_temp_c[i] = m.motor_temp_c;
        } else if constexpr (std::is_same_v<T, hunter::Odometry>) {
          fb_.odometry_left_mm = static_cast<std::int64_t>(m.left_m * 1000.0);
          fb_.odometry_right_mm = static_cast<std::int64_t>(m.right_m * 1000.0);
        } else if constexpr (std::is_same_v<T, hunter::BmsBasic>) {
          fb_.bms_soc_pct = m.soc_pct;
        } else if constexpr (std::is_same_v<T, hunter::BmsStatus>) {
          fb_.bms = m;
        } else if constexpr (std::is_same_v<T, hunter::RcState>) {
          return on_rc(m, t);
        } else if constexpr (std::is_same_v<T, hunter::MotionCommand> ||
                             std::is_same_v<T, hunter::ControlModeCommand> ||
                             std::is_same_v<T, hunter::FaultClearCommand>) {
          return on_foreign(id, t);
        } else {
          return false;
        }
        return true;
      },
      msg);
}

void CanRx::step(Duration timeout) {
  if (const auto rx = port_.receive(timeout)) {
    ch_.can_rx.try_push(StampedFrame{rx->rx_time, rx->frame});
    const auto d = hunter::HunterCodec::decode_frame(rx->frame);
    if (d.ok() && fold(*d.message, d.id, rx->rx_time)) {
      fb_.t = rx->rx_time;
      fb_.bus_state = port_.bus_state();
      fb_.bus_off_count = port_.counters().bus_off;
      ch_.vehicle.write(fb_);
    }
  }
  while (const auto ev = port_.next_bus_event()) {
    fb_.bus_state = bridge::bus_state_after(ev->event);
    ch_.vehicle.write(fb_);
  }
  ch_.can_port.write(port_.counters());
}

void log_can_counters(const bridge::CanPort& port) {
  const bridge::CanPortCounters c = port.counters();
  log_info(
      "CAN %s: rx %llu frames (%llu error frames), dropped before us %llu, malformed %llu, "
      "sequence gaps %llu, rx errors %llu; tx %llu, would block %llu, failed %llu",
      port.uri().c_str(), static_cast<unsigned long long>(c.rx_frames),
      static_cast<unsigned long long>(c.rx_error_frames),
      static_cast<unsigned long long>(c.dropped), static_cast<unsigned long long>(c.malformed),
      static_cast<unsigned long long>(c.sequence_gaps),
      static_cast<unsigned long long>(c.rx_failed), static_cast<unsigned long long>(c.tx_frames),
      static_cast<unsigned long long>(c.tx_would_block),
      static_cast<unsigned long long>(c.tx_failed));
}

}  // namespace cahsor::daemon
