#pragma once
// The Hunter's RC transmitter as a human-input source: the CAN codec (hunter_codec.hpp) decodes
// 0x241 into an RcState; this maps sticks and switches to a HumanCommand by configuration.
// Pure: no CAN I/O here (the daemon's CAN thread feeds decoded RcStates in).

#include <array>
#include <cstdint>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/human/human_command.hpp"

namespace cahsor::bridge::human {

enum class RcStick : std::uint8_t { kRightH, kRightV, kLeftV, kLeftH, kVarA };
enum class RcSwitch : std::uint8_t { kNone, kSwa, kSwb, kSwc, kSwd };

struct RcMapping {
  RcStick speed_stick = RcStick::kLeftV;
  RcStick steer_stick = RcStick::kRightH;
  double speed_sign = 1.0;          // +1: stick positive = forward
  double steer_sign = -1.0;         // -1: stick positive (right) = steer right (negative angle)
  double stick_full_scale = 100.0;  // |value| that means full deflection (values beyond clamp)
  double deadband = 0.05;           // fraction of full scale
  // Maximum speed chosen by a 3-way switch (SWC: 1.5 / 3 / 4.8 m/s like the stock RC mode).
  RcSwitch speed_range_switch = RcSwitch::kSwc;
  std::array<double, 3> max_speed_mps{1.5, 3.0, 4.8};  // Up, Middle, Down
  double max_steer_rad = hunter::kMaxSteerRad;  // Hunter SE inner-wheel limit (0.4 rad, 22.9 deg)
  // The deadman: enabled while this switch is in this position (kNone: always enabled).
  RcSwitch enable_switch = RcSwitch::kSwa;
  hunter::SwitchPos enable_position = hunter::SwitchPos::kDown;
  // The autonomy switch: on while this switch is in this position (kNone: never on).
  RcSwitch autonomy_switch = RcSwitch::kSwd;
  hunter::SwitchPos autonomy_position = hunter::SwitchPos::kDown;
};

// The position of one switch in a decoded 0x241 frame (kInvalid for RcSwitch::kNone).
hunter::SwitchPos switch_of(const hunter::RcState& rc, RcSwitch s);

// Maps one decoded 0x241 frame. An Invalid switch position (undocumented bit pattern) never
// enables, never turns autonomy on and selects the lowest speed range.
HumanCommand map_rc(const hunter::RcState& rc, MonoTime stamp, std::uint64_t seq,
                    const RcMapping& mapping);

// Stateful wrapper that numbers the commands.
class RcSource {
 public:
  explicit RcSource(RcMapping mapping = {}) : mapping_(mapping) {}
  HumanCommand on_rc_state(const hunter::RcState& rc, MonoTime stamp) {
    return map_rc(rc, stamp, ++seq_, mapping_);
  }
  const RcMapping& mapping() const { return mapping_; }

 private:
  RcMapping mapping_;
  std::uint64_t seq_ = 0;
};

}  // namespace cahsor::bridge::human
