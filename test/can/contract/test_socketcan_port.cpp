// SocketCanPort specifics, on a real kernel CAN stack (vcan0 or $CAHSOR_TEST_CAN_IFACE): the
// reception time is the kernel's (SO_TIMESTAMPNS), not the time the reader got round to the frame;
// frames the kernel dropped on a full receive queue (SO_RXQ_OVFL) are counted, so received +
// dropped is what was sent; a port whose interface went down and came back sends again.
// Skipped without AF_CAN (this project's build machines), mandatory with
// CAHSOR_REQUIRE_SOCKETCAN=1 (tools/vm/ runs them in a guest with vcan).
#include <sys/socket.h>

#include <thread>

#include "backends.hpp"
#include "skip.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using cahsor::test::SocketCanBackend;
using std::chrono::milliseconds;

namespace {
constexpr Duration kWait = std::chrono::seconds(5);
}  // namespace

TEST_CASE("socketcan: a frame read late keeps the time the kernel received it", "[socketcan]") {
  CAHSOR_REQUIRE_BACKEND(SocketCanBackend);
  auto [a, b] = SocketCanBackend::make_pair();
  // Below and above one second: an old kernel time is as true as a fresh one.
  const auto late = GENERATE(milliseconds(300), milliseconds(1500));
  CAPTURE(late.count());
  const MonoTime before_send = std::chrono::steady_clock::now();
  REQUIRE(a->send(CanFrame::standard(0x221)).ok());
  std::this_thread::sleep_for(late);
  const MonoTime before_receive = std::chrono::steady_clock::now();
  const auto rx = b->receive(kWait);
  REQUIRE(rx.has_value());
  CHECK(rx->rx_time >= before_send);
  // Nearer the send than the read: the kernel's time, not "now" (the frame waited `late`).
  CHECK(rx->rx_time - before_send < before_receive - rx->rx_time);
}

TEST_CASE("socketcan: frames dropped on a full receive queue are counted (SO_RXQ_OVFL)",
          "[socketcan]") {
  CAHSOR_REQUIRE_BACKEND(SocketCanBackend);
  auto [a, b] = SocketCanBackend::make_pair();
  // The smallest receive buffer the kernel allows holds a handful of frames.
  const int small = 1;
  REQUIRE(::setsockopt(b->fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small) == 0);
  constexpr int kSent = 200;
  for (int i = 0; i < kSent; ++i) {
    SendResult r = a->send(CanFrame::standard(0x300, std::array<std::uint8_t, 1>{1}));
    while (r.status == SendStatus::kWouldBlock) {
      std::this_thread::yield();
      r = a->send(CanFrame::standard(0x300, std::array<std::uint8_t, 1>{1}));
    }
    REQUIRE(r.ok());
  }
  std::uint64_t got = 0;
  while (b->receive(milliseconds(50)))
    ++got;
  // The kernel reports its drop count with the next frame it queues: one more frame tells it.
  REQUIRE(a->send(CanFrame::standard(0x301)).ok());
  const auto last = b->receive(kWait);
  REQUIRE(last.has_value());
  CHECK(last->frame.can_id == 0x301);
  ++got;
  const CanPortCounters c = b->counters();
  INFO("received " << got << ", dropped " << c.dropped);
  CHECK(got < kSent);  // the queue really overflowed
  CHECK(c.rx_frames == got);
  CHECK(c.dropped + got == kSent + 1);
  CHECK(c.malformed == 0);

  // The kernel's count is a running total; the port counts each drop once.
  for (int i = 0; i < kSent; ++i)
    (void)a->send(CanFrame::standard(0x302));
  std::uint64_t got2 = 0;
  while (b->receive(milliseconds(50)))
    ++got2;
  REQUIRE(a->send(CanFrame::standard(0x303)).ok());
  REQUIRE(b->receive(kWait).has_value());
  ++got2;
  CHECK(b->counters().dropped + got + got2 == 2 * (kSent + 1));
}

TEST_CASE("socketcan: a port sends again once its interface is back up", "[socketcan]") {
  CAHSOR_REQUIRE_BACKEND(SocketCanBackend);
  if (const auto why = SocketCanBackend::cannot_take_down()) {
    CAHSOR_SKIP("CAHSOR_REQUIRE_SOCKETCAN_IFDOWN", *why);
  }
  auto ports = SocketCanBackend::make_pair();
  CanPort& a = *ports.first;
  CanPort& b = *ports.second;
  {
    const cahsor::test::LinkRestorer<SocketCanBackend> restore;
    REQUIRE(SocketCanBackend::take_down(ports) == ENETDOWN);
    CHECK(a.send(CanFrame::standard(0x111)).status == SendStatus::kInterfaceDown);
  }
  // The receiver was told the link went down (one ENETDOWN from recvmsg), then hears again.
  REQUIRE(a.send(CanFrame::standard(0x112)).ok());
  std::optional<ReceivedFrame> rx;
  for (int i = 0; i < 3 && !rx; ++i)
    rx = b.receive(kWait);
  REQUIRE(rx.has_value());
  CHECK(rx->frame == CanFrame::standard(0x112));
}
