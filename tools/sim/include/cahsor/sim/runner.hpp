#pragma once
// One run of hunter-sim from start to end: builds the world, the driver, the protocol endpoints
// (CAN over UDP, WitMotion and u-blox ptys, camera on LCM) and the recorder, then steps the
// simulation tick by tick, in real time or as fast as it goes. hunter-sim (main.cpp) and
// hunter-sim-bench both call run().

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace cahsor::sim {

struct RunOptions {
  std::string mode = "course";   // course | collect | hil
  std::string driver = "human";  // human | collect | replay:CSV | maneuver:SPEC | none
  double duration = 60;
  std::string csv, log, can_uri, imu_link, gps_link, lcm_url;
  std::string course, vehicle, sensors, scenario;  // empty: the shipped config/sim files
  std::string terrain;                             // terrain physics (empty: terrain.yaml)
  // A world of config/sim/worlds.yaml (train, val, heldout_location) with `seed`, instead of a
  // course file's fixed layout; `worlds` overrides the file. Mode collect always records a
  // world of a set: `train` when none is given.
  std::string world, worlds;
  std::optional<std::array<double, 3>> start;  // x, y, yaw instead of the course's start
  int csv_every = 4;                           // CSV row every N ticks (1: 200 Hz)
  std::vector<std::string> faults;             // KIND:TARGET:START:END[:VALUE]
  std::uint64_t seed = 1;
  bool realtime = false;
  bool rc_direct =
      false;  // HIL: the human drives in RC mode (SWB middle) instead of via the daemon
  double recover_s = 2.0;  // put a rolled-over vehicle back after this long (0: never)
  int laps = 1;
  // HIL: the operator hands the vehicle to the daemon's planner from this simulated time on by
  // holding the autonomy switch SWD down (-1: never; the daemon's autonomy.rc_switch). After a
  // deadman re-press (the vehicle stopped) it is flipped up and down again: engaging needs an
  // edge of the switch while engaged. The driver should keep the sticks centred (a stick beyond
  // the deadband is a human takeover), e.g. maneuver:DUR:0:0.
  double rc_autonomy_s = -1;
  // HIL: seconds the world stays up after the run (sticks centred, nothing recorded) so that the
  // daemon is stopped while its vehicle still answers; a signal ends it sooner. 0: exit at once.
  double linger_s = 0;
};

struct RunResult {
  std::string world_set;  // "" for a course file
  std::uint64_t seed = 0;
  double sim_s = 0, wall_s = 0;
  double real_time_factor() const { return wall_s > 0 ? sim_s / wall_s : 0; }
  int resets = 0;
  std::uint64_t log_events = 0, log_bytes = 0;
  std::int64_t can_rx = 0, can_tx = 0, imu_packets = 0, gps_messages = 0, camera_frames = 0;
  std::uint64_t serial_bytes_dropped = 0;  // pty writes nobody drained (reader absent or slow)
};

// The configuration a run uses: the course file, or the world (set, seed). Throws ConfigError.
struct SimConfig;
SimConfig run_config(const RunOptions& o);

// Throws ConfigError / std::runtime_error naming what was wrong. `stop` ends the run early.
RunResult run(const RunOptions& o, const std::atomic<bool>* stop = nullptr);

}  // namespace cahsor::sim
