#pragma once
// Reason codes for every clamp, detection and state change. The numbers are the constants of the
// LCM type cahsor::reason_t (daemon/lcmtypes/reason_t.lcm): logs keep meaning the same thing.
// A Reason carries fixed-size text so it can cross lock-free queues without allocating.

#include <array>
#include <cstdint>
#include <string_view>

namespace cahsor::daemon {

enum class ReasonCode : std::int16_t {
  kNone = 0,
  kClampSpeed = 1,
  kClampSpeedCap = 2,
  kClampAccel = 3,
  kClampJerk = 4,
  kClampSteer = 5,
  kClampSteerRate = 6,
  kClampNotFinite = 7,
  kClampBadPeriod = 8,
  // The shared-control filter (daemon/src/learned/shared_control_filter.hpp).
  kFilterAdjusted = 9,     // the human's command predicted infeasible: the nearest feasible one
  kFilterNoFeasible = 10,  // no candidate feasible: the slowest safe command toward a stop
  kFilterBypass = 11,      // representation data stale or absent: passed through unfiltered
  kFilterModelFault = 12,  // the model failed (error, non-finite): passed through, envelope only
  kHumanStale = 20,
  kImuStale = 21,
  kGpsStale = 22,
  kCameraStale = 23,
  kFeedbackLost = 24,
  kVehicleFault = 25,
  kVehicleEstop = 26,
  kBusOff = 27,
  kBusErrorPassive = 28,
  kCanTxDown = 29,
  kThreadStall = 30,
  kVehicleNotCanMode = 31,
  kRcOverride = 32,  // the vehicle left CAN command mode while engaged (RC takeover)
  kDriverFault = 33,
  kBmsAlarm = 34,
  kForeignCommander = 35,
  kCanTxBlocked = 36,
  kTxRefused = 37,
  kFilterFault = 38,     // the learned filter failed this tick: envelope only, under a cap
  kUnknownTerrain = 39,  // the terrain is novel to the model: the unknown-terrain cap
  kPlannerStale = 40,    // autonomous and no fresh planner command: controlled stop
  // 20..59: detection flags (bit code - 20 of supervisor_state_t.flags); state changes from 60.
  kBooted = 60,
  kSensorsOk = 61,
  kEngageEdge = 62,
  kDisengage = 63,
  kStopComplete = 64,
  kRecovered = 65,
  kShutdown = 66,
  kFaultClearSent = 67,     // operator request accepted: 0x441 written
  kFaultClearRefused = 68,  // operator request refused (moving, wrong state, cause present, ...)
  kFaultClearFailed = 69,   // the vehicle still reports the fault after the 0x441
  kFaultClearDone = 70,     // the vehicle reports no fault after the 0x441
  kEngageRefused = 71,      // a release -> press seen in READY that could not engage
  kAutonomyEngaged = 72,  // autonomy switch released then pressed while engaged: the planner drives
  kAutonomyRefused = 73,  // such an edge that could not engage autonomy (planner stale, off)
  kHumanTakeover = 74,    // autonomous, and the human moved a stick or released the switch
};

const char* to_string(ReasonCode c);

struct Reason {
  static constexpr std::size_t kTextSize = 96;
  ReasonCode code = ReasonCode::kNone;
  std::array<char, kTextSize> text{};

  std::string_view view() const { return {text.data()}; }
  // printf-style text, truncated to fit (never allocates).
  static Reason make(ReasonCode c, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
};

// A small fixed-capacity list of reasons (one control tick's clamps, one tick's active flags).
template <std::size_t N>
class ReasonList {
 public:
  void push(const Reason& r) {
    if (size_ < N)
      items_[size_++] = r;
    else
      ++overflow_;
  }
  void clear() { size_ = 0, overflow_ = 0; }
  std::size_t size() const { return size_; }
  const Reason& operator[](std::size_t i) const { return items_[i]; }
  const Reason* begin() const { return items_.data(); }
  const Reason* end() const { return items_.data() + size_; }
  bool contains(ReasonCode c) const {
    for (const auto& r : *this)
      if (r.code == c) return true;
    return false;
  }
  std::size_t overflow() const { return overflow_; }

 private:
  std::array<Reason, N> items_{};
  std::size_t size_ = 0;
  std::size_t overflow_ = 0;
};

}  // namespace cahsor::daemon
