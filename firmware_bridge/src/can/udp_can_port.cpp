#include "cahsor/bridge/can/udp_can_port.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "port_state.hpp"

namespace cahsor::bridge {

namespace {
// Every classic frame takes at least 5 bytes, so a maximal UDP payload never holds more.
constexpr std::size_t kMaxUdpPayload = 65507;
constexpr std::size_t kMaxFramesPerDatagram =
    (kMaxUdpPayload - kCannelloniHeaderSize) / kCannelloniFrameBaseSize;

bool parse_ipv4(const std::string& host, in_addr* out) {
  const std::string h = (host == "localhost") ? std::string("127.0.0.1") : host;
  return inet_pton(AF_INET, h.c_str(), out) == 1;
}
bool is_loopback(in_addr a) {
  return (ntohl(a.s_addr) >> 24) == 127;
}

[[noreturn]] void fail(const std::string& uri, const std::string& what) {
  throw CanPortError("can uri '" + uri + "': " + what);
}
[[noreturn]] void fail_errno(const std::string& uri, const std::string& call, int err) {
  fail(uri, call + ": " + detail::errno_text(err));
}
}  // namespace

struct UdpCanPort::Impl {
  CanPortOptions options;
  detail::PortState st;
  std::uint8_t tx_seq = 0;
  std::vector<CanFrame> pending = std::vector<CanFrame>(kMaxFramesPerDatagram);
  std::size_t pending_count = 0;
  std::size_t pending_next = 0;
  MonoTime pending_time{};
  CannelloniSequence rx_seq;
  std::vector<std::uint8_t> rx_buf = std::vector<std::uint8_t>(kMaxUdpPayload + 1);

