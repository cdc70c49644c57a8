// The B7 rolling count judge (rolling_count.hpp) and the SocketCAN timestamp conversion.
#include <catch2/catch.hpp>

#include <string>

#include "cahsor/bridge/can/rolling_count.hpp"
#include "cahsor/bridge/can/socketcan_port.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using namespace cahsor::bridge::hunter;
using namespace std::chrono_literals;

TEST_CASE("RollingCount: first, advanced within the tolerance, repeated, jumped, wrapping") {
  RollingCount c(3);
  CHECK(c.next(250) == CountStep::kFirst);
  CHECK(c.next(251) == CountStep::kAdvanced);
  CHECK(c.next(254) == CountStep::kAdvanced);  // two lost
  CHECK(c.next(254) == CountStep::kRepeated);
  CHECK(c.next(2) == CountStep::kJumped);  // 254 -> 2 is +4
  CHECK(c.next(3) == CountStep::kAdvanced);
  CHECK(c.next(255) == CountStep::kJumped);  // backwards
  CHECK(c.next(0) == CountStep::kAdvanced);  // wrap
  c.reset();
  CHECK(c.next(17) == CountStep::kFirst);
  RollingCount strict(1);
  strict.next(1);
  CHECK(strict.next(3) == CountStep::kJumped);
  RollingCount zero(0);  // 0 means 1: a tolerance of none is never "anything goes"
  zero.next(1);
  CHECK(zero.next(3) == CountStep::kJumped);
  CHECK(RollingCount::good(CountStep::kFirst));
  CHECK(RollingCount::good(CountStep::kAdvanced));
  CHECK_FALSE(RollingCount::good(CountStep::kRepeated));
  CHECK_FALSE(RollingCount::good(CountStep::kJumped));
  CHECK(std::string(to_string(CountStep::kJumped)) == "jumped");
  CHECK(std::string(to_string(CountStep::kRepeated)) == "repeated");
  CHECK(std::string(to_string(CountStep::kFirst)) == "first");
  CHECK(std::string(to_string(CountStep::kAdvanced)) == "advanced");
}

TEST_CASE("Defect 8: a SocketCAN kernel timestamp over 1 s old stays old and is flagged") {
  const MonoTime mono_now{100s};
  const timespec now{1000, 500'000'000};
  auto at = [](long sec, long nsec) { return timespec{sec, nsec}; };
  KernelStamp k = kernel_to_monotonic(at(1000, 400'000'000), now, mono_now);
  CHECK(k.kind == StampKind::kFresh);
  CHECK(k.t == mono_now - 100ms);
  k = kernel_to_monotonic(at(995, 500'000'000), now, mono_now);  // a backlog after a stall
  CHECK(k.kind == StampKind::kOld);
  CHECK(k.t == mono_now - 5s);                          // never restamped "now"
  k = kernel_to_monotonic(at(1001, 0), now, mono_now);  // realtime stepped back since
  CHECK(k.kind == StampKind::kUntrusted);
  CHECK(k.t == mono_now);
}
