#pragma once
// Scripted drivers. Each returns the (speed, inner-wheel steer) it wants at time t from what a
// person standing next to the course sees (the true pose). Where that command goes (straight into
// the vehicle, through the RC channel 0x241, or through a daemon) is up to the caller.

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cahsor/sim/terrain.hpp"
#include "cahsor/sim/world.hpp"

namespace cahsor::sim {

struct DriveCommand {
  double speed = 0;  // m/s
  double steer = 0;  // rad, inner wheel, + left
};

class Driver {
 public:
  virtual ~Driver() = default;
  virtual DriveCommand command(const TruthState& s, double t) = 0;
  virtual bool done(double /*t*/) const { return false; }
  virtual std::string name() const = 0;
};

// Fixed segments: for tests and quick experiments. "2.0:4.8:0,1.5:4.8:0.4" = hold 4.8 m/s
// straight for 2 s, then full left lock for 1.5 s.
struct Segment {
  double duration, speed, steer;
};
class ManeuverDriver : public Driver {
 public:
  explicit ManeuverDriver(std::vector<Segment> segs) : segs_(std::move(segs)) {}
  static std::vector<Segment> parse(const std::string& spec);  // throws std::invalid_argument
  DriveCommand command(const TruthState& s, double t) override;
  bool done(double t) const override;
  std::string name() const override { return "maneuver"; }

 private:
  std::vector<Segment> segs_;
};

// Straight along the heading it starts with, at one speed, holding the line by pure pursuit
// (what a test of the ride at constant speed needs: an open-loop zero steer drifts on rough
// ground). "line:3.0".
class LineDriver : public Driver {
 public:
  LineDriver(double speed, const VehicleParams& v) : speed_(speed), v_(v) {}
  DriveCommand command(const TruthState& s, double t) override;
  std::string name() const override { return "line"; }

 private:
  double speed_;
  VehicleParams v_;
  bool started_ = false;
  double x0_ = 0, y0_ = 0, yaw0_ = 0;
};

// Pure pursuit towards a point; shared by the waypoint drivers.
double pursuit_steer(const TruthState& s, double tx, double ty, double wheelbase, double max_steer);

// The paper's data collection: random aggressive manoeuvres (full-lock turns, slaloms, speed
// steps up to full speed) over every *training* terrain; routes avoid held-out cells, and a
// manoeuvre that would carry the vehicle onto one is cut short (it slows and steers for a
// target whose route is clear).
// With `every_terrain` ("explore"), the same driving over every type, held-out gravel and mud
// included: the evaluation drive of a held-out location, where a model meets unknown terrain.
class CollectDriver : public Driver {
 public:
  CollectDriver(const Terrain& terrain, const VehicleParams& v, std::uint64_t seed,
                bool every_terrain = false);
  DriveCommand command(const TruthState& s, double t) override;
  std::string name() const override { return every_terrain_ ? "explore" : "collect"; }

 private:
  bool drivable(double x, double y) const;  // a terrain type this driver may drive on
  void pick_target(const TruthState& s);
  void pick_manoeuvre(double t);
  bool route_clear(double x0, double y0, double x1, double y1) const;  // all training terrain
  void nearest_training_cell(const TruthState& s, double& x, double& y) const;
  double held_out_ahead(const TruthState& s) const;  // m to held-out ground ahead (1e9: none)
  DriveCommand leave_held_out(const TruthState& s);
  static bool behind(const TruthState& s, double x, double y);
  const Terrain& terrain_;
  VehicleParams v_;
  std::mt19937_64 rng_;
  double tx_ = 0, ty_ = 0, cruise_ = 2.0;
  int kind_ = 0;          // 0 cruise to target, 1 hard turn, 2 slalom, 3 brake-and-go
  bool leaving_ = false;  // was on held-out terrain
  double m_end_ = 0, m_dir_ = 1, m_freq_ = 0.5;
  bool every_terrain_ = false;
};

// The scripted aggressive human of the loop course: full speed everywhere (rocks included),
// hard turns at the waypoints on grass and pavement.
class AggressiveHuman : public Driver {
 public:
  AggressiveHuman(const Terrain& terrain, const VehicleParams& v, int laps = 1);
  DriveCommand command(const TruthState& s, double t) override;
  bool done(double) const override { return lap_ >= laps_; }
  std::string name() const override { return "human"; }

 private:
  const Terrain& terrain_;
  VehicleParams v_;
  int laps_, lap_ = 0;
  std::size_t wp_ = 1;
};

// Replays a recorded joystick track: CSV "t,throttle,steer" with throttle and steer in -1..1
// (steer + = left), linearly interpolated; scaled by max speed / max steer.
class JoystickReplay : public Driver {
 public:
  JoystickReplay(const std::string& csv_path, const VehicleParams& v);  // throws ConfigError
  DriveCommand command(const TruthState& s, double t) override;
  bool done(double t) const override { return rows_.empty() || t > rows_.back()[0]; }
  std::string name() const override { return "replay"; }

 private:
  std::vector<std::array<double, 3>> rows_;
  VehicleParams v_;
};

}  // namespace cahsor::sim
