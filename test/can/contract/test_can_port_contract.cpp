// The CanPort contract, run against every backend (TEMPLATE_TEST_CASE over backends.hpp).
// UDP runs everywhere (loopback, inside tools/netns-run); SocketCAN runs where AF_CAN and vcan0
// (or $CAHSOR_TEST_CAN_IFACE) exist and reports Skipped otherwise, or fails when
// CAHSOR_REQUIRE_SOCKETCAN=1 (tools/vm/ runs it so in a guest with vcan). Taking the interface
// down needs CAP_NET_ADMIN; without it that case skips, or fails with
// CAHSOR_REQUIRE_SOCKETCAN_IFDOWN=1.
#include <poll.h>

#include <atomic>
#include <cerrno>
#include <thread>
#include <vector>

#include "backends.hpp"
#include "skip.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using cahsor::test::SocketCanBackend;
using cahsor::test::UdpBackend;
using std::chrono::milliseconds;

namespace {
// Long enough that a loaded CI machine delivers a loopback frame; it bounds a wait, it is not a
// pass/fail threshold (a frame that arrives earlier returns at once).
constexpr Duration kWait = std::chrono::seconds(5);

std::vector<CanFrame> frames_of_every_shape() {
  std::vector<CanFrame> out;
  for (std::uint8_t dlc = 0; dlc <= 8; ++dlc) {
    std::array<std::uint8_t, 8> d{};
    for (std::uint8_t i = 0; i < dlc; ++i) {
      d[i] = static_cast<std::uint8_t>(0xA0 + i + dlc);
    }
    const std::span<const std::uint8_t> p(d.data(), dlc);
    for (const std::uint32_t id : {0x000U, 0x123U, 0x7FFU}) {
      out.push_back(CanFrame::standard(id, p));
    }
    for (const std::uint32_t id : {0x0U, 0x1ABCDEFU, 0x1FFFFFFFU}) {
      out.push_back(CanFrame::extended(id, p));
    }
    out.push_back(CanFrame::remote(0x321, dlc));
    out.push_back(CanFrame::remote(0x1234567, dlc, true));
  }
  return out;
}
}  // namespace

TEMPLATE_TEST_CASE("round trip of standard/extended ids, DLC 0..8 and RTR", "[contract]",
                   UdpBackend, SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  auto [a, b] = TestType::make_pair();
  const auto frames = frames_of_every_shape();
  for (const CanFrame& f : frames) {
    const MonoTime before = std::chrono::steady_clock::now();
    REQUIRE(a->send(f).ok());
    const auto rx = b->receive(kWait);
    const MonoTime after = std::chrono::steady_clock::now();
    REQUIRE(rx.has_value());
    CHECK(rx->frame == f);
    // The reception time lies between the send and the return of receive().
    CHECK(rx->rx_time >= before);
    CHECK(rx->rx_time <= after);
  }
  // and the other direction
  for (const CanFrame& f : frames) {
    REQUIRE(b->send(f).ok());
    const auto rx = a->receive(kWait);
    REQUIRE(rx.has_value());
    CHECK(rx->frame == f);
  }
  CHECK(a->counters().tx_frames == frames.size());
  CHECK(b->counters().rx_frames == frames.size());
  CHECK(b->counters().malformed == 0);
}

TEMPLATE_TEST_CASE("error frames become bus-state events", "[contract]", UdpBackend,
                   SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  auto [a, b] = TestType::make_pair();
  CHECK(b->bus_state() == BusState::kErrorActive);
  const BusEvent sequence[] = {BusEvent::kErrorWarning, BusEvent::kErrorPassive, BusEvent::kBusOff,
                               BusEvent::kRestarted, BusEvent::kErrorActive};
  const BusState states[] = {BusState::kErrorWarning, BusState::kErrorPassive, BusState::kBusOff,
                             BusState::kErrorActive, BusState::kErrorActive};
  for (std::size_t i = 0; i < std::size(sequence); ++i) {
    REQUIRE(a->send(error_frame_for(sequence[i])).ok());
    const auto rx = b->receive(kWait);
    REQUIRE(rx.has_value());
    CHECK(rx->frame.is_error());
    CHECK(rx->frame == error_frame_for(sequence[i]));
    CHECK(b->bus_state() == states[i]);
    const auto ev = b->next_bus_event();
    REQUIRE(ev.has_value());
    CHECK(ev->event == sequence[i]);
    CHECK(ev->time == rx->rx_time);
    CHECK_FALSE(b->next_bus_event().has_value());
  }
  const CanPortCounters c = b->counters();
  CHECK(c.rx_error_frames == std::size(sequence));
  CHECK(c.bus_off == 1);
  CHECK(c.error_passive == 1);
  CHECK(c.error_warning == 1);
  CHECK(c.restarted == 1);
}

