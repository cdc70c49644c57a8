#include "cahsor/bridge/can/can_frame.hpp"

#include <linux/can.h>
#include <linux/can/error.h>

#include <algorithm>
#include <cstring>

namespace cahsor::bridge {

// Our constants must be the kernel's, bit for bit.
static_assert(kCanEffFlag == CAN_EFF_FLAG && kCanRtrFlag == CAN_RTR_FLAG &&
              kCanErrFlag == CAN_ERR_FLAG);
static_assert(kCanSffMask == CAN_SFF_MASK && kCanEffMask == CAN_EFF_MASK &&
              kCanErrMask == CAN_ERR_MASK);
static_assert(kCanMaxDlc == CAN_MAX_DLEN);
static_assert(kCanErrTxTimeout == CAN_ERR_TX_TIMEOUT && kCanErrLostArb == CAN_ERR_LOSTARB &&
              kCanErrCrtl == CAN_ERR_CRTL && kCanErrProt == CAN_ERR_PROT &&
              kCanErrTrx == CAN_ERR_TRX && kCanErrAck == CAN_ERR_ACK &&
              kCanErrBusOff == CAN_ERR_BUSOFF && kCanErrBusError == CAN_ERR_BUSERROR &&
              kCanErrRestarted == CAN_ERR_RESTARTED && kCanErrDlc == CAN_ERR_DLC);
static_assert(kCanErrCrtlRxOverflow == CAN_ERR_CRTL_RX_OVERFLOW &&
              kCanErrCrtlTxOverflow == CAN_ERR_CRTL_TX_OVERFLOW &&
              kCanErrCrtlRxWarning == CAN_ERR_CRTL_RX_WARNING &&
              kCanErrCrtlTxWarning == CAN_ERR_CRTL_TX_WARNING &&
              kCanErrCrtlRxPassive == CAN_ERR_CRTL_RX_PASSIVE &&
              kCanErrCrtlTxPassive == CAN_ERR_CRTL_TX_PASSIVE &&
              kCanErrCrtlActive == CAN_ERR_CRTL_ACTIVE);
static_assert(sizeof(can_frame) == 16);

namespace {
CanFrame make_data(std::uint32_t can_id, std::span<const std::uint8_t> payload) {
  CanFrame f;
  f.can_id = can_id;
  f.dlc = static_cast<std::uint8_t>(std::min<std::size_t>(payload.size(), kCanMaxDlc));
  std::copy_n(payload.begin(), f.dlc, f.data.begin());
  return f;
}
}  // namespace

CanFrame CanFrame::standard(std::uint32_t id, std::span<const std::uint8_t> payload) {
  return make_data(id & kCanSffMask, payload);
}

CanFrame CanFrame::extended(std::uint32_t id, std::span<const std::uint8_t> payload) {
  return make_data((id & kCanEffMask) | kCanEffFlag, payload);
}

CanFrame CanFrame::remote(std::uint32_t id, std::uint8_t dlc, bool extended) {
  CanFrame f;
  f.can_id = (extended ? ((id & kCanEffMask) | kCanEffFlag) : (id & kCanSffMask)) | kCanRtrFlag;
  f.dlc = std::min(dlc, kCanMaxDlc);
  return f;
}

CanFrame CanFrame::error(std::uint32_t error_class, std::array<std::uint8_t, 8> err_data) {
  CanFrame f;
  f.can_id = (error_class & kCanErrMask) | kCanErrFlag;
  f.dlc = kCanErrDlc;
  f.data = err_data;
  return f;
}

bool CanFrame::valid() const {
  if (dlc > kCanMaxDlc) return false;
  if (is_error()) return true;  // error class bits may use all 29 bits
  if (!is_extended() && (can_id & kCanEffMask & ~kCanSffMask) != 0) return false;
  return true;
}

bool operator==(const CanFrame& a, const CanFrame& b) {
  if (a.can_id != b.can_id || a.dlc != b.dlc) return false;
  const auto pa = a.payload();
  const auto pb = b.payload();
  return std::equal(pa.begin(), pa.end(), pb.begin(), pb.end());
}

const char* to_string(BusState s) {
  switch (s) {
    case BusState::kErrorActive:
      return "error_active";
    case BusState::kErrorWarning:
      return "error_warning";
    case BusState::kErrorPassive:
      return "error_passive";
    case BusState::kBusOff:
      return "bus_off";
  }
  return "unknown";
}

const char* to_string(BusEvent e) {
  switch (e) {
    case BusEvent::kErrorActive:
      return "error_active";
    case BusEvent::kErrorWarning:
      return "error_warning";
    case BusEvent::kErrorPassive:
      return "error_passive";
    case BusEvent::kBusOff:
      return "bus_off";
    case BusEvent::kRestarted:
      return "restarted";
  }
  return "unknown";
}

std::optional<BusEvent> bus_event_from_error_frame(const CanFrame& f) {
  if (!f.is_error()) return std::nullopt;
  const std::uint32_t cls = f.can_id & kCanErrMask;
  if ((cls & kCanErrBusOff) != 0) return BusEvent::kBusOff;
  if ((cls & kCanErrRestarted) != 0) return BusEvent::kRestarted;
  if ((cls & kCanErrCrtl) != 0 && f.dlc >= 2) {
    const std::uint8_t d1 = f.data[1];
    if ((d1 & (kCanErrCrtlRxPassive | kCanErrCrtlTxPassive)) != 0) return BusEvent::kErrorPassive;
    if ((d1 & (kCanErrCrtlRxWarning | kCanErrCrtlTxWarning)) != 0) return BusEvent::kErrorWarning;
    if ((d1 & kCanErrCrtlActive) != 0) return BusEvent::kErrorActive;
  }
  return std::nullopt;
}

CanFrame error_frame_for(BusEvent e) {
  std::array<std::uint8_t, 8> d{};
  switch (e) {
    case BusEvent::kBusOff:
      return CanFrame::error(kCanErrBusOff, d);
    case BusEvent::kRestarted:
      return CanFrame::error(kCanErrRestarted, d);
    case BusEvent::kErrorPassive:
      d[1] = kCanErrCrtlRxPassive | kCanErrCrtlTxPassive;
      return CanFrame::error(kCanErrCrtl, d);
    case BusEvent::kErrorWarning:
      d[1] = kCanErrCrtlRxWarning | kCanErrCrtlTxWarning;
      return CanFrame::error(kCanErrCrtl, d);
    case BusEvent::kErrorActive:
      d[1] = kCanErrCrtlActive;
      return CanFrame::error(kCanErrCrtl, d);
  }
  return CanFrame::error(0, d);
}

BusState bus_state_after(BusEvent e) {
  switch (e) {
    case BusEvent::kBusOff:
      return BusState::kBusOff;
    case BusEvent::kErrorPassive:
      return BusState::kErrorPassive;
    case BusEvent::kErrorWarning:
      return BusState::kErrorWarning;
    case BusEvent::kErrorActive:
    case BusEvent::kRestarted:
      return BusState::kErrorActive;
  }
  return BusState::kErrorActive;
}

}  // namespace cahsor::bridge
