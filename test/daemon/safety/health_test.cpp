// Thread health: the systemd watchdog gate and stall detection (pure, on given times).
#include <catch2/catch.hpp>

#include <chrono>

#include "cahsor/daemon/health.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;

TEST_CASE("Watchdog gate: ping only when every critical thread progressed") {
  HealthRegistry reg;
  ThreadSlot* control = reg.add("control", true);
  ThreadSlot* imu = reg.add("imu", true);
  ThreadSlot* telemetry = reg.add("telemetry", false);
  ProgressGate gate(reg);
  const MonoTime t0{100s};
  CHECK_FALSE(gate.check());  // first call: snapshot only
  control->progress(t0);
  imu->progress(t0);
  CHECK(gate.check());
  control->progress(t0);  // imu stuck
  telemetry->progress(t0);
  CHECK_FALSE(gate.check());
  CHECK(gate.stuck_mask() == 0x2);
  imu->progress(t0);  // control stuck; non-critical telemetry does not matter
  CHECK_FALSE(gate.check());
  CHECK(gate.stuck_mask() == 0x1);
  control->progress(t0);
  imu->progress(t0);
  CHECK(gate.check());
  CHECK(gate.stuck_mask() == 0);
}

TEST_CASE("Stall detection: a critical thread without progress beyond the timeout") {
  HealthRegistry reg;
  ThreadSlot* a = reg.add("control", true);
  ThreadSlot* b = reg.add("gps", true);
  reg.add("telemetry", false);
  const MonoTime start{50s};
  CHECK(reg.stalled(start + 150ms, 200ms, start) == 0);
  CHECK(reg.stalled(start + 200ms, 200ms, start) == 0);
  CHECK(reg.stalled(start + 250ms, 200ms, start) == 0x3);  // never started counts from start
  a->progress(start + 240ms);
  b->progress(start + 100ms);
  CHECK(reg.stalled(start + 250ms, 200ms, start) == 0);
  CHECK(reg.stalled(start + 300ms, 200ms, start) == 0);  // exactly the timeout: not yet
  CHECK(reg.stalled(start + 301ms, 200ms, start) == 0x2);
  CHECK(reg.stalled(start + 441ms, 200ms, start) == 0x3);
  CHECK(reg[0].view() == "control");
}

TEST_CASE("Health registry: full, configured-off and long-named slots") {
  HealthRegistry reg;
  ThreadSlot* off = reg.add("perception", true, false);  // configured off: never critical
  REQUIRE(off != nullptr);
  CHECK_FALSE(off->critical);
  CHECK_FALSE(off->started);
  CHECK(reg.stalled(MonoTime{100s}, 1ms, MonoTime{1s}) == 0);
  ThreadSlot* longname = reg.add("a-name-longer-than-the-slot-holds", false);
  CHECK(longname->view() == "a-name-longer-than-the-");
  for (std::size_t i = reg.size(); i < HealthRegistry::kMaxThreads; ++i)
    CHECK(reg.add("t", false) != nullptr);
  CHECK(reg.add("one-too-many", true) == nullptr);
  CHECK(reg.size() == HealthRegistry::kMaxThreads);
  ThreadSlot& s = reg[1];
  s.late(5);
  s.late(3);
  CHECK(s.max_late_ns.load() == 5);
}
