#pragma once
// An in-memory CanPort for unit tests (ros2_control's mock hardware): frames a test injects come
// out of receive() in order, never waiting; every frame send() accepts is recorded; the test sets
// what send() answers and the bus state. Single-threaded use.

#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "cahsor/bridge/can/can_port.hpp"

namespace cahsor::test {

class FakeCanPort final : public bridge::CanPort {
 public:
  // ---- the test's side ----
  void inject(const bridge::CanFrame& f, MonoTime t) { rx_.push_back({f, t}); }
  void inject_event(bridge::BusEvent e, MonoTime t) { events_.push_back({e, t}); }
  bridge::SendStatus answer = bridge::SendStatus::kOk;  // what send() returns next
  bridge::BusState state = bridge::BusState::kErrorActive;
  std::vector<bridge::CanFrame> sent;  // frames send() accepted, in order

  // ---- CanPort ----
  bridge::SendResult send(const bridge::CanFrame& f) override {
    bridge::SendResult r;
    r.status = answer;
    if (answer == bridge::SendStatus::kOk) {
      sent.push_back(f);
      ++counters_.tx_frames;
    } else if (answer == bridge::SendStatus::kWouldBlock) {
      ++counters_.tx_would_block;
    } else {
      ++counters_.tx_failed;
    }
    return r;
  }
  std::optional<bridge::ReceivedFrame> receive(Duration) override {
    if (rx_.empty()) return std::nullopt;
    bridge::ReceivedFrame r = rx_.front();
    rx_.pop_front();
    ++counters_.rx_frames;
    return r;
  }
  int fd() const override { return -1; }
  const std::string& uri() const override { return uri_; }
  bridge::CanPortCounters counters() const override { return counters_; }
  bridge::BusState bus_state() const override { return state; }
  std::optional<bridge::BusStateEvent> next_bus_event() override {
    if (events_.empty()) return std::nullopt;
    const bridge::BusStateEvent e = events_.front();
    events_.pop_front();
    return e;
  }
  int last_rx_error() const override { return 0; }

 private:
  std::deque<bridge::ReceivedFrame> rx_;
  std::deque<bridge::BusStateEvent> events_;
  bridge::CanPortCounters counters_{};
  std::string uri_ = "fake:";
};

}  // namespace cahsor::test