TEMPLATE_TEST_CASE("error frames outside the error mask are not delivered", "[contract]",
                   UdpBackend, SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  CanPortOptions ob;
  ob.error_mask = kCanErrBusOff;  // only bus-off
  auto [a, b] = TestType::make_pair({}, ob);
  REQUIRE(a->send(error_frame_for(BusEvent::kErrorPassive)).ok());  // CRTL class: filtered
  REQUIRE(a->send(error_frame_for(BusEvent::kBusOff)).ok());
  const auto rx = b->receive(kWait);
  REQUIRE(rx.has_value());
  CHECK(rx->frame == error_frame_for(BusEvent::kBusOff));
  CHECK(b->bus_state() == BusState::kBusOff);
  CHECK_FALSE(b->receive(Duration::zero()).has_value());
}

TEMPLATE_TEST_CASE("receive filters pass only matching frames", "[contract]", UdpBackend,
                   SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  CanPortOptions ob;
  ob.filters = {CanFilter::standard(0x211), CanFilter{0x250, 0x7F0 | kCanEffFlag | kCanRtrFlag}};
  auto [a, b] = TestType::make_pair({}, ob);
  const std::uint32_t ids[] = {0x111, 0x211, 0x221, 0x251, 0x252, 0x261, 0x2511};
  for (const std::uint32_t id : ids) {
    const CanFrame f = id > 0x7FF ? CanFrame::extended(id) : CanFrame::standard(id);
    REQUIRE(a->send(f).ok());
  }
  REQUIRE(a->send(CanFrame::remote(0x211, 2)).ok());  // RTR does not match the data filter
  REQUIRE(a->send(CanFrame::standard(0x7FF)).ok());   // filtered too
  std::vector<std::uint32_t> got;
  for (int i = 0; i < 3; ++i) {
    const auto rx = b->receive(kWait);
    REQUIRE(rx.has_value());
    got.push_back(rx->frame.can_id);
  }
  CHECK(got == std::vector<std::uint32_t>{0x211, 0x251, 0x252});
  CHECK_FALSE(b->receive(milliseconds(20)).has_value());
}

TEMPLATE_TEST_CASE("no TX echo: a port never receives its own frames", "[contract]", UdpBackend,
                   SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  auto [a, b] = TestType::make_pair();
  REQUIRE(a->send(CanFrame::standard(0x111)).ok());
  REQUIRE(b->send(CanFrame::standard(0x222)).ok());
  const auto at_a = a->receive(kWait);
  REQUIRE(at_a.has_value());
  CHECK(at_a->frame == CanFrame::standard(0x222));
  const auto at_b = b->receive(kWait);
  REQUIRE(at_b.has_value());
  CHECK(at_b->frame == CanFrame::standard(0x111));
  CHECK_FALSE(a->receive(milliseconds(20)).has_value());
  CHECK_FALSE(b->receive(milliseconds(20)).has_value());
}

TEMPLATE_TEST_CASE("an invalid frame is an Error and is never sent", "[contract]", UdpBackend,
                   SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  auto [a, b] = TestType::make_pair();
  CanFrame bad;
  bad.can_id = 0x800;  // 12-bit id without EFF
  SendResult r = a->send(bad);
  CHECK(r.status == SendStatus::kError);
  CHECK(r.error_number == EINVAL);
  bad.can_id = 0x123;
  bad.dlc = 9;
  r = a->send(bad);
  CHECK(r.status == SendStatus::kError);
  CHECK(a->counters().tx_failed == 2);
  CHECK(a->counters().tx_frames == 0);
  CHECK_FALSE(b->receive(milliseconds(20)).has_value());
}

TEMPLATE_TEST_CASE("a vanished peer is InterfaceDown, not WouldBlock", "[contract]", UdpBackend,
                   SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  if (const auto why = TestType::cannot_take_down()) {
    CAHSOR_SKIP("CAHSOR_REQUIRE_SOCKETCAN_IFDOWN", *why);
  }
  auto ports = TestType::make_pair();
  CanPort* a = ports.first.get();
  const cahsor::test::LinkRestorer<TestType> restore;
  const int expected_errno = TestType::take_down(ports);
  bool down = false;
  for (int i = 0; i < 100 && !down; ++i) {
    const SendResult r = a->send(CanFrame::standard(0x111));
    CHECK(r.status != SendStatus::kWouldBlock);
    CHECK(r.status != SendStatus::kError);
    down = r.status == SendStatus::kInterfaceDown;
    if (down) CHECK(r.error_number == expected_errno);
    std::this_thread::yield();
  }
  CHECK(down);
  CHECK(a->counters().tx_failed >= 1);
}

