#pragma once
// The IMU and GPS threads' work, one loop iteration per step(): SerialLink (reopen with back-off)
// -> parser -> sample ring + last-reception time (+ the IMU window topic, imu_window.hpp), and
// the raw bytes to the *_RAW rings. The
// threads call step() in a loop; tests drive it on a ManualClock with a Sleeper that advances
// that clock, so the back-off schedule and the allocation count are checked exactly.
//
// Real-time contract after construction: no allocation (the serial link formats its errors into
// reserved storage), no lock; the only blocking calls are the port's own poll()/read() and the
// back-off sleep while the device is absent. A link state change (open, lost) is logged once,
// not per attempt.

#include <cstdint>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "cahsor/bridge/serial/serial_port.hpp"
#include "cahsor/daemon/channels.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/imu_window.hpp"

namespace cahsor::daemon {

// The back-off of the sensors' reopen attempts: 100 ms after a loss, doubling up to 1 s.
inline constexpr Duration kSerialReopenMin = std::chrono::milliseconds{100};
inline constexpr Duration kSerialReopenMax = std::chrono::seconds{1};

class SerialSensorReader {
 public:
  SerialSensorReader(const char* name, const SerialSensorConfig& cfg, const Clock& clock,
                     bridge::serial::Sleeper& sleeper);
  virtual ~SerialSensorReader() = default;
  SerialSensorReader(const SerialSensorReader&) = delete;
  SerialSensorReader& operator=(const SerialSensorReader&) = delete;

  // One iteration: waits for bytes at most timeout_ms while open, or sleeps the back-off (at
  // most timeout_ms) while the device is absent.
  void step(int timeout_ms);
  const bridge::serial::SerialLink& link() const { return link_; }
  std::uint64_t state_changes() const { return state_changes_; }

 protected:
  virtual void on_reopened() = 0;
  virtual void on_bytes(std::span<const std::uint8_t> bytes, MonoTime t) = 0;

 private:
  const char* name_;
  bridge::serial::SerialLink link_;
  bridge::serial::LinkState logged_ = bridge::serial::LinkState::kClosed;
  std::uint64_t state_changes_ = 0;
};

class ImuReader final : public SerialSensorReader {
 public:
  ImuReader(const DaemonConfig& cfg, Channels& ch, const Clock& clock,
            bridge::serial::Sleeper& sleeper = bridge::serial::SteadySleeper::instance());

 private:
  struct Out final : bridge::imu::SampleListener {
    explicit Out(Channels& c) : ch(&c), window(c.imu_window) {}
    Channels* ch;
    bridge::imu::Mounting mounting;  // sensor axes -> vehicle frame
    ImuWindowWriter window;          // ch.imu_window
    void on_sample(const bridge::imu::ImuSample& sensor_frame) override;
  };
  void on_reopened() override;
  void on_bytes(std::span<const std::uint8_t> bytes, MonoTime t) override;

  Channels& ch_;
  Out out_;
  bridge::imu::witmotion::WitMotionParser parser_;
  bridge::imu::ImuAssembler assembler_;
  std::uint64_t offset_ = 0;
};

class GpsReader final : public SerialSensorReader {
 public:
  GpsReader(const DaemonConfig& cfg, Channels& ch, const Clock& clock,
            bridge::serial::Sleeper& sleeper = bridge::serial::SteadySleeper::instance());

 private:
  struct Out final : bridge::gps::FixListener {
    Channels* ch = nullptr;
    void on_fix(const bridge::gps::GnssFix& f) override;
  };
  void on_reopened() override;
  void on_bytes(std::span<const std::uint8_t> bytes, MonoTime t) override;

  Channels& ch_;
  Out out_;
  bridge::gps::GnssDecoder decoder_;
  std::uint64_t offset_ = 0;
};

}  // namespace cahsor::daemon
