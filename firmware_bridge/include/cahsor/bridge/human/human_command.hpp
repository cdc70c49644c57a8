#pragma once
// What every human-input source yields: a timestamped speed/steering request plus the deadman
// and the autonomy switch (the supervisor decides what they mean; sources only report them).
// Staleness is the consumer's decision (compare stamp with the clock); sources never time out a
// command themselves. Source numbering matches daemon/lcmtypes/human_command_t.lcm.

#include <cstdint>
#include <type_traits>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge::human {

enum class HumanSource : std::uint8_t { kNone = 0, kRc = 1, kGamepad = 2, kLcm = 3 };
const char* to_string(HumanSource s);

struct HumanCommand {
  MonoTime stamp{};       // reception time of the input that produced it
  std::uint64_t seq = 0;  // per source
  HumanSource source = HumanSource::kNone;
  double speed_mps = 0;   // + forward
  double steer_rad = 0;   // inner-wheel angle, + left
  bool enabled = false;   // deadman / engage held
  bool autonomy = false;  // the autonomy switch on (RC switch, gamepad button; LCM teleop: none)
};
static_assert(std::is_trivially_copyable_v<HumanCommand>);

// Shared axis shaping: normalised input in [-1, 1] (after sign), deadband removed and the rest
// rescaled so output is continuous: |x| <= deadband -> 0, 1 -> 1.
double apply_deadband(double x, double deadband);

}  // namespace cahsor::bridge::human