TEMPLATE_TEST_CASE("receive waits at most its timeout and never blocks with zero", "[contract]",
                   UdpBackend, SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  // (not a structured binding: clang 14 cannot capture one in a lambda)
  auto ports = TestType::make_pair();
  CanPort* a = ports.first.get();
  CanPort* b = ports.second.get();
  for (int i = 0; i < 1000; ++i) {
    REQUIRE_FALSE(b->receive(Duration::zero()).has_value());
  }
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_FALSE(b->receive(milliseconds(30)).has_value());
  // It does not give up early either (monotonic clock: this cannot flake).
  CHECK(std::chrono::steady_clock::now() - t0 >= milliseconds(30));

  // A frame that arrives during a long wait is returned when it arrives.
  std::thread sender([&] {
    std::this_thread::sleep_for(milliseconds(20));
    (void)a->send(CanFrame::standard(0x42));
  });
  const auto rx = b->receive(kWait);
  sender.join();
  REQUIRE(rx.has_value());
  CHECK(rx->frame == CanFrame::standard(0x42));
  CHECK(b->last_rx_error() == 0);
}

TEMPLATE_TEST_CASE("fd() polls readable when a frame is waiting", "[contract]", UdpBackend,
                   SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  auto [a, b] = TestType::make_pair();
  pollfd p{b->fd(), POLLIN, 0};
  CHECK(::poll(&p, 1, 0) == 0);
  REQUIRE(a->send(CanFrame::standard(0x1)).ok());
  p.revents = 0;
  REQUIRE(::poll(&p, 1, 5000) == 1);
  CHECK((p.revents & POLLIN) != 0);
  CHECK(b->receive(Duration::zero()).has_value());
}

// A virtual bus (vcan, loopback UDP) delivers as fast as the CPU sends, and a reader that falls
// behind loses frames in the kernel's receive queue: no backend can promise completeness there
// (a real CAN bus at 500 kbit/s never outruns the reader). What every backend promises is that
// what arrives is in order and that every loss is counted: received + dropped + sequence gaps =
// sent. The kernel reports a drop count with the next frame it queues (UDP: the gap shows in the
// next datagram's sequence number), so once the burst is sent and the queue drained, one marker
// frame goes out and carries the last count.
TEMPLATE_TEST_CASE("a burst of 1000 frames arrives in order and every frame lost is counted",
                   "[contract]", UdpBackend, SocketCanBackend) {
  CAHSOR_REQUIRE_BACKEND(TestType);
  auto [a, b] = TestType::make_pair();
  constexpr int kBurst = 1000;
  const CanFrame marker = CanFrame::standard(0x7FF);
  std::atomic<bool> burst_sent{false};
  std::thread sender([&, port = a.get()] {
    for (int i = 0; i < kBurst; ++i) {
      const CanFrame f = CanFrame::standard(
          0x100 + (i % 0x100), std::array<std::uint8_t, 2>{static_cast<std::uint8_t>(i >> 8),
                                                           static_cast<std::uint8_t>(i)});
      SendResult r = port->send(f);
      while (r.status == SendStatus::kWouldBlock) {  // back-pressure: wait, never skip
        std::this_thread::yield();
        r = port->send(f);
      }
      if (!r.ok()) break;
    }
    burst_sent = true;
  });
  std::uint64_t got = 0;
  int last_seq = -1;
  bool in_order = true;
  bool marker_sent = false;
  bool marker_seen = false;
  int silent_after_marker = 0;
  while (!marker_seen) {
    // A slice to notice that the queue is empty; not a pass/fail threshold.
    const auto rx = b->receive(milliseconds(100));
    if (!rx) {
      if (burst_sent && !marker_sent) {
        sender.join();
        REQUIRE(a->send(marker).ok());  // the queue is drained: this one finds room
        marker_sent = true;
      } else if (marker_sent && ++silent_after_marker > 50) {
        break;  // 5 s without the marker
      }
      continue;
    }
    marker_seen = rx->frame == marker;
    if (marker_seen) break;
    const int seq = (rx->frame.data[0] << 8) | rx->frame.data[1];
    in_order = in_order && seq > last_seq;
    last_seq = seq;
    ++got;
  }
  if (!marker_sent) sender.join();
  const CanPortCounters c = b->counters();
  INFO("received " << got << ", dropped " << c.dropped << ", sequence gaps " << c.sequence_gaps);
  REQUIRE(marker_seen);
  CHECK(in_order);
  CHECK(got > 0);
  CHECK(got + c.dropped + c.sequence_gaps == static_cast<std::uint64_t>(kBurst));
  CHECK(a->counters().tx_frames == static_cast<std::uint64_t>(kBurst + 1));
  CHECK(c.malformed == 0);
}
