#pragma once
// Writes what the vehicle's sensors and bus produce as the daemon's LCM channels
// (daemon/lcmtypes/CHANNELS.md), so a simulated run and a recorded drive feed the same dataset
// code. Output: an lcm-logger compatible event log (lcm::LogFile, event timestamps = simulated
// wall clock, so lcm-logplayer replays at the simulated pace even when the run was faster than
// real time), or live publishing on an LCM URL.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "cahsor/bridge/can/can_frame.hpp"
#include "cahsor/sim/drivers.hpp"
#include "cahsor/sim/ecu.hpp"
#include "cahsor/sim/metrics.hpp"
#include "cahsor/sim/sensors.hpp"

namespace cahsor::sim {

// Which world a run is in (config/sim/worlds.yaml); set "" for a course file's fixed layout.
struct WorldId {
  std::string set;
  std::uint64_t seed = 0;
};

// Monotonic timestamps of a simulated run: sim time + 1000 s, in ns.
inline std::int64_t sim_mono_ns(double t) {
  return static_cast<std::int64_t>((t + 1000.0) * 1e9 + 0.5);
}

class Recorder {
 public:
  // url "file://PATH" writes a log (any ?mode is ignored: always write); anything else publishes.
  explicit Recorder(const std::string& url);
  ~Recorder();
  bool good() const;

  void imu(double t, std::int64_t seq, const ImuReading& r, const std::vector<std::uint8_t>& raw);
  void gps(double t, const GpsReading& r, const bridge::gps::LocalEnuFrame& frame,
           const std::vector<std::uint8_t>& raw);
  void camera(double t, std::int64_t seq, int w, int h, const std::vector<std::uint8_t>& jpeg);
  void vehicle(double t, const VehicleEcu& ecu, const TruthState& s, std::int64_t rx,
               std::int64_t tx);
  void command(double t, std::int64_t tick, std::int8_t source, const DriveCommand& c, bool sent);
  void can(double t, bool tx, const std::vector<bridge::CanFrame>& frames);
  void truth(double t, const TruthState& s, const Metrics& m, const WorldId& world, bool reset);
  // A fault starting or ending (CAHSOR_SIM_FAULT); t_ns is the stamp it carries.
  void fault(double t, std::int64_t t_ns, const std::string& spec, bool active);
  std::uint64_t events() const { return events_; }
  std::uint64_t bytes() const { return bytes_; }

 private:
  template <typename Msg>
  void put(const std::string& channel, double t, const Msg& msg);
  std::unique_ptr<lcm::LogFile> log_;
  std::unique_ptr<lcm::LCM> lcm_;
  std::uint64_t events_ = 0, bytes_ = 0;
  std::int64_t imu_off_ = 0, gps_off_ = 0, cmd_seq_ = 0;
  std::vector<std::uint8_t> buf_;
};

}  // namespace cahsor::sim
