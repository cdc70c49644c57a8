#pragma once
// One simulated world advanced in ticks of one IMU period (5 ms at 200 Hz): the vehicle firmware
// (VehicleEcu) applies its mode logic, then physics runs at its own timestep, then the metrics
// are updated from the new truth. I/O (CAN, ptys, LCM) is done by the caller between ticks.

#include <memory>
#include <string>

#include "cahsor/sim/config.hpp"
#include "cahsor/sim/ecu.hpp"
#include "cahsor/sim/metrics.hpp"
#include "cahsor/sim/terrain.hpp"
#include "cahsor/sim/world.hpp"

namespace cahsor::sim {

// Loads vehicle_hunter_se.yaml, the course file, sensors.yaml and terrain.yaml (paths may be
// overridden; an empty terrain_yaml is the shipped one).
SimConfig load_config(const std::string& vehicle_yaml, const std::string& course_yaml,
                      const std::string& sensors_yaml, std::uint64_t seed,
                      const std::string& terrain_yaml = "");
SimConfig load_default_config(std::uint64_t seed, const std::string& course_yaml = "");
// World `seed` of world set `set` (worlds.yaml; empty: the shipped one) with the shipped vehicle,
// sensors and terrain. Throws ConfigError when the seed is not in the set.
SimConfig load_world_config(const std::string& set, std::uint64_t seed,
                            const std::string& worlds_yaml = "");

class Simulation {
 public:
  explicit Simulation(const SimConfig& cfg);
  void tick();
  double t() const { return world_->time(); }
  double tick_s() const { return tick_s_; }
  // Put a rolled-over vehicle back on its wheels after `after_s` upside down / on its side, as a
  // person would. Returns true on the tick it happened.
  bool recover_if_rolled(double after_s, double x, double y, double yaw);
  // Put the vehicle down at (x, y) with heading yaw, at rest (counted as a reset).
  void put_back(double x, double y, double yaw);
  const SimConfig& config() const { return cfg_; }
  Terrain& terrain() { return *terrain_; }
  World& world() { return *world_; }
  VehicleEcu& ecu() { return *ecu_; }
  const Metrics& metrics() const { return metrics_; }
  int resets() const { return resets_; }

 private:
  SimConfig cfg_;
  std::unique_ptr<Terrain> terrain_;
  std::unique_ptr<World> world_;
  std::unique_ptr<VehicleEcu> ecu_;
  MetricsTracker tracker_;
  Metrics metrics_;
  double tick_s_ = 0.005;
  int steps_per_tick_ = 5;
  double rolled_since_ = -1;
  int resets_ = 0;
};

}  // namespace cahsor::sim
