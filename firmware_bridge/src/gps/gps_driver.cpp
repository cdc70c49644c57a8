#include "cahsor/bridge/gps/gps_driver.hpp"

namespace cahsor::bridge::gps {

GpsDriver::GpsDriver(const GpsConfig& config, FixListener& out, const Clock& clock)
    : config_(config), link_(config.port, clock), decoder_(out, config.decoder) {}

serial::LinkState GpsDriver::poll(int timeout_ms) {
  serial::SerialLink::Chunk chunk;
  serial::LinkState st = link_.poll(timeout_ms, chunk);
  if (link_.take_reopened()) {
    decoder_.reset();  // a partial frame from the previous session must not join the new one
    if (!config_.on_open_bytes.empty()) link_.write(config_.on_open_bytes);
  }
  if (!chunk.bytes.empty()) {
    decoder_.feed(chunk.bytes, chunk.rx_time);
    const auto& fs = decoder_.framer_stats();
    const std::uint64_t packets = fs.ubx_frames + fs.nmea_frames + fs.rtcm_frames;
    const std::uint64_t errors = fs.ubx_checksum_errors + fs.ubx_oversize +
                                 fs.nmea_checksum_errors + fs.nmea_malformed + fs.rtcm_crc_errors;
    link_.note_packet(packets - packets_noted_);
    link_.note_packet_error(errors - errors_noted_);
    packets_noted_ = packets;
    errors_noted_ = errors;
  }
  return st;
}

}  // namespace cahsor::bridge::gps
