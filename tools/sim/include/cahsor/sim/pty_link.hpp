#pragma once
// A pseudo-terminal that plays a USB serial sensor: the simulator holds the master, the daemon
// opens the slave through a stable symlink (e.g. /tmp/hunter-sim/imu). unplug() closes the master
// and removes the link (the reader sees POLLHUP / EIO, like a pulled USB cable); plug() makes a
// new pty and points the link at it again. Writes never block: bytes the reader does not drain
// are dropped and counted, as a UART would lose them.

#include <cstdint>
#include <span>
#include <string>

namespace cahsor::sim {

class PtyLink {
 public:
  explicit PtyLink(std::string link_path);
  ~PtyLink();
  PtyLink(const PtyLink&) = delete;
  PtyLink& operator=(const PtyLink&) = delete;
  void plug();  // throws std::runtime_error naming the failed call
  void unplug();
  bool plugged() const { return master_ >= 0; }
  void write(std::span<const std::uint8_t> bytes);
  const std::string& link() const { return link_; }
  std::uint64_t dropped_bytes() const { return dropped_; }

 private:
  std::string link_, slave_;
  int master_ = -1, slave_keep_ = -1;
  std::uint64_t dropped_ = 0;
};

}  // namespace cahsor::sim
