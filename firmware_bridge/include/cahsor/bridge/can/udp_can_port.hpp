#pragma once
// UdpCanPort: CAN frames over UDP in cannelloni's UDP format version 2 (see cannelloni.hpp), so a
// stock cannelloni bridges a real bus to us and the HIL simulator speaks the same bytes. Bench:
//   bench host (has can0):  cannelloni -I can0 -R <daemon ip> -r <LOCAL_PORT> -l <PEER_PORT> -t
//   1000 daemon:                 udp:LOCAL_PORT:<bench ip>:PEER_PORT, udp_allow_remote,
//   udp_bind_host
// (-t 1000: flush every 1 ms; cannelloni's default 100 ms aggregation would delay 0x111.)
//
// - Binds CanPortOptions::udp_bind_host (127.0.0.1 by default); refuses a non-loopback peer
//   unless udp_allow_remote. The socket is connect()ed to the peer, so the kernel discards
//   datagrams from any other address, and an ICMP port-unreachable from a vanished peer surfaces
//   as InterfaceDown (ECONNREFUSED) on a later send().
// - One thread may call send() while another calls receive() (not two senders at once).
// - send(): one frame per datagram (latency over throughput; cannelloni accepts any count).
// - receive(): several frames per datagram; all of a datagram or none (see cannelloni.hpp).
//   rx_time is CLOCK_MONOTONIC read right after recv() returns the datagram: UDP kernel
//   timestamps are CLOCK_REALTIME and on loopback add nothing worth a clock conversion.
// - Error frames travel like any other frame (the format carries the ERR flag), so the simulator
//   can inject bus-off/error-passive. A stock cannelloni forwards only what its CAN socket
//   receives: the canthread.cpp read (2017) sets no CAN_RAW_ERR_FILTER, so it forwards no error
//   frames; later versions subscribe to them for their own bus handling (not checked whether they
//   forward them). Over a cannelloni bridge, rely on the daemon's vehicle feedback timeouts
//   (vehicle.motion_feedback_timeout_ms, vehicle.system_feedback_timeout_ms) for a dead bus.
// - Sequence numbers: ours count up per datagram; gaps in the peer's are counted.

#include <cstdint>
#include <memory>
#include <string>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/can/cannelloni.hpp"

namespace cahsor::bridge {

class UdpCanPort final : public CanPort {
 public:
  // Throws CanPortError.
  UdpCanPort(const UdpCanUri& uri, const CanPortOptions& options, std::string uri_text);
  ~UdpCanPort() override;

  SendResult send(const CanFrame& frame) override;
  std::optional<ReceivedFrame> receive(Duration timeout) override;
  int fd() const override { return fd_; }
  const std::string& uri() const override { return uri_text_; }
  CanPortCounters counters() const override;
  BusState bus_state() const override;
  std::optional<BusStateEvent> next_bus_event() override;
  int last_rx_error() const override;

  // The bound port (useful with LOCAL_PORT 0).
  std::uint16_t local_port() const { return local_port_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int fd_ = -1;
  std::string uri_text_;
  std::uint16_t local_port_ = 0;
};

}  // namespace cahsor::bridge
