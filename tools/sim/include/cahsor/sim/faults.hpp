#pragma once
// Fault injection, scriptable from a YAML scenario or the command line. A fault is active on
// [start, end) of simulation time:
//   drop       CAN|IMU|GPS   value = probability a frame/packet is lost
//   delay      CAN|IMU|GPS   value = seconds added before it leaves
//   duplicate  CAN|IMU|GPS   value = probability it is sent twice
//   corrupt    CAN|IMU|GPS   value = probability one bit (CAN data) / one byte (serial) flips
//   unplug     IMU|GPS       the pty master is closed and the link removed; reopened at `end`
//   unplug     CAMERA        the camera sends no frames (cable pulled)
//   unplug     RC            the transmitter's link is lost: no 0x241, the vehicle reports RC
//                            comm lost (0x211 bit 0x0004) and stops by itself, like the real one
//   busoff     CAN           a bus-off error frame at start, "restarted" at end; no frames between
//   vehicle    VEHICLE       value = 0x211 error bits forced on (e.g. 16 = rear-right driver comm)
//   freeze     CAMERA        the camera repeats its last frame
//   freeze     RC            the RC receiver repeats its last 0x241 (rolling count included)
//   fix        GPS           value = forced fix: 0 none, 1 autonomous, 2 RTK float
//   commander  CAN           a second node on the bus sends 0x111 every 20 ms, value = its speed
//                            (m/s, wheel centred); the vehicle and the host both receive it
// CLI form: KIND:TARGET:START:END[:VALUE], e.g. "drop:can:5:8:0.5".

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

namespace cahsor::sim {

enum class FaultKind : std::uint8_t {
  kDrop,
  kDelay,
  kDuplicate,
  kCorrupt,
  kUnplug,
  kBusOff,
  kVehicle,
  kFreeze,
  kFix,
  kCommander
};
enum class FaultTarget : std::uint8_t { kCan, kImu, kGps, kCamera, kVehicle, kRc };

struct Fault {
  FaultKind kind;
  FaultTarget target;
  double start = 0, end = 0, value = 1.0;
};

Fault parse_fault(const std::string& spec);                    // throws ConfigError
std::string to_string(const Fault& f);                         // the CLI form, VALUE included
std::vector<Fault> load_faults(const std::string& yaml_path);  // key `faults:` list

class FaultSchedule {
 public:
  FaultSchedule() = default;
  explicit FaultSchedule(std::vector<Fault> f) : faults_(std::move(f)) {}
  void add(const Fault& f) { faults_.push_back(f); }
  // Value of the first active fault of this kind/target at t.
  std::optional<double> active(FaultKind k, FaultTarget t, double time) const;
  const std::vector<Fault>& all() const { return faults_; }

 private:
  std::vector<Fault> faults_;
};

// Applies drop / delay / duplicate / corrupt to one stream of items (CAN frames or serial
// packets). push() at time t; ready() returns what may leave at time t, in order.
template <typename T>
class FaultyChannel {
 public:
  using Corruptor = void (*)(T&, std::mt19937_64&);
  FaultyChannel(FaultTarget target, const FaultSchedule& s, std::uint64_t seed, Corruptor c)
      : target_(target), sched_(s), rng_(seed), corrupt_(c) {}
  void push(double t, T item) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    if (auto p = sched_.active(FaultKind::kDrop, target_, t); p && u(rng_) < *p) {
      ++dropped_;
      return;
    }
    if (auto p = sched_.active(FaultKind::kCorrupt, target_, t); p && u(rng_) < *p) {
      corrupt_(item, rng_);
      ++corrupted_;
    }
    const double delay = sched_.active(FaultKind::kDelay, target_, t).value_or(0.0);
    const bool dup = [&] {
      auto p = sched_.active(FaultKind::kDuplicate, target_, t);
      return p && u(rng_) < *p;
    }();
    queue_.push_back({t + delay, item});
    if (dup) {
      queue_.push_back({t + delay, item});
      ++duplicated_;
    }
  }
  std::vector<T> ready(double t) {
    std::vector<T> out;
    std::size_t keep = 0;
    for (std::size_t i = 0; i < queue_.size(); ++i) {
      if (queue_[i].first <= t + 1e-9) {
        out.push_back(std::move(queue_[i].second));
      } else {
        queue_[keep++] = std::move(queue_[i]);
      }
    }
    queue_.resize(keep);
    return out;
  }
  std::uint64_t dropped() const { return dropped_; }
  std::uint64_t corrupted() const { return corrupted_; }
  std::uint64_t duplicated() const { return duplicated_; }

 private:
  FaultTarget target_;
  const FaultSchedule& sched_;
  std::mt19937_64 rng_;
  Corruptor corrupt_;
  std::vector<std::pair<double, T>> queue_;
  std::uint64_t dropped_ = 0, corrupted_ = 0, duplicated_ = 0;
};

}  // namespace cahsor::sim
