#pragma once
// A USB gamepad as a human-input source, through the Linux joystick API (/dev/input/jsN,
// struct js_event) or evdev (/dev/input/eventN, struct input_event). GamepadMapper is pure
// (events in, HumanCommand out); GamepadSource owns the file descriptor, reads events with
// poll(), and reopens the device with back-off after an unplug (never throws). Any file that
// yields those structs works, so tests feed events through a pipe or FIFO.

#include <linux/input.h>
#include <linux/joystick.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "cahsor/bridge/can/hunter_codec.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/human/human_command.hpp"

namespace cahsor::bridge::human {

enum class GamepadApi : std::uint8_t { kJoystick, kEvdev };

struct AxisMapping {
  // Joystick API: axis number. Evdev: EV_ABS code (ABS_X = 0, ABS_Y = 1, ABS_RX = 3, ...).
  int axis = 0;
  double sign = 1.0;  // applied after normalising to [-1, 1] (minimum -> -1, maximum -> +1)
  // Raw range; the joystick API always reports -32767..32767. For evdev the source reads it
  // with EVIOCGABS when the device supports it and uses these values otherwise.
  int min = -32767;
  int max = 32767;
};

struct GamepadConfig {
  std::string path;  // /dev/input/js0 or /dev/input/event3
  GamepadApi api = GamepadApi::kJoystick;
  // Defaults fit an Xbox-style pad on the joystick API: left stick Y (axis 1, up = negative)
  // for speed, right stick X (axis 3, right = positive) for steering, deadman = button 4 (LB).
  AxisMapping speed_axis{1, -1.0};
  AxisMapping steer_axis{3, -1.0};
  double deadband = 0.08;
  double max_speed_mps = 1.5;
  double max_steer_rad = hunter::kMaxSteerRad;  // Hunter SE inner-wheel limit
  // Joystick API: button number. Evdev: EV_KEY code (BTN_TL = 0x136, ...).
  int deadman_button = 4;
  // The autonomy switch, held (button 5, RB, on the default pad); -1: none.
  int autonomy_button = 5;
  Duration reopen_min = std::chrono::milliseconds{200};
  Duration reopen_max = std::chrono::seconds{2};
  // The device reports only changes; while it is open the source reports the held state again
  // at this period, so a held deadman with a still stick stays fresh for the consumer.
  Duration republish_period = std::chrono::milliseconds{20};
};

class GamepadMapper {
 public:
  explicit GamepadMapper(GamepadConfig config);
  // Each returns true when the event changed the mapped command (a mapped axis or button).
  bool on_event(const js_event& e);
  bool on_event(const input_event& e);
  void set_axis_range(int axis, int min, int max);  // evdev: from EVIOCGABS
  HumanCommand command(MonoTime stamp, std::uint64_t seq) const;
  void reset();  // all axes centred, buttons released (after an unplug)
  const GamepadConfig& config() const { return config_; }

 private:
  double normalised(const AxisMapping& m, int raw) const;

  GamepadConfig config_;
  int speed_raw_ = 0, steer_raw_ = 0;
  bool deadman_ = false;
  bool autonomy_ = false;
};

enum class GamepadState : std::uint8_t { kClosed, kOpen, kLost };

struct GamepadCounters {
  std::uint64_t events = 0;
  std::uint64_t commands = 0;
  std::uint64_t short_reads = 0;  // bytes that do not form a whole event (kept for the next read)
  std::uint64_t opens = 0, losses = 0, open_failures = 0;
  std::uint64_t republished = 0;  // commands repeating the held state (no event in a period)
};

class GamepadSource {
 public:
  explicit GamepadSource(GamepadConfig config, const Clock& clock = SteadyClock::instance());
  ~GamepadSource();
  GamepadSource(const GamepadSource&) = delete;
  GamepadSource& operator=(const GamepadSource&) = delete;

  // Waits up to timeout_ms for events; returns the newest command when the mapped state changed,
  // or the held state again when republish_period passed without a report (device open). On
  // loss the mapper is reset and one command with enabled=false is returned, so a consumer that
  // only looks at the latest command sees the deadman released; nothing follows until reopen.
  std::optional<HumanCommand> poll(int timeout_ms);
  GamepadState state() const { return state_; }
  const GamepadCounters& counters() const { return counters_; }
  const std::string& last_error() const { return last_error_; }

 private:
  void try_open();
  // `what` names the event ("end of file on"); err != 0 appends strerror. The text is formatted
  // into last_error_, whose capacity is reserved at construction: an absent or lost device (one
  // failed open per back-off) allocates nothing in the input thread.
  void set_error(const char* what, int err);
  void lost(const char* what, int err);
  std::optional<HumanCommand> republish_if_due();
  static constexpr std::size_t kErrorCapacity = 256;

  GamepadMapper mapper_;
  const Clock* clock_;
  int fd_ = -1;
  GamepadState state_ = GamepadState::kClosed;
  GamepadCounters counters_;
  std::string last_error_;
  MonoTime next_attempt_{};
  MonoTime last_report_{};
  Duration backoff_{};
  std::uint64_t seq_ = 0;
  std::array<std::uint8_t, 1024> buf_{};
  std::size_t buf_len_ = 0;
};

}  // namespace cahsor::bridge::human
