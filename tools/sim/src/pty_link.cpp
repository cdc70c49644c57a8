#include "cahsor/sim/pty_link.hpp"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace cahsor::sim {

PtyLink::PtyLink(std::string link_path) : link_(std::move(link_path)) {}

PtyLink::~PtyLink() {
  unplug();
}

void PtyLink::plug() {
  if (master_ >= 0) return;
  int m = -1, s = -1;
  char name[256] = {0};
  if (openpty(&m, &s, name, nullptr, nullptr) != 0) {
    throw std::runtime_error(std::string("openpty: ") + std::strerror(errno));
  }
  termios tio{};
  tcgetattr(s, &tio);
  cfmakeraw(&tio);
  tcsetattr(s, TCSANOW, &tio);
  tcgetattr(m, &tio);
  cfmakeraw(&tio);
  tcsetattr(m, TCSANOW, &tio);
  fcntl(m, F_SETFL, fcntl(m, F_GETFL) | O_NONBLOCK);
  master_ = m;
  // Keep one slave fd open so writes before the reader opens are buffered, not EIO.
  slave_keep_ = s;
  slave_ = name;
  ::unlink(link_.c_str());
  if (::symlink(slave_.c_str(), link_.c_str()) != 0) {
    const std::string err = std::strerror(errno);
    unplug();
    throw std::runtime_error("symlink " + link_ + " -> " + slave_ + ": " + err);
  }
}

void PtyLink::unplug() {
  if (master_ < 0) return;
  ::unlink(link_.c_str());
  ::close(slave_keep_);
  ::close(master_);
  master_ = slave_keep_ = -1;
}

void PtyLink::write(std::span<const std::uint8_t> bytes) {
  if (master_ < 0) return;
  std::size_t off = 0;
  while (off < bytes.size()) {
    const ssize_t n = ::write(master_, bytes.data() + off, bytes.size() - off);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      dropped_ += bytes.size() - off;                        // EAGAIN: the reader is not draining
      if (slave_keep_ >= 0) tcflush(slave_keep_, TCIFLUSH);  // nobody reads: discard the backlog
      return;
    }
    off += static_cast<std::size_t>(n);
  }
}

}  // namespace cahsor::sim
