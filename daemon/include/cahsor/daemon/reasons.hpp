#pragma once
// Reason codes for every clamp, detection and state change. The numbers are the constants of the
// LCM type cahsor::reason_t (daemon/lcmtypes/reason_t.lcm): logs keep meaning the same thing.
// A Reason carries fixed-size text so it can cross lock-free queues without allocating.

#include <array>
#include <cstdint>
#include <string_view>

namespace cahsor::daemon {

enum class ReasonCode : std::int16_t {
  None = 0,
  ClampSpeed = 1,
  ClampSpeedCap = 2,
  ClampAccel = 3,
  ClampJerk = 4,
  ClampSteer = 5,
  ClampSteerRate = 6,
  ClampNotFinite = 7,
  HumanStale = 20,
  ImuStale = 21,
  GpsStale = 22,
  CameraStale = 23,
  FeedbackLost = 24,
  VehicleFault = 25,
  VehicleEstop = 26,
  BusOff = 27,
  BusErrorPassive = 28,
  CanTxDown = 29,
  ThreadStall = 30,
  VehicleNotCanMode = 31,
  RcOverride = 32,
  Booted = 40,
  SensorsOk = 41,
  EngageEdge = 42,
  Disengage = 43,
  StopComplete = 44,
  Recovered = 45,
  Shutdown = 46,
  FaultClearSent = 47,     // operator request accepted: 0x441 written
  FaultClearRefused = 48,  // operator request refused (moving, wrong state, cause present, ...)
  FaultClearFailed = 49,   // the vehicle still reports the fault after the 0x441
  FaultClearDone = 50,     // the vehicle reports no fault after the 0x441
};

const char* to_string(ReasonCode c);

struct Reason {
  static constexpr std::size_t kTextSize = 96;
  ReasonCode code = ReasonCode::None;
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
