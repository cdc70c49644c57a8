// The LCM teleop receiver without LCM (human::TeleopReceiver): authenticated teleop_cmd_t bytes
// in, clamped HumanCommands out; bytes whose length fields lie are refused as malformed.
#include <catch2/catch.hpp>

#include <climits>
#include <cmath>
#include <cstdint>
#include <vector>

#include "cahsor/bridge/human/teleop_lcm.hpp"
#include "cahsor/teleop_cmd_t.hpp"

using namespace cahsor;
using namespace cahsor::bridge;

namespace {
struct Sender {
  auth::Key key;
  auth::Signer signer;
  explicit Sender(const auth::Key& k) : key(k), signer(k, "CAHSOR_TELEOP") {}
  std::vector<std::uint8_t> message(double speed, double steer, std::int64_t epoch) {
    teleop_cmd_t m;
    m.sender = "station";
    m.speed_mps = speed;
    m.steering_rad = steer;
    m.enabled = true;
    m.epoch = epoch;
    m.session = signer.session();
    m.counter = signer.next_counter();
    std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
    REQUIRE(m.encode(b.data(), 0, static_cast<int>(b.size())) == static_cast<int>(b.size()));
    signer.sign(b);
    return b;
  }
};

human::TeleopConfig config(const auth::Key& k) {
  human::TeleopConfig c;
  c.enabled = true;
  c.key = k;
  c.epoch = 42;
  c.max_speed_mps = 1.0;
  return c;
}
}  // namespace

TEST_CASE("teleop receiver: authenticated bytes give a clamped command stamped at reception") {
  auth::Key k;
  k.bytes.fill(7);
  human::TeleopReceiver rx(config(k));
  Sender s(k);
  const auto b = s.message(3.0, std::nan(""), 42);
  const auto c = rx.handle(b.data(), static_cast<unsigned>(b.size()), from_ns(123));
  REQUIRE(c.has_value());
  CHECK(c->stamp == from_ns(123));
  CHECK(c->seq == 1);
  CHECK(c->speed_mps == 1.0);
  CHECK(c->steer_rad == 0.0);
  CHECK(c->enabled);
  CHECK(rx.counters().received == 1);
  CHECK(rx.counters().clamped == 2);
  CHECK_FALSE(rx.handle(b.data(), static_cast<unsigned>(b.size()), from_ns(124)));  // replay
  CHECK(rx.auth_counters().replayed == 1);
  const auto other_epoch = s.message(0.5, 0.0, 43);
  CHECK_FALSE(rx.handle(other_epoch.data(), static_cast<unsigned>(other_epoch.size()), from_ns(1)));
  CHECK(rx.auth_counters().wrong_epoch == 1);
}

// Found by test/fuzz/fuzz_teleop_lcm (fixed in tools/cmake/lcm_harden.cmake): LCM's generated
// decoder threw std::length_error from inside the LCM callback (ending the daemon) for a string
// length field <= 0, and read 2 GiB past the datagram for INT32_MIN, before any MAC was checked.
TEST_CASE("teleop receiver: a string length field <= 0 is malformed, not an exception") {
  auth::Key k;
  k.bytes.fill(7);
  human::TeleopReceiver rx(config(k));
  Sender s(k);
  std::uint64_t malformed = 0;
  for (std::int32_t lie : {0, -1, INT32_MIN}) {
    INFO("sender length " << lie);
    auto b = s.message(0.2, 0.0, 42);
    const auto u = static_cast<std::uint32_t>(lie);
    for (int i = 0; i < 4; ++i)  // after the type hash and t_ns, big-endian
      b[16 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(u >> (24 - 8 * i));
    s.signer.sign(b);  // only the length lies: the MAC is right
    CHECK_FALSE(rx.handle(b.data(), static_cast<unsigned>(b.size()), from_ns(1)));
    CHECK(rx.auth_counters().malformed == ++malformed);
  }
  const auto good = s.message(0.2, 0.0, 42);
  CHECK(rx.handle(good.data(), static_cast<unsigned>(good.size()), from_ns(2)).has_value());
}
