// CanFrame semantics (linux/can.h) and the error-frame -> bus-state mapping.
#include <catch2/catch.hpp>

#include "cahsor/bridge/can/can_frame.hpp"
#include "cahsor/bridge/can/can_port.hpp"

#include <cerrno>

using namespace cahsor::bridge;

TEST_CASE("standard and extended ids", "[frame]") {
  const std::uint8_t d[] = {1, 2, 3};
  const CanFrame s = CanFrame::standard(0x7FF, d);
  CHECK(s.can_id == 0x7FF);
  CHECK(s.id() == 0x7FF);
  CHECK_FALSE(s.is_extended());
  CHECK(s.dlc == 3);
  CHECK(s.valid());
  const CanFrame e = CanFrame::extended(0x1FFFFFFF, d);
  CHECK(e.can_id == (0x1FFFFFFFU | kCanEffFlag));
  CHECK(e.id() == 0x1FFFFFFF);
  CHECK(e.is_extended());
  CHECK(e.valid());
  // Out-of-range arguments are masked, never produce an invalid frame.
  CHECK(CanFrame::standard(0x800).id() == 0);
  const std::uint8_t nine[9] = {};
  CHECK(CanFrame::standard(1, nine).dlc == 8);
}

TEST_CASE("valid() rejects what the kernel rejects", "[frame]") {
  CanFrame f;
  f.can_id = 0x800;  // 12 bits without EFF
  CHECK_FALSE(f.valid());
  f.can_id = 0x123;
  f.dlc = 9;
  CHECK_FALSE(f.valid());
  f.dlc = 8;
  CHECK(f.valid());
  CHECK(CanFrame::error(kCanErrBusOff).valid());
}

TEST_CASE("RTR frames carry a DLC but no payload", "[frame]") {
  const CanFrame r = CanFrame::remote(0x123, 4);
  CHECK(r.is_rtr());
  CHECK(r.dlc == 4);
  CHECK(r.payload().empty());
  CHECK(r.id() == 0x123);
  CHECK(CanFrame::remote(0x123, 12).dlc == 8);
  CHECK(CanFrame::remote(0x12345, 0, true).can_id == (0x12345U | kCanEffFlag | kCanRtrFlag));
}

TEST_CASE("equality ignores bytes past the DLC and RTR data", "[frame]") {
  CanFrame a = CanFrame::standard(0x10, std::array<std::uint8_t, 2>{1, 2});
  CanFrame b = a;
  b.data[5] = 0xAA;
  CHECK(a == b);
  b.data[1] = 3;
  CHECK_FALSE(a == b);
  CanFrame r1 = CanFrame::remote(0x10, 2);
  CanFrame r2 = r1;
  r2.data[0] = 9;
  CHECK(r1 == r2);
  CHECK_FALSE(r1 == a);
  b = a;
  b.dlc = 1;
  CHECK_FALSE(a == b);
}

TEST_CASE("error frames map to bus-state events", "[frame][bus]") {
  for (const BusEvent e : {BusEvent::kErrorActive, BusEvent::kErrorWarning, BusEvent::kErrorPassive,
                           BusEvent::kBusOff, BusEvent::kRestarted}) {
    const CanFrame f = error_frame_for(e);
    CHECK(f.is_error());
    CHECK(f.dlc == 8);
    REQUIRE(bus_event_from_error_frame(f).has_value());
    CHECK(*bus_event_from_error_frame(f) == e);
  }
  CHECK(bus_state_after(BusEvent::kBusOff) == BusState::kBusOff);
  CHECK(bus_state_after(BusEvent::kRestarted) == BusState::kErrorActive);
  CHECK(bus_state_after(BusEvent::kErrorPassive) == BusState::kErrorPassive);
  // Only TX passive set: still passive; only RX warning: warning.
  std::array<std::uint8_t, 8> d{};
  d[1] = kCanErrCrtlTxPassive;
  CHECK(*bus_event_from_error_frame(CanFrame::error(kCanErrCrtl, d)) == BusEvent::kErrorPassive);
  d[1] = kCanErrCrtlRxWarning;
  CHECK(*bus_event_from_error_frame(CanFrame::error(kCanErrCrtl, d)) == BusEvent::kErrorWarning);
  // Overflow alone says nothing about the state; nor does an ACK error, nor a data frame.
  d[1] = kCanErrCrtlRxOverflow;
  CHECK_FALSE(bus_event_from_error_frame(CanFrame::error(kCanErrCrtl, d)).has_value());
  CHECK_FALSE(bus_event_from_error_frame(CanFrame::error(kCanErrAck)).has_value());
  CHECK_FALSE(bus_event_from_error_frame(CanFrame::standard(0x40)).has_value());
  // Bus-off wins over a simultaneous controller report.
  d[1] = kCanErrCrtlTxPassive;
  CHECK(*bus_event_from_error_frame(CanFrame::error(kCanErrBusOff | kCanErrCrtl, d)) ==
        BusEvent::kBusOff);
  // A truncated CRTL frame (dlc < 2) cannot be read: no event.
  CanFrame t = CanFrame::error(kCanErrCrtl, d);
  t.dlc = 1;
  CHECK_FALSE(bus_event_from_error_frame(t).has_value());
}

TEST_CASE("send errno mapping: would-block vs interface-down vs error", "[frame][send]") {
  for (const int e : {EAGAIN, EWOULDBLOCK, ENOBUFS}) {
    CHECK(send_result_from_errno(e).status == SendStatus::kWouldBlock);
  }
  for (const int e : {ENETDOWN, ENODEV, ENXIO, ENETUNREACH, EHOSTUNREACH, ECONNREFUSED}) {
    CHECK(send_result_from_errno(e).status == SendStatus::kInterfaceDown);
  }
  for (const int e : {EINVAL, EBADF, EMSGSIZE, EPERM, EFAULT}) {
    CHECK(send_result_from_errno(e).status == SendStatus::kError);
  }
  const SendResult r = send_result_from_errno(ENETDOWN);
  CHECK(r.error_number == ENETDOWN);
  CHECK(r.message() == "interface-down: Network is down");
  CHECK(SendResult{}.message() == "ok");
}

TEST_CASE("names", "[frame]") {
  CHECK(std::string(to_string(BusState::kErrorPassive)) == "error_passive");
  CHECK(std::string(to_string(BusEvent::kRestarted)) == "restarted");
  CHECK(std::string(to_string(SendStatus::kWouldBlock)) == "would-block");
}
