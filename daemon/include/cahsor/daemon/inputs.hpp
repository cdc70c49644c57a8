#pragma once
// The values that cross from source threads to the control thread (through mailboxes), in
// daemon terms. Every one carries the CLOCK_MONOTONIC time it was received; MonoTime{} = never.
// All trivially copyable (mailbox payloads).

#include <cstdint>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::daemon {

enum class HumanSource : std::int8_t { kNone = 0, kRc = 1, kGamepad = 2, kLcm = 3 };

// The human's command as the configured source reported it.
struct HumanInput {
  MonoTime t{};
  std::uint64_t seq = 0;
  HumanSource source = HumanSource::kNone;
  double speed_mps = 0.0;     // + forward
  double steering_rad = 0.0;  // inner front wheel, + left
  bool engage = false;        // deadman / engage; re-engage needs a rising edge
};

// Decoded Hunter SE feedback (the CAN rx thread is the single writer).
struct VehicleFeedback {
  MonoTime t{};         // newest frame folded in
  MonoTime motion_t{};  // last 0x221
  MonoTime system_t{};  // last 0x211
  double linear_velocity_mps = 0.0;
  double steering_angle_rad = 0.0;
  std::uint8_t vehicle_state = 0;  // 0 normal, 1 e-stop, 2 exception
  std::uint8_t control_mode = 0;   // 0 standby, 1 CAN, else RC
  std::uint16_t error_code = 0;
  double battery_voltage_v = 0.0;
  double motor_rpm[3] = {};
  double motor_current_a[3] = {};
  std::uint8_t driver_state[3] = {};
  double driver_temp_c[3] = {};
  double motor_temp_c[3] = {};
  std::int64_t odometry_left_mm = 0;
  std::int64_t odometry_right_mm = 0;
  double bms_soc_pct = 0.0;
  // CAN port health at the time of the newest frame (BusState numbering of the bridge).
  std::uint8_t bus_state = 0;  // 0 active, 1 warning, 2 passive, 3 bus-off
  std::uint64_t bus_off_count = 0;
};

// Last-reception times of the sensors the supervisor watches.
struct SensorTimes {
  MonoTime imu{};
  MonoTime gps{};
  MonoTime camera{};
};

}  // namespace cahsor::daemon
