#pragma once
// The u-blox receiver on a serial port: SerialLink (reopen, lost state) -> GnssFramer ->
// GnssDecoder -> the caller's FixListener. Runs in the caller's thread; poll() never blocks
// longer than its timeout and never throws. Optional byte strings (e.g. UBX CFG-VALSET frames)
// are written after every (re)open.

#include <cstdint>
#include <vector>

#include "cahsor/bridge/gps/gnss_fix.hpp"
#include "cahsor/bridge/serial/serial_port.hpp"

namespace cahsor::bridge::gps {

struct GpsConfig {
  serial::SerialConfig port{};
  GnssDecoderConfig decoder{};
  std::vector<std::uint8_t> on_open_bytes;  // sent verbatim after each (re)open; empty = none
};

class GpsDriver {
 public:
  GpsDriver(const GpsConfig& config, FixListener& out,
            const Clock& clock = SteadyClock::instance());
  serial::LinkState poll(int timeout_ms);
  const serial::SerialLink& link() const { return link_; }
  const DecoderStats& decoder_stats() const { return decoder_.stats(); }
  const FramerStats& framer_stats() const { return decoder_.framer_stats(); }

 private:
  GpsConfig config_;
  serial::SerialLink link_;
  GnssDecoder decoder_;
  std::uint64_t packets_noted_ = 0, errors_noted_ = 0;
};

}  // namespace cahsor::bridge::gps
