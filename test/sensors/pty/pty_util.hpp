#pragma once
// A pseudo-terminal that plays a serial device: the test owns the master side and a stable
// symlink path to the slave. unplug() = close the master and remove the link (what a USB
// adapter's disappearance looks like to the reader: hang-up, then ENOENT on reopen);
// plug() = a new pty behind the same path.
#include <fcntl.h>
#include <poll.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <span>
#include <stdexcept>
#include <string>

namespace sensors_test {

class FakeSerialDevice {
 public:
  explicit FakeSerialDevice(std::string link) : link_(std::move(link)) {}
  ~FakeSerialDevice() { unplug(); }
  FakeSerialDevice(const FakeSerialDevice&) = delete;
  FakeSerialDevice& operator=(const FakeSerialDevice&) = delete;

  void plug() {
    int master = -1, slave = -1;
    char name[256];
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) {
      throw std::runtime_error(std::string("openpty: ") + std::strerror(errno));
    }
    termios t{};
    ::tcgetattr(slave, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(slave, TCSANOW, &t);
    ::tcgetattr(master, &t);
    ::cfmakeraw(&t);
    ::tcsetattr(master, TCSANOW, &t);
    ::close(slave);  // the reader opens the slave through the link
    std::filesystem::remove(link_);
    std::filesystem::create_symlink(name, link_);
    master_ = master;
  }

  void unplug() {
    if (master_ >= 0) ::close(master_);
    master_ = -1;
    std::error_code ec;
    std::filesystem::remove(link_, ec);
  }

  bool write_all(std::span<const std::uint8_t> b) {
    std::size_t done = 0;
    while (done < b.size()) {
      ssize_t w = ::write(master_, b.data() + done, b.size() - done);
      if (w > 0) {
        done += static_cast<std::size_t>(w);
      } else if (w < 0 && (errno == EAGAIN || errno == EINTR)) {
        pollfd p{master_, POLLOUT, 0};
        ::poll(&p, 1, 10);
      } else {
        return false;
      }
    }
    return true;
  }

  // Reads what the reader wrote to the device (e.g. configuration commands).
  std::size_t read_some(std::uint8_t* buf, std::size_t n, int timeout_ms) {
    pollfd p{master_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0 || !(p.revents & POLLIN)) return 0;
    ssize_t r = ::read(master_, buf, n);
    return r > 0 ? static_cast<std::size_t>(r) : 0;
  }

  int master() const { return master_; }
  const std::string& link() const { return link_; }

 private:
  std::string link_;
  int master_ = -1;
};

inline std::string temp_dir(const std::string& tag) {
  auto d = std::filesystem::temp_directory_path() / (tag + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

}  // namespace sensors_test
