#pragma once
// The values that cross from source threads to the control thread (through mailboxes), in
// daemon terms. Every one carries the CLOCK_MONOTONIC time it was received; MonoTime{} = never.
// All trivially copyable (mailbox payloads). Frame contents keep the bridge's typed enums.

#include <array>
#include <cstdint>

#include "cahsor/bridge/can/can_frame.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/human/human_command.hpp"

namespace cahsor::daemon {

// The human's command, as every source reports it (RC 0x241, gamepad, LCM teleop): one type from
// the driver to the supervisor. Its stamp is the reception of the input that produced it.
using HumanCommand = bridge::human::HumanCommand;
using HumanSource = bridge::human::HumanSource;

// What the B7 rolling count of a periodic frame (0x211, 0x241) did when it last went wrong.
// A frame whose count did not advance, or jumped further than the configured tolerance, does not
// refresh its source: a receiver repeating its last frame goes stale (RollingCount, bridge).
enum class CountFault : std::uint8_t { kNone = 0, kRepeated = 1, kJumped = 2 };
const char* to_string(CountFault f);
struct CountHealth {
  MonoTime last_bad_t{};  // reception of the last frame with a bad count; {} = none yet
  CountFault last_fault = CountFault::kNone;
  std::uint8_t last_count = 0;  // the count that frame carried
  std::uint64_t bad_frames = 0;
};

// Decoded Hunter SE feedback (the CAN rx module is the single writer).
struct VehicleFeedback {
  MonoTime t{};         // newest frame folded in
  MonoTime motion_t{};  // last 0x221
  MonoTime system_t{};  // last 0x211 whose rolling count advanced
  double linear_velocity_mps = 0.0;
  double steering_angle_rad = 0.0;
  // 0x211, decoded fail-closed: an undocumented state byte is kUnknown (a fault).
  bridge::hunter::VehicleState vehicle_state = bridge::hunter::VehicleState::kNormal;
  std::uint8_t vehicle_state_raw = 0;
  bridge::hunter::ControlMode control_mode = bridge::hunter::ControlMode::kStandby;
  std::uint8_t control_mode_raw = 0;
  std::uint16_t error_code = 0;
  double battery_voltage_v = 0.0;
  std::array<double, 3> motor_rpm{};
  std::array<double, 3> motor_current_a{};
  std::array<std::uint8_t, 3> driver_state{};  // 0x261..0x263 B5 (kDriver* bits)
  std::array<double, 3> driver_temp_c{};
  std::array<double, 3> motor_temp_c{};
  std::int64_t odometry_left_mm = 0;
  std::int64_t odometry_right_mm = 0;
  double bms_soc_pct = 0.0;
  bridge::hunter::BmsStatus bms{};  // last 0x362 (alarm / warning bits)
  CountHealth system_count;         // 0x211
  CountHealth rc_count;             // 0x241
  // A 0x111 / 0x421 / 0x441 received on the bus: somebody else commands the vehicle.
  MonoTime foreign_command_t{};
  std::uint32_t foreign_command_id = 0;
  std::uint64_t foreign_commands = 0;
  // CAN port health at the time of the newest frame.
  bridge::BusState bus_state = bridge::BusState::kErrorActive;
  std::uint64_t bus_off_count = 0;
};

// Last-reception times of the sensors the supervisor watches.
struct SensorTimes {
  MonoTime imu{};             // last sample with accelerometer and gyroscope
  MonoTime gps{};             // last fix with a valid GNSS position
  MonoTime camera{};          // last frame
  MonoTime camera_changed{};  // last frame whose image differed from the one before it
};

}  // namespace cahsor::daemon
