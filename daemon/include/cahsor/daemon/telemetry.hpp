#pragma once
// The telemetry thread: drains every SPSC ring, converts to the LCM types of daemon/lcmtypes and
// publishes them on the channels of daemon/lcmtypes/CHANNELS.md, and the pose topic on each new
// estimate. It owns no state of its own beyond publishing (the ENU origin is the pose
// estimator's, fault-clear requests the fault-clear receiver's). Not a hot thread: it may
// allocate (LCM encoding does). A full ring drops at the producer and is counted there; LCM's own
// failures are counted here (thread_health_t.lcm_publish_failed).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "cahsor/bridge/gps/local_frame.hpp"
#include "cahsor/daemon/auth_context.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"

namespace cahsor {
class filtered_command_t;
class supervisor_state_t;
class vehicle_state_t;
class human_command_t;
class imu_sample_t;
class gps_fix_t;
class pose_t;
class thread_health_t;
}  // namespace cahsor

namespace cahsor::daemon {

// Pure conversions (unit-tested).
void to_lcm(const TickRecord& r, const std::string& filter_name, filtered_command_t& out);
void to_lcm(const TickRecord& r, supervisor_state_t& out);
void to_lcm(const VehicleFeedback& v, MonoTime t, vehicle_state_t& out);
void to_lcm(const bridge::CanPortCounters& c, vehicle_state_t& out);  // the bus-health counters
void to_lcm(const HumanCommand& h, human_command_t& out);
void to_lcm(const bridge::imu::ImuSample& s, imu_sample_t& out);
void to_lcm(const PoseEstimate& p, pose_t& out);
// A fix, with its position in the pose estimator's ENU frame when that has an origin (enu_valid).
void to_lcm(const bridge::gps::GnssFix& f, const bridge::gps::LocalEnuFrame* enu, gps_fix_t& out);

struct QueueInfo {
  const char* name;
  QueueCounters counters;
};

class Telemetry {
 public:
  Telemetry(const DaemonConfig& cfg, Channels& ch, const AuthContext& auth);
  ~Telemetry();
  bool good() const;  // LCM opened
  const std::string& error() const { return error_; }
  // Drain everything available and publish; call every few ms. `now` drives the periodic
  // supervisor and health messages.
  void step(MonoTime now, bool watchdog_ok, std::uint64_t watchdog_pings);
  std::uint64_t published() const { return published_; }
  std::uint64_t failed() const { return failed_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string error_;
  std::uint64_t published_ = 0;
  std::uint64_t failed_ = 0;
};

}  // namespace cahsor::daemon
