#include "cahsor/bridge/can/rolling_count.hpp"

namespace cahsor::bridge::hunter {

const char* to_string(CountStep s) {
  switch (s) {
    case CountStep::kFirst:
      return "first";
    case CountStep::kAdvanced:
      return "advanced";
    case CountStep::kRepeated:
      return "repeated";
    case CountStep::kJumped:
      return "jumped";
  }
  return "?";
}

}  // namespace cahsor::bridge::hunter
