// UdpCanPort specifics: what arrives from the network is never trusted. A raw UDP socket plays
// the peer and sends hand-built cannelloni datagrams, good and bad.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <vector>

#include "backends.hpp"
#include "cahsor/bridge/can/cannelloni.hpp"
#include "skip.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
using std::chrono::milliseconds;
using Bytes = std::vector<std::uint8_t>;

namespace {
constexpr Duration kWait = std::chrono::seconds(5);

// The peer: a plain UDP socket on 127.0.0.1 that the port under test is configured to talk to.
class RawPeer {
 public:
  RawPeer() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~RawPeer() { ::close(fd_); }
  std::uint16_t port() const { return port_; }
  void send_to(std::uint16_t port, const Bytes& b) const {
    sockaddr_in d{};
    d.sin_family = AF_INET;
    d.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    d.sin_port = htons(port);
    REQUIRE(::sendto(fd_, b.data(), b.size(), 0, reinterpret_cast<sockaddr*>(&d), sizeof d) ==
            static_cast<ssize_t>(b.size()));
  }
  Bytes recv_one() const {
    Bytes b(2048);
    const ssize_t n = ::recv(fd_, b.data(), b.size(), 0);
    REQUIRE(n >= 0);
    b.resize(static_cast<std::size_t>(n));
    return b;
  }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

struct Fixture {
  RawPeer peer;
  std::unique_ptr<CanPort> port = open_can_port("udp:0:127.0.0.1:" + std::to_string(peer.port()));
  std::uint16_t port_no() const { return dynamic_cast<UdpCanPort&>(*port).local_port(); }
};

Bytes datagram(std::uint8_t seq, const std::vector<CanFrame>& frames) {
  Bytes b(2048);
  const std::size_t n = cannelloni_encode(frames, seq, b);
  REQUIRE(n > 0);
  b.resize(n);
  return b;
}
}  // namespace

TEST_CASE("udp: what we send is cannelloni v2, one frame per datagram, seq counting up", "[udp]") {
  Fixture fx;
  REQUIRE(fx.port->send(CanFrame::standard(0x111, std::array<std::uint8_t, 2>{0x04, 0xB0})).ok());
  REQUIRE(fx.port->send(CanFrame::remote(0x7FF, 3)).ok());
  CHECK(fx.peer.recv_one() == Bytes{2, 0, 0, 0, 1, 0, 0, 0x01, 0x11, 2, 0x04, 0xB0});
  CHECK(fx.peer.recv_one() == Bytes{2, 0, 1, 0, 1, 0x40, 0, 0x07, 0xFF, 3});
}

TEST_CASE("udp: several frames in one datagram are all delivered, in order, same time", "[udp]") {
  Fixture fx;
  std::vector<CanFrame> frames;
  for (std::uint32_t i = 0; i < 100; ++i) {
    frames.push_back(CanFrame::standard(0x200 + i));
  }
  fx.peer.send_to(fx.port_no(), datagram(0, frames));
  std::optional<MonoTime> t;
  for (const CanFrame& f : frames) {
    const auto rx = fx.port->receive(kWait);
    REQUIRE(rx.has_value());
    CHECK(rx->frame == f);
    if (t) CHECK(rx->rx_time == *t);
    t = rx->rx_time;
  }
  CHECK_FALSE(fx.port->receive(Duration::zero()).has_value());
  CHECK(fx.port->counters().rx_frames == 100);
}

TEST_CASE("udp: malformed datagrams are counted and dropped, then good ones flow", "[udp]") {
  Fixture fx;
  const Bytes bad[] = {
      {},                                                                           // empty
      {0x02, 0x00},                                                                 // short header
      {0x01, 0x00, 0x00, 0x00, 0x00},                                               // version 1
      {0x02, 0x01, 0x00, 0x00, 0x00},                                               // ACK op code
      {0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11, 9, 1, 2, 3, 4, 5, 6, 7, 8, 9},  // len 9
      {0x02, 0x00, 0x00, 0xFF, 0xFF, 0, 0, 1, 0x11, 0},        // count 65535, one frame present
      {0x02, 0x00, 0x00, 0x00, 0x01, 0, 0, 1, 0x11, 8, 1, 2},  // truncated data
  };
  for (const Bytes& b : bad) {
    fx.peer.send_to(fx.port_no(), b);
  }
  const CanFrame good = CanFrame::standard(0x221, std::array<std::uint8_t, 1>{0x5A});
  fx.peer.send_to(fx.port_no(), datagram(0, {good}));
  const auto rx = fx.port->receive(kWait);
  REQUIRE(rx.has_value());
  CHECK(rx->frame == good);
  CHECK(fx.port->counters().malformed == std::size(bad));
  CHECK(fx.port->counters().rx_frames == 1);
}

TEST_CASE("udp: sequence gaps are counted, late datagrams are not gaps", "[udp]") {
  Fixture fx;
  const CanFrame f = CanFrame::standard(0x1);
  for (const std::uint8_t seq : {250, 251, 255, 254, 0, 5}) {
    fx.peer.send_to(fx.port_no(), datagram(seq, {f}));
  }
  for (int i = 0; i < 6; ++i) {
    REQUIRE(fx.port->receive(kWait).has_value());
  }
  // 252..254 missing at 255 (3); 254 late (not a gap); 0 in order across the wrap; 1..4 (4).
  CHECK(fx.port->counters().sequence_gaps == 3 + 4);
}

TEST_CASE("udp: CAN FD frames are skipped and counted as dropped", "[udp]") {
  Fixture fx;
  Bytes b{0x02, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x01, 0x23, 0x82, 0x00, 0xAA, 0xBB};
  for (const std::uint8_t x : {0x00, 0x00, 0x01, 0x24, 0x00}) {
    b.push_back(x);
  }
  fx.peer.send_to(fx.port_no(), b);
  const auto rx = fx.port->receive(kWait);
  REQUIRE(rx.has_value());
  CHECK(rx->frame == CanFrame::standard(0x124));
  CHECK(fx.port->counters().dropped == 1);
}

TEST_CASE("udp: datagrams from anyone but the peer never arrive", "[udp]") {
  Fixture fx;
  RawPeer stranger;
  stranger.send_to(fx.port_no(), datagram(0, {CanFrame::standard(0x666)}));
  fx.peer.send_to(fx.port_no(), datagram(0, {CanFrame::standard(0x111)}));
  const auto rx = fx.port->receive(kWait);
  REQUIRE(rx.has_value());
  CHECK(rx->frame == CanFrame::standard(0x111));
  CHECK_FALSE(fx.port->receive(milliseconds(20)).has_value());
}

TEST_CASE("udp: a bus-off injected by the peer reaches the bus state", "[udp]") {
  Fixture fx;
  fx.peer.send_to(fx.port_no(), datagram(0, {error_frame_for(BusEvent::kBusOff)}));
  const auto rx = fx.port->receive(kWait);
  REQUIRE(rx.has_value());
  CHECK(fx.port->bus_state() == BusState::kBusOff);
  CHECK(fx.port->next_bus_event()->event == BusEvent::kBusOff);
}

TEST_CASE("udp: the bus-event queue keeps the newest 64", "[udp]") {
  Fixture fx;
  std::vector<CanFrame> frames;
  frames.reserve(70);
  for (int i = 0; i < 70; ++i) {
    frames.push_back(error_frame_for(i % 2 == 0 ? BusEvent::kErrorPassive : BusEvent::kRestarted));
  }
  fx.peer.send_to(fx.port_no(), datagram(0, frames));
  for (int i = 0; i < 70; ++i) {
    REQUIRE(fx.port->receive(kWait).has_value());
  }
  int n = 0;
  std::optional<BusStateEvent> first;
  while (auto e = fx.port->next_bus_event()) {
    if (!first) first = e;
    ++n;
  }
  CHECK(n == 64);
  REQUIRE(first.has_value());
  CHECK(first->event == BusEvent::kErrorPassive);  // event #6 (0-based), an even one
  CHECK(fx.port->counters().error_passive == 35);
}