  bool passes(const CanFrame& f) const {
    if (f.is_error()) return (f.can_id & kCanErrMask & options.error_mask) != 0;
    if (options.filters.empty()) return true;
    for (const CanFilter& flt : options.filters) {
      if ((f.can_id & flt.mask) == (flt.id & flt.mask)) return true;
    }
    return false;
  }
};

UdpCanPort::UdpCanPort(const UdpCanUri& uri, const CanPortOptions& options, std::string uri_text)
    : impl_(std::make_unique<Impl>()), uri_text_(std::move(uri_text)) {
  impl_->options = options;
  in_addr bind_addr{};
  in_addr peer_addr{};
  if (!parse_ipv4(options.udp_bind_host, &bind_addr)) {
    fail(uri_text_, "bind host '" + options.udp_bind_host + "' is not a dotted IPv4 address");
  }
  if (!parse_ipv4(uri.peer_host, &peer_addr)) {
    fail(uri_text_, "PEER_HOST '" + uri.peer_host + "' is not a dotted IPv4 address or localhost");
  }
  if (!options.udp_allow_remote) {
    if (!is_loopback(bind_addr)) {
      fail(uri_text_, "bind host '" + options.udp_bind_host +
                          "' is not loopback (set udp_allow_remote to bind elsewhere)");
    }
    if (!is_loopback(peer_addr)) {
      fail(uri_text_, "PEER_HOST '" + uri.peer_host +
                          "' is not loopback (set udp_allow_remote for a remote bridge)");
    }
  }
  if (uri.peer_port == 0) fail(uri_text_, "PEER_PORT 0 is not a port to send to");

  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) fail_errno(uri_text_, "socket(AF_INET, SOCK_DGRAM)", errno);
  // Room for bursts (the simulator sends a 20 ms cycle of frames at once): best effort, the
  // kernel caps it at net.core.rmem_max.
  const int rcvbuf = 1 << 20;
  ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr = bind_addr;
  local.sin_port = htons(uri.local_port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    fail_errno(
        uri_text_,
        "bind " + options.udp_bind_host + ":" + std::to_string(uri.local_port) + " (LOCAL_PORT)",
        err);
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  local_port_ = ntohs(bound.sin_port);

  sockaddr_in peer{};
  peer.sin_family = AF_INET;
  peer.sin_addr = peer_addr;
  peer.sin_port = htons(uri.peer_port);
  if (::connect(fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    fail_errno(uri_text_, "connect " + uri.peer_host + ":" + std::to_string(uri.peer_port), err);
  }
}

UdpCanPort::~UdpCanPort() {
  if (fd_ >= 0) ::close(fd_);
}

SendResult UdpCanPort::send(const CanFrame& frame) {
  Impl& m = *impl_;
  SendResult r;
  if (!frame.valid()) {
    r = {SendStatus::kError, EINVAL};
    m.st.count_send(r);
    return r;
  }
  std::array<std::uint8_t, kCannelloniHeaderSize + kCannelloniMaxFrameSize> buf{};
  const std::size_t n = cannelloni_encode(std::span<const CanFrame>(&frame, 1), m.tx_seq, buf);
  const ssize_t sent = ::send(fd_, buf.data(), n, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (sent == static_cast<ssize_t>(n)) {
    ++m.tx_seq;  // one sequence number per datagram actually sent
  } else if (sent < 0) {
    r = detail::send_failure(errno);
  } else {
    r = {SendStatus::kError, EMSGSIZE};
  }
  m.st.count_send(r);
  return r;
}

std::optional<ReceivedFrame> UdpCanPort::receive(Duration timeout) {
  Impl& m = *impl_;
  const MonoTime deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    while (m.pending_next < m.pending_count) {
      const CanFrame& f = m.pending[m.pending_next++];
      if (!m.passes(f)) {
        m.st.filtered.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      m.st.count_rx(f, m.pending_time);
      return ReceivedFrame{f, m.pending_time};
    }
    const ssize_t n = ::recv(fd_, m.rx_buf.data(), m.rx_buf.size(), MSG_DONTWAIT | MSG_TRUNC);
    if (n >= 0) {
      const MonoTime t = std::chrono::steady_clock::now();
      if (static_cast<std::size_t>(n) > kMaxUdpPayload) {
        m.st.malformed.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      const auto res = cannelloni_decode(
          std::span<const std::uint8_t>(m.rx_buf.data(), static_cast<std::size_t>(n)),
          std::span<CanFrame>(m.pending));
      if (!res.ok) {
        m.st.malformed.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      const auto step = m.rx_seq.observe(res.seq_no);
      if (step.gap != 0) m.st.sequence_gaps.fetch_add(step.gap, std::memory_order_relaxed);
      if (res.fd_frames_skipped != 0) {
        m.st.dropped.fetch_add(res.fd_frames_skipped, std::memory_order_relaxed);
      }
      m.pending_count = res.frame_count;
      m.pending_next = 0;
      m.pending_time = t;
      continue;
    }
    const int err = errno;
    if (err == EINTR) continue;
    if (err == ECONNREFUSED) {
      // The peer is not listening (yet): an ICMP error queued by an earlier send. Not a receive
      // failure; remember it and keep waiting.
      m.st.last_rx_error.store(err, std::memory_order_relaxed);
    } else if (err != EAGAIN && err != EWOULDBLOCK) {
      m.st.rx_failed.fetch_add(1, std::memory_order_relaxed);
      m.st.last_rx_error.store(err, std::memory_order_relaxed);
      return std::nullopt;
    }
    if (!detail::wait_readable_until(fd_, deadline)) return std::nullopt;  // timed out
  }
}

CanPortCounters UdpCanPort::counters() const {
  return impl_->st.snapshot();
}
BusState UdpCanPort::bus_state() const {
  return impl_->st.bus_state();
}
std::optional<BusStateEvent> UdpCanPort::next_bus_event() {
  return impl_->st.pop_event();
}
int UdpCanPort::last_rx_error() const {
  return impl_->st.last_rx_error.load(std::memory_order_relaxed);
}

}  // namespace cahsor::bridge
