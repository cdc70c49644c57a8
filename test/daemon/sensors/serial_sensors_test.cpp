// The IMU and GPS thread bodies (serial_sensors.hpp) with their device absent, then appearing,
// then unplugged: on a ManualClock with a Sleeper that advances it, so the reopen schedule and the
// number of loop iterations are exact, and with the allocation counter around every step().
#include <catch2/catch.hpp>

#include <pty.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <memory>
#include <string>
#include <vector>

#include "cahsor/bridge/gps/ubx.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "cahsor/daemon/alloc_counter.hpp"
#include "cahsor/daemon/serial_sensors.hpp"

using namespace cahsor;
using namespace cahsor::daemon;
using namespace std::chrono_literals;
namespace serial = cahsor::bridge::serial;

namespace {

// Advances the test's clock by exactly what the link asks to sleep.
struct AdvancingSleeper final : serial::Sleeper {
  explicit AdvancingSleeper(ManualClock& c) : clock(c) {}
  void sleep_for(Duration d) override {
    clock.advance(d);
    ++sleeps;
    last = d;
  }
  ManualClock& clock;
  std::uint64_t sleeps = 0;
  Duration last{};
};

// A pty whose slave is reachable through a symlink at `link` (like hunter-sim's PtyLink).
struct Pty {
  int master = -1, slave = -1;
  std::string link;
  explicit Pty(const std::string& at) : link(at) {
    char name[256] = {};
    REQUIRE(openpty(&master, &slave, name, nullptr, nullptr) == 0);
    for (int fd : {master, slave}) {
      termios t{};
      tcgetattr(fd, &t);
      cfmakeraw(&t);
      tcsetattr(fd, TCSANOW, &t);
    }
    REQUIRE(::symlink(name, link.c_str()) == 0);
  }
  void write(const std::vector<std::uint8_t>& b) const {
    REQUIRE(::write(master, b.data(), b.size()) == static_cast<ssize_t>(b.size()));
  }
  void unplug() {
    ::unlink(link.c_str());
    ::close(slave);
    ::close(master);
    master = slave = -1;
  }
  ~Pty() {
    if (master >= 0) unplug();
  }
};

std::vector<std::uint8_t> imu_bytes() {
  namespace wm = bridge::imu::witmotion;
  std::vector<std::uint8_t> out;
  const auto a = wm::encode_accel({0.0, 0.0, 9.81}, 25.0);
  const auto g = wm::encode_gyro({0.0, 0.0, 0.01});
  const auto an = wm::encode_angle(0.0, 0.0, 0.1);
  for (int k = 0; k < 3; ++k)
    for (const auto* p : {&a, &g, &an})
      out.insert(out.end(), p->begin(), p->end());
  return out;
}

std::vector<std::uint8_t> gps_bytes() {
  bridge::gps::ubx::NavPvt p;
  p.fix_type = 3;
  p.flags = 0x01;
  p.num_sv = 12;
  p.lat_1e7deg = 301234567;
  p.lon_1e7deg = -977654321;
  p.height_mm = 150000;
  p.h_acc_mm = 20;
  p.v_acc_mm = 30;
  return bridge::gps::ubx::encode_nav_pvt(p);
}

struct ImuCase {
  using Reader = ImuReader;
  static SerialSensorConfig& sensor(DaemonConfig& c) { return c.imu; }
  static std::vector<std::uint8_t> bytes() { return imu_bytes(); }
  static std::int64_t last_t(const Channels& ch) { return ch.imu_t_ns.load(); }
};
struct GpsCase {
  using Reader = GpsReader;
  static SerialSensorConfig& sensor(DaemonConfig& c) { return c.gps; }
  static std::vector<std::uint8_t> bytes() { return gps_bytes(); }
  static std::int64_t last_t(const Channels& ch) { return ch.gps_t_ns.load(); }
};

std::string temp_path(const char* what) {
  const std::string dir = "/tmp/cahsor-serial-sensor-" + std::to_string(getpid());
  ::mkdir(dir.c_str(), 0755);
  const std::string p = dir + "/" + what;
  ::unlink(p.c_str());
  return p;
}

}  // namespace

