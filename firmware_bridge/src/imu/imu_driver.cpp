#include "cahsor/bridge/imu/imu_driver.hpp"

namespace cahsor::bridge::imu {

ImuDriver::ImuDriver(const ImuConfig& config, SampleListener& out, const Clock& clock)
    : config_(config),
      link_(config.port, clock),
      rotate_(config.mounting, out),
      assembler_(rotate_, config.assembler) {
  if (config_.setup.apply) witmotion::setup_sequence(config_.setup, setup_bytes_);
}

serial::LinkState ImuDriver::poll(int timeout_ms) {
  serial::SerialLink::Chunk chunk;
  serial::LinkState st = link_.poll(timeout_ms, chunk);
  if (link_.take_reopened()) {
    // A new device session: partial packets and the learned period belong to the old one.
    parser_.reset();
    assembler_.reset();
    if (!setup_bytes_.empty()) link_.write(setup_bytes_);
  }
  if (!chunk.bytes.empty()) {
    parser_.feed(chunk.bytes, chunk.rx_time, assembler_);
    const auto& ps = parser_.stats();
    std::uint64_t errors = ps.checksum_errors + ps.bad_types;
    link_.note_packet(ps.packets - packets_noted_);
    link_.note_packet_error(errors - errors_noted_);
    packets_noted_ = ps.packets;
    errors_noted_ = errors;
  }
  return st;
}

}  // namespace cahsor::bridge::imu
