// Serial sensors through pseudo-terminals at full rate (IMU 200 Hz, GPS 20 Hz), with unplug and
// replug: the reader reports "lost", reopens with back-off, samples resume, nothing throws.
// Time limits below only stop a broken test from hanging; nothing asserts on timing.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cstring>
#include <ctime>
#include <thread>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/gps/gps_driver.hpp"
#include "cahsor/bridge/imu/imu_driver.hpp"
#include "cahsor/bridge/serial/serial_port.hpp"
#include "pty_util.hpp"

using namespace cahsor;
using namespace cahsor::bridge;
namespace wt = cahsor::bridge::imu::witmotion;
using namespace std::chrono_literals;

namespace {

constexpr auto kGiveUp = 20s;  // hang guard only

struct Samples final : imu::SampleListener {
  std::vector<imu::ImuSample> s;
  void on_sample(const imu::ImuSample& x) override { s.push_back(x); }
};

std::vector<std::uint8_t> imu_period(int index) {
  std::vector<std::uint8_t> v;
  auto add = [&](const wt::PacketBytes& b) { v.insert(v.end(), b.begin(), b.end()); };
  add(wt::encode_accel({0.01 * (index % 1000), 0.0, 9.80665}, 25.0));
  add(wt::encode_gyro({0.0, 0.0, 0.1}));
  add(wt::encode_angle(0.0, 0.0, 0.25));
  add(wt::encode_mag({1, 2, 3}, 25.0));
  return v;
}

// Writes `count` periods at `hz` on an absolute schedule (clock_nanosleep), like the device.
void write_paced(sensors_test::FakeSerialDevice& dev, int first, int count, double hz,
                 const std::function<std::vector<std::uint8_t>(int)>& make) {
  timespec t{};
  ::clock_gettime(CLOCK_MONOTONIC, &t);
  const long period_ns = static_cast<long>(1e9 / hz);
  for (int i = first; i < first + count; ++i) {
    auto b = make(i);
    dev.write_all(b);
    t.tv_nsec += period_ns;
    while (t.tv_nsec >= 1000000000L) {
      t.tv_nsec -= 1000000000L;
      ++t.tv_sec;
    }
    ::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &t, nullptr);
  }
}

template <typename Pred>
bool poll_until(const std::function<void()>& step, Pred done) {
  const auto end = std::chrono::steady_clock::now() + kGiveUp;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    step();
  }
  return true;
}

}  // namespace

TEST_CASE("serial pty: a missing device is reported lost with its path, never thrown") {
  serial::SerialConfig cfg;
  cfg.path = sensors_test::temp_dir("cahsor_pty_missing") + "/nothing";
  serial::SerialLink link(cfg);
  serial::SerialLink::Chunk chunk;
  CHECK(link.poll(0, chunk) == serial::LinkState::kLost);
  CHECK(link.last_error().find(cfg.path) != std::string::npos);
  CHECK(link.counters().open_failures == 1);
  serial::SerialPort port;
  std::string err;
  cfg.baud = 123;
  CHECK_FALSE(port.open(cfg, &err));
  CHECK(err.find("unsupported baud rate 123") != std::string::npos);
  cfg.baud = 115200;
  cfg.path = "/dev/null";  // exists but is not a terminal
  CHECK_FALSE(port.open(cfg, &err));
  CHECK(err.find("not a terminal") != std::string::npos);
}

TEST_CASE("serial pty: WitMotion at 200 Hz survives unplug and replug") {
  const std::string dir = sensors_test::temp_dir("cahsor_pty_imu");
  sensors_test::FakeSerialDevice dev(dir + "/ttyIMU");
  dev.plug();
  imu::ImuConfig cfg;
  cfg.port.path = dev.link();
  cfg.port.baud = 230400;
  cfg.port.reopen_min = 20ms;
  cfg.port.reopen_max = 200ms;
  Samples out;
  imu::ImuDriver driver(cfg, out);
  auto step = [&] { driver.poll(20); };

  REQUIRE(poll_until(step, [&] { return driver.link().state() == serial::LinkState::kOpen; }));
  const int n1 = 200;  // one second at 200 Hz
  std::thread writer([&] { write_paced(dev, 0, n1, 200.0, imu_period); });
  const bool got1 = poll_until(step, [&] { return out.s.size() >= static_cast<std::size_t>(n1); });
  writer.join();
  REQUIRE(got1);
  CHECK(out.s.size() == static_cast<std::size_t>(n1));
  for (int i = 0; i < n1; ++i) {
    CHECK(out.s[static_cast<std::size_t>(i)].accel_mps2[0] == Approx(0.01 * i).margin(0.003));
  }
  CHECK(out.s.back().yaw_rad == Approx(0.25).margin(1e-3));
  CHECK(driver.link().counters().packets == 4u * n1);
  CHECK(driver.link().counters().packet_errors == 0);

  // Unplug: the reader sees the hang-up, reports lost, and keeps trying to reopen.
  dev.unplug();
  REQUIRE(poll_until(step, [&] { return driver.link().state() == serial::LinkState::kLost; }));
  CHECK(driver.link().counters().hangups == 1);
  REQUIRE(poll_until(step, [&] { return driver.link().counters().open_failures >= 2; }));
  CHECK(driver.link().last_error().find("ttyIMU") != std::string::npos);

  // Replug behind the same path: reopened, samples resume with the new stream's values.
  dev.plug();
  REQUIRE(poll_until(step, [&] { return driver.link().state() == serial::LinkState::kOpen; }));
  CHECK(driver.link().counters().opens == 2);
  const std::size_t before = out.s.size();
  const int n2 = 100;
  std::thread writer2([&] { write_paced(dev, 500, n2, 200.0, imu_period); });
  const bool got2 = poll_until(step, [&] { return out.s.size() >= before + n2; });
  writer2.join();
  REQUIRE(got2);
  CHECK(out.s.size() == before + n2);
  CHECK(out.s[before].accel_mps2[0] == Approx(5.0).margin(0.003));
  CHECK(out.s.back().accel_mps2[0] == Approx(5.99).margin(0.003));
  // Unplug once more and drop the driver while lost: destruction must be quiet.
  dev.unplug();
  REQUIRE(poll_until(step, [&] { return driver.link().state() == serial::LinkState::kLost; }));
  CHECK(driver.link().counters().hangups == 2);
}

