#pragma once
// Bookkeeping every CanPort backend shares: atomic counters, the bus state and the bounded queue
// of bus-state events. Private to src/can.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

#include "cahsor/bridge/can/can_port.hpp"

namespace cahsor::bridge::detail {

class PortState {
 public:
  std::atomic<std::uint64_t> rx_frames{0};
  std::atomic<std::uint64_t> rx_error_frames{0};
  std::atomic<std::uint64_t> tx_frames{0};
  std::atomic<std::uint64_t> tx_would_block{0};
  std::atomic<std::uint64_t> tx_failed{0};
  std::atomic<std::uint64_t> rx_failed{0};
  std::atomic<std::uint64_t> malformed{0};
  std::atomic<std::uint64_t> dropped{0};
  std::atomic<std::uint64_t> sequence_gaps{0};
  std::atomic<std::uint64_t> filtered{0};
  std::atomic<std::uint64_t> rx_old_stamps{0};
  std::atomic<std::uint64_t> rx_untrusted_stamps{0};
  std::atomic<int> last_rx_error{0};

  CanPortCounters snapshot() const;
  BusState bus_state() const { return state_.load(std::memory_order_acquire); }

  // Called by the receiving thread for every frame it hands out.
  void count_rx(const CanFrame& f, MonoTime t);
  void count_send(const SendResult& r);
  std::optional<BusStateEvent> pop_event();

 private:
  void push_event(BusEvent e, MonoTime t);

  std::atomic<BusState> state_{BusState::kErrorActive};
  std::atomic<std::uint64_t> bus_off_{0};
  std::atomic<std::uint64_t> error_passive_{0};
  std::atomic<std::uint64_t> error_warning_{0};
  std::atomic<std::uint64_t> restarted_{0};
  static constexpr std::size_t kEventCapacity = 64;
  std::array<BusStateEvent, kEventCapacity> events_{};
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

// Maps errno of a failed send to our status (shared by both backends).
SendResult send_failure(int err);

// strerror() is not thread-safe; this is.
std::string errno_text(int err);

// Waits until fd is readable or the deadline passes (false then). A signal returns true early, so
// the caller simply tries its non-blocking read again.
bool wait_readable_until(int fd, std::chrono::steady_clock::time_point deadline);

}  // namespace cahsor::bridge::detail
