#include "cahsor/daemon/serial_sensors.hpp"

#include <algorithm>
#include <cstring>

#include "cahsor/daemon/log.hpp"

namespace cahsor::daemon {

namespace serial = bridge::serial;

namespace {

serial::SerialConfig serial_config(const SerialSensorConfig& c) {
  serial::SerialConfig sc;
  sc.path = c.device;
  sc.baud = c.baud;
  sc.reopen_min = kSerialReopenMin;
  sc.reopen_max = kSerialReopenMax;
  return sc;
}

template <typename Ring>
void push_raw(Ring& ring, std::span<const std::uint8_t> bytes, MonoTime t, std::uint64_t& offset) {
  while (!bytes.empty()) {
    SerialChunk c;
    c.t = t;
    c.offset = offset;
    c.size = static_cast<std::uint16_t>(std::min(bytes.size(), SerialChunk::kMax));
    std::memcpy(c.bytes, bytes.data(), c.size);
    ring.try_push(c);
    offset += c.size;
    bytes = bytes.subspan(c.size);
  }
}

}  // namespace

SerialSensorReader::SerialSensorReader(const char* name, const SerialSensorConfig& cfg,
                                       const Clock& clock, serial::Sleeper& sleeper)
    : name_(name), link_(serial_config(cfg), clock, sleeper) {}

void SerialSensorReader::step(int timeout_ms) {
  serial::SerialLink::Chunk chunk;
  const serial::LinkState st = link_.poll(timeout_ms, chunk);
  if (link_.take_reopened()) on_reopened();
  if (st != logged_) {
    // Once per state change: a device that stays absent is reported when it goes, not per retry.
    ++state_changes_;
    if (st == serial::LinkState::kOpen) {
      log_info("%s: %s open", name_, link_.config().path.c_str());
    } else {
      log_warn(
          "%s: %s lost (%s); reopening every %lld..%lld ms", name_, link_.config().path.c_str(),
          link_.last_error().c_str(),
          static_cast<long long>(
              std::chrono::duration_cast<std::chrono::milliseconds>(kSerialReopenMin).count()),
          static_cast<long long>(
              std::chrono::duration_cast<std::chrono::milliseconds>(kSerialReopenMax).count()));
    }
    logged_ = st;
  }
  if (!chunk.bytes.empty()) on_bytes(chunk.bytes, chunk.rx_time);
}

// ------------------------------------------------------------------ IMU
ImuReader::ImuReader(const DaemonConfig& cfg, Channels& ch, const Clock& clock,
                     serial::Sleeper& sleeper)
    : SerialSensorReader("imu", cfg.imu, clock, sleeper), ch_(ch), assembler_(out_) {
  out_.ch = &ch;
  out_.mounting = bridge::imu::Mounting(bridge::imu::MountingConfig{
      cfg.imu_mounting.roll_rad, cfg.imu_mounting.pitch_rad, cfg.imu_mounting.yaw_rad});
}

void ImuReader::Out::on_sample(const bridge::imu::ImuSample& sensor_frame) {
  const bridge::imu::ImuSample s = mounting.to_vehicle(sensor_frame);
  ch->imu_ring.try_push(s);
  // Only a period with both inertial measurements refreshes the IMU: a device that still sends
  // its time or magnetometer packets but no accelerometer/gyroscope is stale.
  constexpr std::uint32_t kInertial = bridge::imu::field::kAccel | bridge::imu::field::kGyro;
  if ((s.present & kInertial) == kInertial)
    ch->imu_t_ns.store(to_ns(s.rx_time), std::memory_order_release);
}

void ImuReader::on_reopened() {
  parser_.reset();
  assembler_.reset();
}

void ImuReader::on_bytes(std::span<const std::uint8_t> bytes, MonoTime t) {
  push_raw(ch_.imu_raw, bytes, t, offset_);
  parser_.feed(bytes, t, assembler_);
}

// ------------------------------------------------------------------ GPS
GpsReader::GpsReader(const DaemonConfig& cfg, Channels& ch, const Clock& clock,
                     serial::Sleeper& sleeper)
    : SerialSensorReader("gps", cfg.gps, clock, sleeper), ch_(ch), decoder_(out_) {
  out_.ch = &ch;
}

void GpsReader::Out::on_fix(const bridge::gps::GnssFix& f) {
  ch->gps_ring.try_push(f);
  ch->gps_fix.write(f);
  if (f.position_valid) ch->gps_t_ns.store(to_ns(f.rx_time), std::memory_order_release);
}

void GpsReader::on_reopened() {
  decoder_.reset();
}

void GpsReader::on_bytes(std::span<const std::uint8_t> bytes, MonoTime t) {
  push_raw(ch_.gps_raw, bytes, t, offset_);
  decoder_.feed(bytes, t);
}

}  // namespace cahsor::daemon
