#include "cahsor/bridge/can/socketcan_port.hpp"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "port_state.hpp"

namespace cahsor::bridge {

namespace {
[[noreturn]] void fail(const std::string& uri, const std::string& what) {
  throw CanPortError("can uri '" + uri + "': " + what);
}
[[noreturn]] void fail_errno(const std::string& uri, const std::string& call, int err) {
  fail(uri, call + ": " + detail::errno_text(err));
}

}  // namespace

KernelStamp kernel_to_monotonic(const timespec& kernel_real, const timespec& real_now,
                                MonoTime mono_now) {
  const std::int64_t age_ns = (std::int64_t{real_now.tv_sec} - kernel_real.tv_sec) * 1'000'000'000 +
                              (std::int64_t{real_now.tv_nsec} - kernel_real.tv_nsec);
  if (age_ns < 0) return {mono_now, StampKind::kUntrusted};  // realtime stepped back
  const StampKind kind = age_ns > 1'000'000'000 ? StampKind::kOld : StampKind::kFresh;
  return {mono_now - Duration{age_ns}, kind};
}

struct SocketCanPort::Impl {
  detail::PortState st;
  std::uint32_t last_ovfl = 0;
  bool ovfl_seen = false;
};

bool socketcan_available() {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

SocketCanPort::SocketCanPort(const SocketCanUri& uri, const CanPortOptions& options,
                             std::string uri_text)
    : impl_(std::make_unique<Impl>()), uri_text_(std::move(uri_text)) {
  fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd_ < 0) fail_errno(uri_text_, "socket(PF_CAN, SOCK_RAW, CAN_RAW)", errno);
  auto close_and_fail = [this](const std::string& call, int err) {
    ::close(fd_);
    fd_ = -1;
    fail_errno(uri_text_, call, err);
  };

  ifreq ifr{};
  std::strncpy(ifr.ifr_name, uri.interface.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) != 0) {
    close_and_fail("interface '" + uri.interface + "' (SIOCGIFINDEX)", errno);
  }

  if (!options.filters.empty()) {
    std::vector<can_filter> f(options.filters.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      f[i].can_id = options.filters[i].id;
      f[i].can_mask = options.filters[i].mask;
    }
    if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(),
                     static_cast<socklen_t>(f.size() * sizeof(can_filter))) != 0) {
      close_and_fail("setsockopt(CAN_RAW_FILTER)", errno);
    }
  }
  const can_err_mask_t err_mask = options.error_mask & CAN_ERR_MASK;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) != 0) {
    close_and_fail("setsockopt(CAN_RAW_ERR_FILTER)", errno);
  }
  const int on = 1;
  if (::setsockopt(fd_, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on) != 0) {
    close_and_fail("setsockopt(SO_TIMESTAMPNS)", errno);
  }
  if (::setsockopt(fd_, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) != 0) {
    close_and_fail("setsockopt(SO_RXQ_OVFL)", errno);
  }

  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    close_and_fail("bind to '" + uri.interface + "'", errno);
  }
}

SocketCanPort::~SocketCanPort() {
  if (fd_ >= 0) ::close(fd_);
}

SendResult SocketCanPort::send(const CanFrame& frame) {
  SendResult r;
  if (!frame.valid()) {
    r = {SendStatus::kError, EINVAL};
    impl_->st.count_send(r);
    return r;
  }
  can_frame cf{};
  cf.can_id = frame.can_id;
  cf.len = frame.dlc;
  std::memcpy(cf.data, frame.data.data(), sizeof cf.data);
  const ssize_t n = ::send(fd_, &cf, sizeof cf, MSG_DONTWAIT | MSG_NOSIGNAL);
  if (n < 0) {
    r = detail::send_failure(errno);
  } else if (n != static_cast<ssize_t>(sizeof cf)) {
    r = {SendStatus::kError, EMSGSIZE};
  }
  impl_->st.count_send(r);
  return r;
}

std::optional<ReceivedFrame> SocketCanPort::receive(Duration timeout) {
  Impl& m = *impl_;
  const MonoTime deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    can_frame cf{};
    iovec iov{&cf, sizeof cf};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n >= 0) {
      std::optional<timespec> kernel_ts;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) continue;
        if (c->cmsg_type == SCM_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
          timespec ts{};
          std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
          kernel_ts = ts;
        } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(std::uint32_t))) {
          std::uint32_t drops = 0;
          std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
          // The kernel reports the socket's running total; count what is new since last time.
          const std::uint32_t fresh = m.ovfl_seen ? drops - m.last_ovfl : drops;
          if (fresh != 0) m.st.dropped.fetch_add(fresh, std::memory_order_relaxed);
          m.last_ovfl = drops;
          m.ovfl_seen = true;
        }
      }
      if (n != static_cast<ssize_t>(sizeof cf) || (msg.msg_flags & MSG_TRUNC) != 0 ||
          cf.len > CAN_MAX_DLEN) {
        m.st.malformed.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      ReceivedFrame rx;
      rx.frame.can_id = cf.can_id;
      rx.frame.dlc = cf.len;
      std::memcpy(rx.frame.data.data(), cf.data, sizeof cf.data);
      // The realtime clock is read before the monotonic one: a preemption between the two reads
      // then makes the frame's age look shorter (its time later, still before this call
      // returns), never longer (a time before the frame was sent).
      timespec real_now{};
      if (kernel_ts) ::clock_gettime(CLOCK_REALTIME, &real_now);
      rx.rx_time = std::chrono::steady_clock::now();
      if (kernel_ts) {
        const KernelStamp k = kernel_to_monotonic(*kernel_ts, real_now, rx.rx_time);
        rx.rx_time = k.t;
        if (k.kind == StampKind::kOld) m.st.rx_old_stamps.fetch_add(1, std::memory_order_relaxed);
        if (k.kind == StampKind::kUntrusted)
          m.st.rx_untrusted_stamps.fetch_add(1, std::memory_order_relaxed);
      }
      m.st.count_rx(rx.frame, rx.rx_time);
      return rx;
    }
    const int err = errno;
    if (err == EINTR) continue;
    if (err != EAGAIN && err != EWOULDBLOCK) {
      m.st.rx_failed.fetch_add(1, std::memory_order_relaxed);
      m.st.last_rx_error.store(err, std::memory_order_relaxed);
      return std::nullopt;
    }
    if (!detail::wait_readable_until(fd_, deadline)) return std::nullopt;  // timed out
  }
}

CanPortCounters SocketCanPort::counters() const {
  return impl_->st.snapshot();
}
BusState SocketCanPort::bus_state() const {
  return impl_->st.bus_state();
}
std::optional<BusStateEvent> SocketCanPort::next_bus_event() {
  return impl_->st.pop_event();
}
int SocketCanPort::last_rx_error() const {
  return impl_->st.last_rx_error.load(std::memory_order_relaxed);
}

}  // namespace cahsor::bridge