TEMPLATE_TEST_CASE(
    "serial sensor reader backs off while its device is absent, opens when it "
    "appears and never allocates",
    "", ImuCase, GpsCase) {
  ManualClock clock;
  AdvancingSleeper sleeper(clock);
  auto ch = std::make_unique<Channels>();
  DaemonConfig cfg;
  const std::string path = temp_path(std::is_same_v<TestType, ImuCase> ? "imu" : "gps");
  TestType::sensor(cfg).device = path;
  typename TestType::Reader reader(cfg, *ch, clock, sleeper);

  std::uint64_t allocations = 0;
  std::uint64_t steps = 0;
  auto step = [&] {
    const std::uint64_t before = thread_allocations();
    reader.step(50);
    allocations += thread_allocations() - before;
    ++steps;
  };

  // Absent for 10 s of back-off: attempts at 0, 0.1, 0.3, 0.7, 1.5, then every 1 s.
  const MonoTime t0 = clock.now();
  while (clock.now() - t0 < 10s) {
    const std::uint64_t sleeps = sleeper.sleeps;
    step();
    REQUIRE(sleeper.sleeps == sleeps + 1);  // every iteration blocks: no busy loop
    REQUIRE(sleeper.last > Duration::zero());
    REQUIRE(sleeper.last <= 50ms);
  }
  std::vector<double> expected_attempts;
  {
    Duration t{}, backoff = kSerialReopenMin;
    while (t < 10s) {
      expected_attempts.push_back(std::chrono::duration<double>(t).count());
      t += backoff;
      backoff = std::min<Duration>(backoff * 2, kSerialReopenMax);
    }
  }
  CHECK(expected_attempts.size() == 13);
  CHECK(reader.link().counters().open_attempts == expected_attempts.size());
  CHECK(reader.link().counters().opens == 0);
  CHECK(reader.link().state() == serial::LinkState::kLost);
  // One iteration per 50 ms timeout slice of each back-off period: 10 s / 50 ms.
  CHECK(steps == 200);
  CHECK(reader.state_changes() == 1);  // the loss is reported once, not per attempt
  CHECK(reader.link().last_error().find(path) != std::string::npos);

  // A wait that is a fraction of a millisecond is slept, not skipped (the old busy loop).
  clock.advance(reader.link().next_attempt() - clock.now() - 300us);
  step();
  CHECK(sleeper.last == 300us);

  // The device appears: opened at the next attempt, within one 1 s back-off period.
  Pty pty(path);
  const std::uint64_t steps_before_open = steps;
  while (reader.link().state() != serial::LinkState::kOpen && steps - steps_before_open < 100)
    step();
  CHECK(reader.link().state() == serial::LinkState::kOpen);
  CHECK(steps - steps_before_open <= 21);  // <= ceil(1 s / 50 ms) + the attempt itself
  CHECK(reader.state_changes() == 2);

  // Data flows into the channels, stamped by the injected clock.
  pty.write(TestType::bytes());
  for (int i = 0; i < 40 && TestType::last_t(*ch) == 0; ++i)
    step();
  CHECK(TestType::last_t(*ch) == to_ns(clock.now()));
  if constexpr (std::is_same_v<TestType, ImuCase>) {
    // The IMU window topic is written from the same step (imu_window_test.cpp has its rules).
    auto w = std::make_unique<ImuWindow>();
    REQUIRE(ch->imu_window.read(*w) >= 1);
    CHECK(w->count >= 1);
    CHECK(w->accel_mps2[0][2] == Approx(9.81f).margin(0.01f));
    CHECK(w->t[w->count - 1] == w->stamp);
  }

  // Unplugged: lost once, back-off again from 100 ms.
  pty.unplug();
  for (int i = 0; i < 40 && reader.link().state() == serial::LinkState::kOpen; ++i)
    step();
  CHECK(reader.link().state() == serial::LinkState::kLost);
  CHECK(reader.state_changes() == 3);
  CHECK(reader.link().next_attempt() - clock.now() <= kSerialReopenMin);

  CHECK(allocations == 0);
}

TEST_CASE("Defect 12: only accelerometer + gyroscope periods refresh the IMU") {
  namespace wm = bridge::imu::witmotion;
  ManualClock clock;
  AdvancingSleeper sleeper(clock);
  auto ch = std::make_unique<Channels>();
  DaemonConfig cfg;
  const std::string path = temp_path("imu-partial");
  cfg.imu.device = path;
  ImuReader reader(cfg, *ch, clock, sleeper);
  Pty pty(path);
  for (int i = 0; i < 30 && reader.link().state() != serial::LinkState::kOpen; ++i)
    reader.step(50);
  REQUIRE(reader.link().state() == serial::LinkState::kOpen);
  // A device that only sends angles and magnetometer packets: parsed and published, but the
  // IMU is not fresh (the supervisor degrades as when it is silent).
  std::vector<std::uint8_t> partial;
  const auto an = wm::encode_angle(0.0, 0.0, 0.1);
  const auto mg = wm::encode_mag({100, -20, 300}, 25.0);
  for (int k = 0; k < 6; ++k)
    for (const auto* p : {&an, &mg})
      partial.insert(partial.end(), p->begin(), p->end());
  pty.write(partial);
  for (int i = 0; i < 20 && ch->imu_ring.size_approx() == 0; ++i)
    reader.step(50);
  CHECK(ch->imu_ring.size_approx() > 0);
  CHECK(ch->imu_t_ns.load() == 0);
  // The full stream: fresh.
  pty.write(imu_bytes());
  for (int i = 0; i < 40 && ch->imu_t_ns.load() == 0; ++i)
    reader.step(50);
  CHECK(ch->imu_t_ns.load() == to_ns(clock.now()));
}
