// Grouping WitMotion packets into one sample per period, attitude conversions and the mounting
// rotation into the vehicle frame.
#include <catch2/catch.hpp>

#include <numbers>

#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"

using namespace cahsor;
using namespace cahsor::bridge::imu;
namespace wt = cahsor::bridge::imu::witmotion;

namespace {

struct Samples final : SampleListener {
  std::vector<ImuSample> s;
  void on_sample(const ImuSample& x) override { s.push_back(x); }
};

void add(std::vector<std::uint8_t>& v, const wt::PacketBytes& b) {
  v.insert(v.end(), b.begin(), b.end());
}

std::vector<std::uint8_t> period(int i, bool with_gyro = true) {
  std::vector<std::uint8_t> v;
  add(v, wt::encode_accel({0.1 * i, 0, 9.80665}, 21.5));
  if (with_gyro) add(v, wt::encode_gyro({0, 0, 0.01 * i}));
  add(v, wt::encode_angle(0.01, -0.02, 0.5));
  add(v, wt::encode_mag({1, 2, 3}, 21.5));
  return v;
}

}  // namespace

TEST_CASE("imu: packets of one period form one sample and the period end is learned") {
  Samples out;
  ImuAssembler assembler(out);
  wt::WitMotionParser parser;
  for (int i = 0; i < 10; ++i) {
    auto p = period(i);
    parser.feed(p, MonoTime{std::chrono::milliseconds(5 * i)}, assembler);
  }
  // The first period is emitted when accel repeats; from then on each period ends on mag.
  REQUIRE(out.s.size() == 10);
  CHECK(assembler.last_type() == wt::type::kMag);
  for (int i = 0; i < 10; ++i) {
    const auto& s = out.s[static_cast<std::size_t>(i)];
    CHECK(s.seq == static_cast<std::uint64_t>(i + 1));
    CHECK(s.rx_time == MonoTime{std::chrono::milliseconds(5 * i)});
    CHECK(s.present ==
          (field::kAccel | field::kGyro | field::kAttitude | field::kMag | field::kTemperature));
    CHECK(s.accel_mps2[0] == Approx(0.1 * i).margin(0.005));
    CHECK(s.accel_mps2[2] == Approx(9.80665).margin(0.005));
    CHECK(s.gyro_rads[2] == Approx(0.01 * i).margin(0.001));
    CHECK(s.roll_rad == Approx(0.01).margin(1e-4));
    CHECK(s.pitch_rad == Approx(-0.02).margin(1e-4));
    CHECK(s.yaw_rad == Approx(0.5).margin(1e-4));
    CHECK(s.mag_raw == std::array<std::int16_t, 3>{1, 2, 3});
    CHECK(s.temperature_c == Approx(21.5));
    // Quaternion derived from roll/pitch/yaw when no 0x59 packet is sent.
    double r, p, y;
    rpy_from_quaternion(quaternion(s), r, p, y);
    CHECK(y == Approx(s.yaw_rad).margin(1e-9));
  }
}

TEST_CASE("imu: a lost packet never merges two periods") {
  Samples out;
  ImuAssembler assembler(out, AssemblerConfig{{}, wt::type::kMag});
  wt::WitMotionParser parser;
  std::vector<std::uint8_t> stream;
  for (int i = 0; i < 6; ++i) {
    auto p = period(i, i != 3);
    stream.insert(stream.end(), p.begin(), p.end());
  }
  parser.feed(stream, {}, assembler);
  REQUIRE(out.s.size() == 6);
  CHECK_FALSE(out.s[3].present & field::kGyro);
  CHECK(out.s[4].present & field::kGyro);
  // Dropping the configured last packet: the repeat of accel closes the period instead.
  Samples out2;
  ImuAssembler a2(out2, AssemblerConfig{{}, wt::type::kMag});
  wt::WitMotionParser p2;
  std::vector<std::uint8_t> s2;
  add(s2, wt::encode_accel({1, 0, 0}, 0));
  add(s2, wt::encode_gyro({0, 0, 0}));
  add(s2, wt::encode_accel({2, 0, 0}, 0));  // mag of period 1 lost
  add(s2, wt::encode_mag({0, 0, 0}, 0));
  p2.feed(s2, {}, a2);
  REQUIRE(out2.s.size() == 2);
  CHECK(out2.s[0].accel_mps2[0] == Approx(1).margin(0.01));
  CHECK(out2.s[1].accel_mps2[0] == Approx(2).margin(0.01));
}

