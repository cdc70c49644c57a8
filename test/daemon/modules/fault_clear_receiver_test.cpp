// The LCM fault-clear receiver (FaultClearReceiver::on_message, the writer of ch.fault_clear_lcm):
// one request per authentic message, stamped on the injected clock; forgeries, replays and
// messages of another run refused. LCM itself is the in-process memq:// provider (no network).
#include <catch2/catch.hpp>

#include <cahsor/fault_clear_request_t.hpp>
#include <chrono>
#include <vector>

#include "cahsor/daemon/fault_clear_receiver.hpp"
#include "manual_pacer.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace auth = cahsor::bridge::auth;

namespace {

struct Bench {
  ManualClock clock;
  test::ManualPacer pacer{clock};
  Channels ch;
  DaemonConfig cfg;
  AuthContext ctx;
  auth::Signer signer;
  std::unique_ptr<FaultClearReceiver> rx;
  static auth::Key key(std::uint8_t fill) {
    auth::Key k;
    k.bytes.fill(fill);
    return k;
  }
  Bench() : signer(key(7), "CAHSOR_FAULT_CLEAR") {
    cfg.fault_clear.lcm_channel = "CAHSOR_FAULT_CLEAR";
    cfg.telemetry.lcm_url = "memq://";
    ctx.epoch = 1234;
    ctx.key = key(7);
    rx = std::make_unique<FaultClearReceiver>(cfg, ctx, ch, clock, pacer);
  }
  std::vector<std::uint8_t> message(std::int64_t epoch, std::int64_t counter) {
    fault_clear_request_t m;
    m.requester = "test";
    m.epoch = epoch;
    m.session = signer.session();
    m.counter = counter;
    std::vector<std::uint8_t> buf(static_cast<std::size_t>(m.getEncodedSize()));
    REQUIRE(m.encode(buf.data(), 0, static_cast<int>(buf.size())) > 0);
    signer.sign(buf);
    return buf;
  }
  bool deliver(const std::vector<std::uint8_t>& b) {
    return rx->on_message(b.data(), static_cast<unsigned>(b.size()));
  }
};

}  // namespace

TEST_CASE("FaultClearReceiver: each authentic request is one write, stamped on the clock") {
  Bench b;
  CHECK(b.rx->listening());
  REQUIRE(b.deliver(b.message(1234, 1)));
  FaultClearRequest r;
  CHECK(b.ch.fault_clear_lcm.read(r) == 1);
  CHECK(r.t == b.clock.now());
  CHECK(r.seq == 1);
  b.clock.advance(1s);
  REQUIRE(b.deliver(b.message(1234, 2)));
  CHECK(b.ch.fault_clear_lcm.read(r) == 2);
  CHECK(r.t == b.clock.now());
  CHECK(b.rx->accepted() == 2);
}

TEST_CASE("FaultClearReceiver: replays, forgeries and earlier runs' messages are refused") {
  Bench b;
  const auto m = b.message(1234, 1);
  REQUIRE(b.deliver(m));
  CHECK_FALSE(b.deliver(m));                  // the same message again
  CHECK_FALSE(b.deliver(b.message(999, 2)));  // another run's epoch
  auto forged = b.message(1234, 3);
  forged[forged.size() / 2] ^= 0x01;
  CHECK_FALSE(b.deliver(forged));
  const std::vector<std::uint8_t> junk = {1, 2, 3};
  CHECK_FALSE(b.deliver(junk));
  CHECK(b.ch.fault_clear_lcm.version() == 1);
}

TEST_CASE("FaultClearReceiver: without a channel it accepts nothing and only waits") {
  Bench b;
  b.cfg.fault_clear.lcm_channel.clear();
  FaultClearReceiver off(b.cfg, b.ctx, b.ch, b.clock, b.pacer);
  CHECK_FALSE(off.listening());
  const MonoTime t0 = b.clock.now();
  off.step(50);
  CHECK(b.clock.now() == t0 + 50ms);
  CHECK_FALSE(off.on_message(nullptr, 0));
}
