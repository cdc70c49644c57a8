#pragma once
// SocketCanPort: Linux raw CAN socket (PF_CAN/SOCK_RAW/CAN_RAW), the vehicle backend.
//
// - Non-blocking socket bound to one interface; CAN_RAW_FILTER from CanPortOptions::filters,
//   CAN_RAW_ERR_FILTER from CanPortOptions::error_mask (default BUSOFF | CRTL | RESTARTED).
// - CAN_RAW_LOOPBACK stays on (other sockets on this host see our frames, as candump expects) and
//   CAN_RAW_RECV_OWN_MSGS stays off (the kernel default): we never receive our own TX.
// - Timestamps: SO_TIMESTAMPNS gives the kernel's reception time, but in CLOCK_REALTIME. We
//   convert it to our CLOCK_MONOTONIC timebase by subtracting the age it has when we read it:
//     rx_mono = mono_now - (real_now - kernel_real).
//   This keeps the queueing delay (what matters for staleness) while staying immune to realtime
//   being wrong. A frame older than 1 s keeps its age (a backlog after a stall must look old,
//   never fresh) and is counted in counters().rx_old_stamps; a negative age (realtime stepped
//   back between reception and read) cannot be trusted: such a frame is stamped mono_now and
//   counted in counters().rx_untrusted_stamps.
// - SO_RXQ_OVFL: the kernel's per-socket drop counter arrives with every frame; its increase is
//   added to counters().dropped.
// - send(): ENOBUFS/EAGAIN -> WouldBlock; ENETDOWN/ENODEV/ENXIO -> InterfaceDown.
// On a kernel without AF_CAN (this development machine) the constructor throws CanPortError
// "socket(PF_CAN, SOCK_RAW, CAN_RAW): Address family not supported by protocol".

#include <time.h>

#include <cstdint>
#include <memory>
#include <string>

#include "cahsor/bridge/can/can_port.hpp"

namespace cahsor::bridge {

class SocketCanPort final : public CanPort {
 public:
  // Throws CanPortError.
  SocketCanPort(const SocketCanUri& uri, const CanPortOptions& options, std::string uri_text);
  ~SocketCanPort() override;

  SendResult send(const CanFrame& frame) override;
  std::optional<ReceivedFrame> receive(Duration timeout) override;
  int fd() const override { return fd_; }
  const std::string& uri() const override { return uri_text_; }
  CanPortCounters counters() const override;
  BusState bus_state() const override;
  std::optional<BusStateEvent> next_bus_event() override;
  int last_rx_error() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int fd_ = -1;
  std::string uri_text_;
};

// The conversion above, pure (unit-tested without AF_CAN).
enum class StampKind : std::uint8_t { kFresh, kOld, kUntrusted };
struct KernelStamp {
  MonoTime t{};
  StampKind kind = StampKind::kFresh;
};
KernelStamp kernel_to_monotonic(const timespec& kernel_real, const timespec& real_now,
                                MonoTime mono_now);

// True when this kernel can create a CAN_RAW socket (tests use it to decide on skipping).
bool socketcan_available();

}  // namespace cahsor::bridge
