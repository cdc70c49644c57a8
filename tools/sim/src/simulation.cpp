#include "cahsor/sim/simulation.hpp"

#include <cmath>

#include "cahsor/sim/worlds.hpp"

namespace cahsor::sim {

SimConfig load_config(const std::string& vehicle_yaml, const std::string& course_yaml,
                      const std::string& sensors_yaml, std::uint64_t seed,
                      const std::string& terrain_yaml) {
  SimConfig c;
  c.vehicle = load_vehicle(vehicle_yaml);
  c.course = load_course(course_yaml, terrain_yaml);
  c.sensors = load_sensors(sensors_yaml);
  c.seed = seed;
  return c;
}

SimConfig load_default_config(std::uint64_t seed, const std::string& course_yaml) {
  const std::string d = default_config_dir();
  return load_config(d + "/vehicle_hunter_se.yaml",
                     course_yaml.empty() ? d + "/course_loop.yaml" : course_yaml,
                     d + "/sensors.yaml", seed);
}

SimConfig load_world_config(const std::string& set, std::uint64_t seed,
                            const std::string& worlds_yaml) {
  const WorldSets w = load_worlds(worlds_yaml.empty() ? default_worlds_path() : worlds_yaml);
  SimConfig c = load_default_config(seed, w.base_course);
  c.course = world_course(w, set, seed, c.course);
  return c;
}

Simulation::Simulation(const SimConfig& cfg) : cfg_(cfg) {
  terrain_ = std::make_unique<Terrain>(cfg_.course, cfg_.seed);
  world_ = std::make_unique<World>(cfg_, *terrain_);
  ecu_ = std::make_unique<VehicleEcu>(*world_);
  tick_s_ = 1.0 / cfg_.sensors.imu.rate_hz;
  steps_per_tick_ = std::max(1, static_cast<int>(std::lround(tick_s_ / world_->dt())));
  tick_s_ = steps_per_tick_ * world_->dt();
}

void Simulation::tick() {
  ecu_->update(world_->time());
  for (int i = 0; i < steps_per_tick_; ++i)
    world_->step();
  metrics_ = tracker_.update(world_->state());
}

bool Simulation::recover_if_rolled(double after_s, double x, double y, double yaw) {
  const TruthState& s = world_->state();
  const bool rolled = std::abs(s.roll) > 1.0 || std::abs(s.pitch) > 1.0;
  if (!rolled) {
    rolled_since_ = -1;
    return false;
  }
  if (rolled_since_ < 0) rolled_since_ = s.t;
  if (s.t - rolled_since_ < after_s) return false;
  put_back(x, y, yaw);
  return true;
}

void Simulation::put_back(double x, double y, double yaw) {
  world_->reset(x, y, yaw);
  tracker_.reset();
  rolled_since_ = -1;
  ++resets_;
}

}  // namespace cahsor::sim
