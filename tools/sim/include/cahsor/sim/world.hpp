#pragma once
// The physical world: a MuJoCo model of the Hunter SE (chassis, four suspended wheels, Ackermann
// front steering, rear drive) on the course's terrain (one heightfield per cell). The tyre
// friction, rolling resistance and contact compliance under each wheel come from the terrain's
// fields at the wheel (TerrainField), looked up as it moves. The MJCF is generated from the YAML
// parameters (mjcf_for). World::step() advances physics by one timestep with the vehicle's own
// low-level loops: speed ramp (acceleration limit), steering slew (rate limit), Ackermann split,
// electronic differential and wheel-speed servo with a torque limit.

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "cahsor/sim/config.hpp"
#include "cahsor/sim/terrain.hpp"

namespace cahsor::sim {

std::string mjcf_for(const VehicleParams& v, const Terrain& terrain, double dt,
                     std::array<double, 3> start);

struct Vec3 {
  double x = 0, y = 0, z = 0;
};

// Ground truth after a step. Body frame = chassis: x forward, y left, z up.
struct TruthState {
  double t = 0;
  Vec3 pos;  // chassis origin (wheelbase middle, wheel-centre height), world
  std::array<double, 4> quat{1, 0, 0, 0};  // w x y z, world <- body
  double roll = 0, pitch = 0, yaw = 0;
  Vec3 vel_body;  // chassis origin velocity in the body frame
  Vec3 vel_world;
  Vec3 rear_axle_vel_body;  // lateral component = sliding
  Vec3 gyro;                // body angular rate (true IMU gyro)
  Vec3 accel;               // specific force at the IMU site, body frame (true IMU accel)
  double speed = 0;         // what the drive reports: mean rear wheel rim speed
  double steer_inner = 0;   // actual inner-wheel angle, + left
  std::array<double, 2> rear_omega{0, 0};   // rad/s left, right
  std::array<double, 2> rear_torque{0, 0};  // N·m left, right
  double steer_torque = 0;
  std::array<double, 2> odometer{0, 0};  // m rolled, left, right rear
  int wheels_on_ground = 4;
  int wheel_contact_mask = 0xF;                  // bit i: wheel fl, fr, rl, rr touches the ground
  std::array<double, 4> susp{0, 0, 0, 0};        // suspension compression, m (fl fr rl rr)
  std::array<double, 4> wheel_load{0, 0, 0, 0};  // normal force on each tyre, N (fl fr rl rr)
  // Ground truth under each wheel (fl fr rl rr) and under the chassis origin; refreshed every
  // 2 cm of travel.
  std::array<SurfaceProps, 4> wheel_surface{};
  SurfaceProps centre_surface;
  bool chassis_contact = false;  // body touches the ground (rolled over / bottomed out)
};

class World {
 public:
  World(const SimConfig& cfg, const Terrain& terrain);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Targets for the vehicle's motor controllers (what an accepted 0x111 sets). Clamped to the
  // vehicle limits; reached through the acceleration and steering-rate limits.
  void set_targets(double speed, double steer_inner);
  // Holding brake: wheel servos hold zero speed regardless of the speed target.
  void set_brake(bool on) { brake_ = on; }
  void step();
  // Put the vehicle back on its wheels at (x, y) with heading yaw, at rest (a person resetting a
  // rolled-over vehicle). Odometers keep counting.
  void reset(double x, double y, double yaw);
  const TruthState& state() const { return truth_; }
  double time() const { return data_->time; }
  double dt() const { return model_->opt.timestep; }
  const VehicleParams& vehicle() const { return v_; }
  const Terrain& terrain() const { return terrain_; }
  const mjModel* model() const { return model_; }

 private:
  void update_truth();
  void refresh_surfaces(bool force);
  void place_roads();
  void apply_tyre_forces();

  VehicleParams v_;
  const Terrain& terrain_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  double v_target_ = 0, steer_target_ = 0, v_ref_ = 0, steer_ref_ = 0;
  bool brake_ = false;
  int chassis_body_ = -1, chassis_geom_ = -1, imu_site_ = -1, rear_site_ = -1;
  std::array<int, 4> wheel_geom_{};
  std::array<int, 4> q_susp_{};
  std::array<int, 4> wheel_body_{};
  std::array<int, 4> road_geom_{}, road_mocap_{}, wheel_pair_{};  // each wheel's road plate
  std::array<bool, 4> on_course_{true, true, true, true};
  std::array<SurfaceProps, 4> wheel_surface_{};
  std::array<std::array<double, 2>, 4> wheel_probe_{};  // where each was looked up
  SurfaceProps centre_surface_;
  std::array<double, 2> centre_probe_{};
  int q_steer_l_ = 0, q_steer_r_ = 0, v_steer_l_ = 0, v_steer_r_ = 0;
  int v_spin_rl_ = 0, v_spin_rr_ = 0;
  int act_rl_ = 0, act_rr_ = 0, act_sl_ = 0, act_sr_ = 0;
  int s_acc_ = 0, s_gyro_ = 0;
  TruthState truth_;
};

}  // namespace cahsor::sim
