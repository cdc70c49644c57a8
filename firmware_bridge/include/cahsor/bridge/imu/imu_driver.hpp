#pragma once
// The WitMotion IMU on a serial port: SerialLink (reopen, lost state) -> WitMotionParser ->
// ImuAssembler -> Mounting -> the caller's SampleListener, in the vehicle frame. Runs in the
// caller's thread; poll() never blocks longer than its timeout and never throws.

#include <cstdint>
#include <vector>

#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/bridge/imu/witmotion.hpp"
#include "cahsor/bridge/serial/serial_port.hpp"

namespace cahsor::bridge::imu {

struct ImuConfig {
  serial::SerialConfig port{};  // path, baud (115200+ for 200 Hz; 230400 with quaternions)
  AssemblerConfig assembler{};
  MountingConfig mounting{};
  witmotion::DeviceSetup setup{};  // optional writes on every (re)open; off by default
};

class ImuDriver {
 public:
  ImuDriver(const ImuConfig& config, SampleListener& out,
            const Clock& clock = SteadyClock::instance());
  // One step: read what arrived (up to timeout_ms), emit complete samples. Returns the link state.
  serial::LinkState poll(int timeout_ms);
  const serial::SerialLink& link() const { return link_; }
  const witmotion::ParserStats& parser_stats() const { return parser_.stats(); }

 private:
  class Rotate final : public SampleListener {
   public:
    Rotate(const MountingConfig& m, SampleListener& out) : mounting_(m), out_(&out) {}
    void on_sample(const ImuSample& s) override { out_->on_sample(mounting_.to_vehicle(s)); }

   private:
    Mounting mounting_;
    SampleListener* out_;
  };

  ImuConfig config_;
  serial::SerialLink link_;
  witmotion::WitMotionParser parser_;
  Rotate rotate_;
  ImuAssembler assembler_;
  std::vector<std::uint8_t> setup_bytes_;
  std::uint64_t packets_noted_ = 0, errors_noted_ = 0;
};

}  // namespace cahsor::bridge::imu
