#pragma once
// A Pacer on a ManualClock for module tests: every wait advances the clock to its end at once, so
// a module's step() runs its schedule exactly and without sleeping. Single-threaded use.

#include <cstdint>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/thread_runner.hpp"

namespace cahsor::test {

class ManualPacer final : public daemon::Pacer {
 public:
  explicit ManualPacer(ManualClock& clock) : clock_(clock) {}
  void sleep_until(MonoTime t) override {
    ++waits;
    if (t > clock_.now()) clock_.set(t);
  }
  void sleep_for(Duration d) override {
    ++waits;
    clock_.advance(d);
  }
  std::uint64_t waits = 0;

 private:
  ManualClock& clock_;
};

}  // namespace cahsor::test
