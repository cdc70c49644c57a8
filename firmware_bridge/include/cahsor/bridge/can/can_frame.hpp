#pragma once
// A classic CAN frame with the semantics of Linux `struct can_frame` (linux/can.h): a 32-bit
// can_id holding the 11- or 29-bit identifier plus the EFF/RTR/ERR flag bits, a DLC of 0..8 and
// eight data bytes. CAN FD is left out: the Hunter SE speaks classic CAN 2.0B only.
// The constants repeat linux/can.h and linux/can/error.h so that code which never opens a socket
// (codec, simulator, fuzzers) needs no kernel headers; can_frame.cpp static_asserts they agree.

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <span>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge {

// can_id flag bits and masks (linux/can.h).
inline constexpr std::uint32_t kCanEffFlag = 0x80000000U;  // 29-bit extended frame format
inline constexpr std::uint32_t kCanRtrFlag = 0x40000000U;  // remote transmission request
inline constexpr std::uint32_t kCanErrFlag = 0x20000000U;  // error message frame
inline constexpr std::uint32_t kCanSffMask = 0x000007FFU;
inline constexpr std::uint32_t kCanEffMask = 0x1FFFFFFFU;
inline constexpr std::uint32_t kCanErrMask = 0x1FFFFFFFU;  // error class bits of an ERR frame
inline constexpr std::uint8_t kCanMaxDlc = 8;

// Error classes in can_id of an error frame (linux/can/error.h, CAN_ERR_*).
inline constexpr std::uint32_t kCanErrTxTimeout = 0x00000001U;
inline constexpr std::uint32_t kCanErrLostArb = 0x00000002U;
inline constexpr std::uint32_t kCanErrCrtl = 0x00000004U;  // controller problem, details data[1]
inline constexpr std::uint32_t kCanErrProt = 0x00000008U;
inline constexpr std::uint32_t kCanErrTrx = 0x00000010U;
inline constexpr std::uint32_t kCanErrAck = 0x00000020U;
inline constexpr std::uint32_t kCanErrBusOff = 0x00000040U;
inline constexpr std::uint32_t kCanErrBusError = 0x00000080U;
inline constexpr std::uint32_t kCanErrRestarted = 0x00000100U;
inline constexpr std::uint8_t kCanErrDlc = 8;
// data[1] of a CAN_ERR_CRTL frame (CAN_ERR_CRTL_*).
inline constexpr std::uint8_t kCanErrCrtlRxOverflow = 0x01;
inline constexpr std::uint8_t kCanErrCrtlTxOverflow = 0x02;
inline constexpr std::uint8_t kCanErrCrtlRxWarning = 0x04;
inline constexpr std::uint8_t kCanErrCrtlTxWarning = 0x08;
inline constexpr std::uint8_t kCanErrCrtlRxPassive = 0x10;
inline constexpr std::uint8_t kCanErrCrtlTxPassive = 0x20;
inline constexpr std::uint8_t kCanErrCrtlActive = 0x40;  // back to error-active

struct CanFrame {
  std::uint32_t can_id = 0;  // identifier | flag bits, exactly as struct can_frame
  std::uint8_t dlc = 0;      // 0..8; for an RTR frame the requested length
  std::array<std::uint8_t, 8> data{};

  // 11-bit data frame. Precondition: id <= 0x7FF, payload.size() <= 8 (checked: the id is masked
  // and the payload cut at 8, so a bad argument can never produce an out-of-range frame).
  static CanFrame standard(std::uint32_t id, std::span<const std::uint8_t> payload = {});
  // 29-bit data frame (sets kCanEffFlag).
  static CanFrame extended(std::uint32_t id, std::span<const std::uint8_t> payload = {});
  // Remote request with the given requested length (data bytes stay zero).
  static CanFrame remote(std::uint32_t id, std::uint8_t dlc, bool extended = false);
  // Error frame with error class bits `error_class` (kCanErr*) and data[0..7] as given.
  static CanFrame error(std::uint32_t error_class, std::array<std::uint8_t, 8> err_data = {});

  bool is_extended() const { return (can_id & kCanEffFlag) != 0; }
  bool is_rtr() const { return (can_id & kCanRtrFlag) != 0; }
  bool is_error() const { return (can_id & kCanErrFlag) != 0; }
  // The bare identifier (11 or 29 bits), or the error class bits for an error frame.
  std::uint32_t id() const {
    if (is_error()) return can_id & kCanErrMask;
    return is_extended() ? (can_id & kCanEffMask) : (can_id & kCanSffMask);
  }
  // The meaningful data bytes: data[0..dlc), empty for RTR frames.
  std::span<const std::uint8_t> payload() const {
    if (is_rtr()) return {};
    return {data.data(), std::min<std::size_t>(dlc, kCanMaxDlc)};
  }
  // A frame the kernel would accept: dlc <= 8, no bits above the 11-bit id in a standard frame.
  bool valid() const;

  // Equal when can_id, dlc and the payload bytes agree. Bytes past dlc (and all data bytes of an
  // RTR frame) are not part of a CAN frame on the wire, so they do not take part.
  friend bool operator==(const CanFrame& a, const CanFrame& b);
};

// A frame together with the monotonic time it was received (see CanPort for where it is taken).
struct ReceivedFrame {
  CanFrame frame;
  MonoTime rx_time;
};

// ---- Bus state, derived from error frames (same mapping for every backend) ----
enum class BusState : std::uint8_t { kErrorActive, kErrorWarning, kErrorPassive, kBusOff };
enum class BusEvent : std::uint8_t {
  kErrorActive,
  kErrorWarning,
  kErrorPassive,
  kBusOff,
  kRestarted
};

const char* to_string(BusState s);
const char* to_string(BusEvent e);

// The bus-state event an error frame reports, or nullopt for an error frame that says nothing
// about the controller state (e.g. a lone protocol or ACK error) and for non-error frames.
// Precedence when several bits are set: BusOff > Restarted > passive > warning > active.
std::optional<BusEvent> bus_event_from_error_frame(const CanFrame& f);
// The error frame a Linux CAN driver emits for `e` (used by the UDP peer/simulator to inject).
CanFrame error_frame_for(BusEvent e);
// The state the bus is in after `e` (Restarted means error-active again).
BusState bus_state_after(BusEvent e);

}  // namespace cahsor::bridge
