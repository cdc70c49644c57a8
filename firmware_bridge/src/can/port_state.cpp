#include "port_state.hpp"

#include <poll.h>

#include <cerrno>
#include <cstring>
#include <string>

namespace cahsor::bridge {

const char* to_string(SendStatus s) {
  switch (s) {
    case SendStatus::kOk:
      return "ok";
    case SendStatus::kWouldBlock:
      return "would-block";
    case SendStatus::kInterfaceDown:
      return "interface-down";
    case SendStatus::kError:
      return "error";
  }
  return "unknown";
}

std::string SendResult::message() const {
  std::string m = to_string(status);
  if (error_number != 0) {
    m += ": ";
    m += detail::errno_text(error_number);
  }
  return m;
}

namespace detail {

namespace {
std::uint64_t ld(const std::atomic<std::uint64_t>& a) {
  return a.load(std::memory_order_relaxed);
}
}  // namespace

CanPortCounters PortState::snapshot() const {
  CanPortCounters c;
  c.rx_frames = ld(rx_frames);
  c.rx_error_frames = ld(rx_error_frames);
  c.tx_frames = ld(tx_frames);
  c.tx_would_block = ld(tx_would_block);
  c.tx_failed = ld(tx_failed);
  c.rx_failed = ld(rx_failed);
  c.malformed = ld(malformed);
  c.dropped = ld(dropped);
  c.sequence_gaps = ld(sequence_gaps);
  c.filtered = ld(filtered);
  c.rx_old_stamps = ld(rx_old_stamps);
  c.rx_untrusted_stamps = ld(rx_untrusted_stamps);
  c.bus_off = ld(bus_off_);
  c.error_passive = ld(error_passive_);
  c.error_warning = ld(error_warning_);
  c.restarted = ld(restarted_);
  return c;
}

void PortState::count_rx(const CanFrame& f, MonoTime t) {
  rx_frames.fetch_add(1, std::memory_order_relaxed);
  if (!f.is_error()) return;
  rx_error_frames.fetch_add(1, std::memory_order_relaxed);
  const auto ev = bus_event_from_error_frame(f);
  if (!ev) return;
  switch (*ev) {
    case BusEvent::kBusOff:
      bus_off_.fetch_add(1, std::memory_order_relaxed);
      break;
    case BusEvent::kErrorPassive:
      error_passive_.fetch_add(1, std::memory_order_relaxed);
      break;
    case BusEvent::kErrorWarning:
      error_warning_.fetch_add(1, std::memory_order_relaxed);
      break;
    case BusEvent::kRestarted:
      restarted_.fetch_add(1, std::memory_order_relaxed);
      break;
    case BusEvent::kErrorActive:
      break;
  }
  state_.store(bus_state_after(*ev), std::memory_order_release);
  push_event(*ev, t);
}

void PortState::count_send(const SendResult& r) {
  switch (r.status) {
    case SendStatus::kOk:
      tx_frames.fetch_add(1, std::memory_order_relaxed);
      break;
    case SendStatus::kWouldBlock:
      tx_would_block.fetch_add(1, std::memory_order_relaxed);
      break;
    case SendStatus::kInterfaceDown:
    case SendStatus::kError:
      tx_failed.fetch_add(1, std::memory_order_relaxed);
      break;
  }
}

void PortState::push_event(BusEvent e, MonoTime t) {
  if (size_ == kEventCapacity) {  // keep the newest: the current state matters most
    head_ = (head_ + 1) % kEventCapacity;
    --size_;
  }
  events_[(head_ + size_) % kEventCapacity] = BusStateEvent{e, t};
  ++size_;
}

std::optional<BusStateEvent> PortState::pop_event() {
  if (size_ == 0) return std::nullopt;
  const BusStateEvent e = events_[head_];
  head_ = (head_ + 1) % kEventCapacity;
  --size_;
  return e;
}

bool wait_readable_until(int fd, std::chrono::steady_clock::time_point deadline) {
  const auto now = std::chrono::steady_clock::now();
  if (now >= deadline) return false;
  const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - now);
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(left.count() / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(left.count() % 1'000'000'000);
  pollfd p{fd, POLLIN, 0};
  return ::ppoll(&p, 1, &ts, nullptr) != 0;
}

std::string errno_text(int err) {
  char buf[128];
  // GNU strerror_r: returns a pointer to the text (in buf or a static string).
  return ::strerror_r(err, buf, sizeof buf);
}

SendResult send_failure(int err) {
  switch (err) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
    case ENOBUFS:
      return {SendStatus::kWouldBlock, err};
    case ENETDOWN:
    case ENODEV:
    case ENXIO:
    case ENETUNREACH:
    case EHOSTUNREACH:
    case ECONNREFUSED:
      return {SendStatus::kInterfaceDown, err};
    default:
      return {SendStatus::kError, err};
  }
}

}  // namespace detail

SendResult send_result_from_errno(int err) {
  return detail::send_failure(err);
}

}  // namespace cahsor::bridge
