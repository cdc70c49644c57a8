#include "cahsor/bridge/human/human_command.hpp"

#include <algorithm>
#include <cmath>

namespace cahsor::bridge::human {

const char* to_string(HumanSource s) {
  switch (s) {
    case HumanSource::kNone:
      return "none";
    case HumanSource::kRc:
      return "rc";
    case HumanSource::kGamepad:
      return "gamepad";
    case HumanSource::kLcm:
      return "lcm";
  }
  return "?";
}

double apply_deadband(double x, double deadband) {
  if (!std::isfinite(x)) return 0.0;
  x = std::clamp(x, -1.0, 1.0);
  deadband = std::clamp(deadband, 0.0, 0.99);
  const double a = std::abs(x);
  if (a <= deadband) return 0.0;
  return std::copysign((a - deadband) / (1.0 - deadband), x);
}

}  // namespace cahsor::bridge::human