TEST_CASE("imu: quaternion packet gives attitude when no angle packet is sent") {
  Samples out;
  ImuAssembler assembler(out, AssemblerConfig{{}, wt::type::kQuaternion});
  wt::WitMotionParser parser;
  auto q = quaternion_from_rpy(0.1, -0.2, 1.0);
  std::vector<std::uint8_t> s;
  for (int i = 0; i < 2; ++i) {
    add(s, wt::encode_accel({0, 0, 9.8}, 0));
    add(s, wt::encode_quaternion({q.w(), q.x(), q.y(), q.z()}));
  }
  parser.feed(s, {}, assembler);
  REQUIRE(out.s.size() == 2);
  CHECK(out.s[0].present & field::kQuaternion);
  CHECK(out.s[0].roll_rad == Approx(0.1).margin(2e-4));
  CHECK(out.s[0].pitch_rad == Approx(-0.2).margin(2e-4));
  CHECK(out.s[0].yaw_rad == Approx(1.0).margin(2e-4));
}

TEST_CASE("imu: Euler <-> quaternion round trip") {
  for (double r : {-3.0, -0.5, 0.0, 0.7, 3.1}) {
    for (double p : {-1.5, -0.3, 0.0, 0.4, 1.5}) {
      for (double y : {-3.1, -1.0, 0.0, 2.0, 3.1}) {
        double r2, p2, y2;
        rpy_from_quaternion(quaternion_from_rpy(r, p, y), r2, p2, y2);
        CHECK(r2 == Approx(r).margin(1e-9));
        CHECK(p2 == Approx(p).margin(1e-9));
        CHECK(y2 == Approx(y).margin(1e-9));
      }
    }
  }
}

TEST_CASE("imu: mounting rotation expresses accel, gyro and attitude in the vehicle frame") {
  // Sensor mounted rotated +90 deg about z: sensor x points to vehicle left (+y).
  Mounting m(MountingConfig{0, 0, std::numbers::pi / 2});
  ImuSample s;
  s.present = field::kAccel | field::kGyro | field::kAttitude;
  s.accel_mps2 = {1.0, 0.0, 9.8};
  s.gyro_rads = {0.0, 0.2, 0.3};
  // Vehicle level, facing yaw 0: the sensor reports its own yaw, +90 deg.
  s.yaw_rad = std::numbers::pi / 2;
  auto q = quaternion_from_rpy(0, 0, s.yaw_rad);
  s.quat_wxyz = {q.w(), q.x(), q.y(), q.z()};
  auto v = m.to_vehicle(s);
  CHECK(v.accel_mps2[0] == Approx(0.0).margin(1e-12));
  CHECK(v.accel_mps2[1] == Approx(1.0));
  CHECK(v.accel_mps2[2] == Approx(9.8));
  CHECK(v.gyro_rads[0] == Approx(-0.2));
  CHECK(v.gyro_rads[1] == Approx(0.0).margin(1e-12));
  CHECK(v.gyro_rads[2] == Approx(0.3));
  CHECK(v.yaw_rad == Approx(0.0).margin(1e-12));
  CHECK(v.roll_rad == Approx(0.0).margin(1e-12));
  // Upside-down mounting (roll pi): gravity reading flips sign on z.
  Mounting flip(MountingConfig{std::numbers::pi, 0, 0});
  ImuSample u;
  u.present = field::kAccel;
  u.accel_mps2 = {0, 0, -9.8};
  CHECK(flip.to_vehicle(u).accel_mps2[2] == Approx(9.8));
  // Vehicle pitched up 0.1 rad with the yawed sensor: the vehicle sees pitch 0.1.
  ImuSample t;
  t.present = field::kAttitude | field::kQuaternion;
  auto q_ws = quaternion_from_rpy(0, 0.1, 0) * quaternion_from_rpy(0, 0, std::numbers::pi / 2);
  t.quat_wxyz = {q_ws.w(), q_ws.x(), q_ws.y(), q_ws.z()};
  auto tv = m.to_vehicle(t);
  CHECK(tv.pitch_rad == Approx(0.1).margin(1e-12));
  CHECK(tv.roll_rad == Approx(0.0).margin(1e-12));
  CHECK(tv.yaw_rad == Approx(0.0).margin(1e-12));
}
