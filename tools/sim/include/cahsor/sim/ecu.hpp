#pragma once
// The Hunter SE's own firmware as the host sees it over CAN (AgileX Hunter SE user manual, CAN
// protocol chapter; SE-MAN and the other tags as in bridge/can/hunter_codec.hpp):
//  - power-on standby: only 0x421 = 0x01 enters CAN command mode;
//  - 0x111 is obeyed in CAN mode, clamped to ±4.8 m/s and ±0.4 rad;
//  - 500 ms without 0x111: the vehicle stops, reports standby and exception with error bit
//    0x1000 (Hunter 2.0 "upper-layer comm", an inference), and the next 0x111 resumes (SE-MAN:
//    "normal 0x111 transmission clears the error by itself");
//  - the RC transmitter has the highest authority: SWB middle is RC mode (sticks drive, CAN is
//    ignored), RC signal loss stops the vehicle (error bit 0x0004);
//  - injected fault bits (motor driver comm, over-temperature, e-stop ...) stop the drive and are
//    reported in 0x211; 0x441 clears what is no longer active;
//  - feedback frames at the documented periods, encoded with the project's HunterCodec.
// Time is simulation time in seconds, so the same logic runs faster than real time and in HIL.

#include <cstdint>
#include <vector>

#include "cahsor/bridge/can/can_frame.hpp"
#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/sim/world.hpp"

namespace cahsor::sim {

namespace hunter = cahsor::bridge::hunter;

inline constexpr std::uint16_t kErrHostCommTimeout = 0x1000;

// What the RC transmitter shows (the scripted human moves it).
struct RcInput {
  bool connected = true;
  hunter::SwitchPos swa = hunter::SwitchPos::kDown;  // deadman engaged
  hunter::SwitchPos swb = hunter::SwitchPos::kUp;    // up: command (CAN) mode, middle: RC mode
  hunter::SwitchPos swc = hunter::SwitchPos::kDown;  // speed range 4.8 m/s
  hunter::SwitchPos swd = hunter::SwitchPos::kUp;
  double throttle = 0;  // -1..1 (left stick vertical)
  double steer = 0;     // -1..1, + = left (right stick horizontal is sent as − this)
};

struct EcuStatus {
  hunter::ControlMode mode = hunter::ControlMode::kStandby;
  std::uint8_t mode_raw = 0;
  std::uint8_t vehicle_state_raw = 0;
  std::uint16_t error_code = 0;
  double cmd_speed = 0, cmd_steer = 0;  // targets in force
  double battery_v = 26.8, battery_a = 0, soc = 100;
  bool timed_out = false;
};

class VehicleEcu {
 public:
  VehicleEcu(World& world, double rc_period_s = 0.02);

  // A frame from the host. Returns false when it was not for us / rejected.
  bool on_frame(const bridge::CanFrame& frame, double t);
  void set_rc(const RcInput& rc) { rc_ = rc; }
  const RcInput& rc() const { return rc_; }
  // Fault bits forced on by fault injection (SE bit meanings); 0 clears them.
  void set_injected_faults(std::uint16_t bits) { injected_ = bits; }
  // Apply mode logic at time t and set the world's motor targets. Call before world.step().
  void update(double t);
  // Append the feedback frames due at time t (periods of the manual's frame list) to out.
  void feedback(double t, std::vector<bridge::CanFrame>& out);
  const EcuStatus& status() const { return st_; }
  // Direct command path for runs without a CAN bus (data collection): behaves as an accepted
  // 0x111 in CAN mode, including the timeout bookkeeping.
  void command(double speed, double steer, double t);
  void enable_can_mode(double t);

 private:
  World& world_;
  RcInput rc_;
  EcuStatus st_;
  std::uint16_t injected_ = 0, latched_ = 0;
  bool can_enabled_ = false;  // 0x421 received since power-on
  double last_cmd_t_ = -1e9;
  double next_20_ = 0, next_100_ = 0, next_500_ = 0, next_rc_ = 0, rc_period_;
  std::uint8_t count_211_ = 0, count_241_ = 0;
  double last_t_ = 0;
};

}  // namespace cahsor::sim