TEST_CASE("serial pty: the WitMotion setup is written after every (re)open") {
  const std::string dir = sensors_test::temp_dir("cahsor_pty_setup");
  sensors_test::FakeSerialDevice dev(dir + "/ttyIMU");
  dev.plug();
  imu::ImuConfig cfg;
  cfg.port.path = dev.link();
  cfg.port.reopen_min = 10ms;
  cfg.setup.apply = true;
  cfg.setup.rate_hz = 200;
  std::vector<std::uint8_t> expected;
  REQUIRE(wt::setup_sequence(cfg.setup, expected));
  Samples out;
  imu::ImuDriver driver(cfg, out);
  for (int session = 0; session < 2; ++session) {
    REQUIRE(poll_until([&] { driver.poll(10); },
                       [&] { return driver.link().state() == serial::LinkState::kOpen; }));
    std::vector<std::uint8_t> got;
    std::uint8_t buf[256];
    const auto end = std::chrono::steady_clock::now() + kGiveUp;
    while (got.size() < expected.size() && std::chrono::steady_clock::now() < end) {
      std::size_t n = dev.read_some(buf, sizeof buf, 50);
      got.insert(got.end(), buf, buf + n);
    }
    CHECK(got == expected);
    dev.unplug();
    REQUIRE(poll_until([&] { driver.poll(10); },
                       [&] { return driver.link().state() == serial::LinkState::kLost; }));
    dev.plug();
  }
}

namespace {
struct Fixes final : gps::FixListener {
  std::vector<gps::GnssFix> f;
  void on_fix(const gps::GnssFix& x) override { f.push_back(x); }
};

std::vector<std::uint8_t> gps_epoch(int i) {
  gps::ubx::NavPvt m;
  m.itow_ms = static_cast<std::uint32_t>(100000 + 50 * i);
  m.fix_type = 3;
  m.flags = 0x83;
  m.num_sv = 20;
  m.lat_1e7deg = 388300000 + i;
  m.lon_1e7deg = -773074000;
  m.g_speed_mmps = 1000;
  auto b = gps::ubx::encode_nav_pvt(m);
  // NMEA and RTCM-like noise in between, as on a real port with several protocols enabled.
  std::string gga = gps::nmea::wrap(
      "GNGGA,143000.00,3849.80000,N,07718.44400,W,4,12,0.58,125.3,M,-33.1,M,1.0,0000");
  b.insert(b.end(), gga.begin(), gga.end());
  return b;
}
}  // namespace

TEST_CASE("serial pty: u-blox at 20 Hz survives unplug and replug") {
  const std::string dir = sensors_test::temp_dir("cahsor_pty_gps");
  sensors_test::FakeSerialDevice dev(dir + "/ttyGPS");
  dev.plug();
  gps::GpsConfig cfg;
  cfg.port.path = dev.link();
  cfg.port.reopen_min = 20ms;
  cfg.port.reopen_max = 100ms;
  cfg.on_open_bytes = gps::ubx::encode_poll(0x0A, 0x04);  // e.g. ask for MON-VER
  Fixes out;
  gps::GpsDriver driver(cfg, out);
  auto step = [&] { driver.poll(20); };
  for (int session = 0; session < 2; ++session) {
    REQUIRE(poll_until(step, [&] { return driver.link().state() == serial::LinkState::kOpen; }));
    std::uint8_t buf[64];
    std::size_t n = 0;
    const auto end = std::chrono::steady_clock::now() + kGiveUp;
    while (n < 8 && std::chrono::steady_clock::now() < end)
      n += dev.read_some(buf + n, 8 - n, 50);
    CHECK(std::vector<std::uint8_t>(buf, buf + n) == gps::ubx::encode_poll(0x0A, 0x04));
    const std::size_t before = out.f.size();
    const int count = 40;  // two seconds at 20 Hz
    std::thread writer([&] { write_paced(dev, session * 1000, count, 20.0, gps_epoch); });
    const bool got = poll_until(step, [&] { return out.f.size() >= before + count; });
    writer.join();
    REQUIRE(got);
    CHECK(out.f.size() == before + count);  // NMEA suppressed while NAV-PVT flows
    CHECK(out.f[before].lat_deg == Approx(38.83 + session * 1000e-7).epsilon(1e-12));
    CHECK(out.f.back().status == gps::FixStatus::kRtkFixed);
    dev.unplug();
    REQUIRE(poll_until(step, [&] { return driver.link().state() == serial::LinkState::kLost; }));
    dev.plug();
  }
  CHECK(driver.link().counters().hangups == 2);
  CHECK(driver.link().counters().opens >= 2);
  CHECK(driver.decoder_stats().gga == 80);
}
