#pragma once
// CanPort: the only way the rest of cahsord touches a CAN bus. Two backends behind one string:
//   socketcan:IFACE                        raw CAN socket on IFACE (the vehicle)
//   udp:LOCAL_PORT:PEER_HOST:PEER_PORT     cannelloni UDP format v2 (simulator, bench bridge)
// Both deliver the same frames, the same error frames and the same bus-state events, and both pass
// the same contract test suite (test/can/).
//
// Threading: one thread may call send() while another calls receive(); counters() and
// bus_state() may be read from any thread. next_bus_event() belongs to the receiving thread.
// Nothing here allocates after open, on success paths.

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "cahsor/bridge/can/can_frame.hpp"
#include "cahsor/bridge/clock.hpp"

namespace cahsor::bridge {

enum class SendStatus : std::uint8_t {
  kOk,             // handed to the kernel
  kWouldBlock,     // queue full (EAGAIN/EWOULDBLOCK/ENOBUFS): nothing sent, try the next cycle
  kInterfaceDown,  // ENETDOWN/ENODEV/ENXIO (SocketCAN) or ECONNREFUSED/ENETUNREACH (UDP)
  kError,          // anything else, including a frame that is not valid()
};
const char* to_string(SendStatus s);

struct SendResult {
  SendStatus status = SendStatus::kOk;
  int error_number = 0;  // errno behind a non-Ok status (EINVAL for an invalid frame), else 0
  bool ok() const { return status == SendStatus::kOk; }
  std::string message() const;  // "would-block: Resource temporarily unavailable" etc.
};

// The status a failed send()/write() errno maps to, the same for every backend:
// EAGAIN/EWOULDBLOCK/ENOBUFS -> WouldBlock; ENETDOWN/ENODEV/ENXIO/ENETUNREACH/EHOSTUNREACH/
// ECONNREFUSED -> InterfaceDown; anything else -> Error.
SendResult send_result_from_errno(int err);

// Monotonic counters since open. Thread-safe snapshot.
struct CanPortCounters {
  std::uint64_t rx_frames = 0;        // frames returned by receive(), error frames included
  std::uint64_t rx_error_frames = 0;  // of which error frames
  std::uint64_t tx_frames = 0;        // send() == Ok
  std::uint64_t tx_would_block = 0;
  std::uint64_t tx_failed = 0;            // InterfaceDown + Error
  std::uint64_t rx_failed = 0;            // receive-side socket errors (see last_rx_error())
  std::uint64_t malformed = 0;            // datagrams/frames rejected as malformed (UDP)
  std::uint64_t dropped = 0;              // frames lost before us: SO_RXQ_OVFL, CAN FD in UDP
  std::uint64_t sequence_gaps = 0;        // UDP: frames' datagrams missing by sequence number
  std::uint64_t filtered = 0;             // UDP: frames removed by the receive filters
  std::uint64_t rx_old_stamps = 0;        // SocketCAN: frames over 1 s old when read (kept old)
  std::uint64_t rx_untrusted_stamps = 0;  // SocketCAN: kernel stamp ahead of realtime (now used)
  std::uint64_t bus_off = 0;              // bus-state events seen, by kind
  std::uint64_t error_passive = 0;
  std::uint64_t error_warning = 0;
  std::uint64_t restarted = 0;
};

struct BusStateEvent {
  BusEvent event;
  MonoTime time;  // reception time of the error frame that reported it
};

// A receive filter with struct can_filter semantics: a frame passes when
// (frame.can_id & mask) == (id & mask). `id`/`mask` include the flag bits. Error frames are
// controlled by CanPortOptions::error_mask, not by filters.
struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
  static CanFilter standard(std::uint32_t id11) {
    return {id11 & kCanSffMask, kCanSffMask | kCanEffFlag | kCanRtrFlag};
  }
};

struct CanPortOptions {
  // Empty: receive every frame. Otherwise a frame passes if any filter matches.
  std::vector<CanFilter> filters;
  // Error classes to receive (CAN_RAW_ERR_FILTER); 0 disables error frames.
  std::uint32_t error_mask = kCanErrBusOff | kCanErrCrtl | kCanErrRestarted;
  // UDP: address to bind. Loopback by default; anything else must be asked for explicitly.
  std::string udp_bind_host = "127.0.0.1";
  // UDP: allow a peer outside 127.0.0.0/8 (bench bridge to a cannelloni host). Off by default.
  bool udp_allow_remote = false;
};

class CanPort {
 public:
  virtual ~CanPort() = default;
  CanPort() = default;
  CanPort(const CanPort&) = delete;
  CanPort& operator=(const CanPort&) = delete;

  // Never blocks. A frame that is not valid() is refused with Error/EINVAL and never sent.
  virtual SendResult send(const CanFrame& frame) = 0;

  // The next frame, waiting at most `timeout` (zero: just look). Error frames are returned too
  // (frame.is_error()) and additionally update bus_state() and the event queue. Returns nullopt
  // on timeout or on a socket error (then counters().rx_failed grows, last_rx_error() says why).
  // rx_time is CLOCK_MONOTONIC at reception (see each backend for how it is taken).
  // One readable fd may carry several frames (UDP): after poll() says readable, call
  // receive(Duration::zero()) until it returns nullopt.
  virtual std::optional<ReceivedFrame> receive(Duration timeout) = 0;

  // For poll/epoll (POLLIN). Owned by the port.
  virtual int fd() const = 0;

  // The uri it was opened with, e.g. "udp:20001:127.0.0.1:20000".
  virtual const std::string& uri() const = 0;

  virtual CanPortCounters counters() const = 0;
  virtual BusState bus_state() const = 0;
  // Oldest unread bus-state event (bounded queue of 64; when full the oldest is dropped).
  virtual std::optional<BusStateEvent> next_bus_event() = 0;
  // errno of the last failed receive, 0 if none.
  virtual int last_rx_error() const = 0;
};

// Thrown by open_can_port / parse_can_uri. what() names the uri and the part that is wrong, e.g.
// "can uri 'udp:70000:127.0.0.1:1': LOCAL_PORT '70000' is not a port number (0..65535)".
class CanPortError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SocketCanUri {
  std::string interface;  // "can0"; 1..15 characters (IFNAMSIZ-1)
};
struct UdpCanUri {
  std::uint16_t local_port = 0;  // 0: ephemeral (see UdpCanPort::local_port())
  std::string peer_host;         // dotted IPv4 or "localhost"
  std::uint16_t peer_port = 0;   // 1..65535
};
struct CanUri {
  enum class Kind : std::uint8_t { kSocketCan, kUdp } kind = Kind::kSocketCan;
  SocketCanUri socketcan;
  UdpCanUri udp;
};

// Pure parser for the strings above; throws CanPortError.
CanUri parse_can_uri(std::string_view uri);

// Opens the backend the uri names; throws CanPortError naming what failed (the uri part, or the
// system call and errno, e.g. "socket(AF_CAN): Address family not supported by protocol").
std::unique_ptr<CanPort> open_can_port(std::string_view uri, const CanPortOptions& options = {});

}  // namespace cahsor::bridge
