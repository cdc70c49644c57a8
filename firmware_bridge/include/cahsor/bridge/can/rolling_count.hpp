#pragma once
// The B7 rolling count of the Hunter's periodic frames (0x211 system state, 0x241 RC state): the
// vehicle adds one per frame, modulo 256. A count that does not advance is a repeated frame (a
// receiver or gateway stuck on its last frame, or a duplicate on the bus); one that advances by
// more than max_step means frames were lost or the frame comes from somewhere else. What to do
// about it is the consumer's policy: this only judges each count against the previous one.

#include <cstdint>

namespace cahsor::bridge::hunter {

enum class CountStep : std::uint8_t {
  kFirst,     // no previous count to compare with
  kAdvanced,  // +1 .. +max_step (mod 256)
  kRepeated,  // the same count again
  kJumped,    // advanced by more than max_step (or went backwards)
};
const char* to_string(CountStep s);

class RollingCount {
 public:
  // max_step: the largest advance accepted, 1 .. 255 (3 tolerates two lost frames in a row).
  explicit RollingCount(std::uint8_t max_step = 1) : max_step_(max_step == 0 ? 1 : max_step) {}
  // Judges `count` against the previous one, then remembers it.
  CountStep next(std::uint8_t count) {
    if (!seen_) {
      seen_ = true;
      last_ = count;
      return CountStep::kFirst;
    }
    const auto step = static_cast<std::uint8_t>(count - last_);
    last_ = count;
    if (step == 0) return CountStep::kRepeated;
    return step <= max_step_ ? CountStep::kAdvanced : CountStep::kJumped;
  }
  void reset() { seen_ = false; }
  static bool good(CountStep s) { return s == CountStep::kFirst || s == CountStep::kAdvanced; }

 private:
  std::uint8_t max_step_;
  std::uint8_t last_ = 0;
  bool seen_ = false;
};

}  // namespace cahsor::bridge::hunter
