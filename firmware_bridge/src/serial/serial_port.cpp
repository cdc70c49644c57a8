#include "cahsor/bridge/serial/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <utility>

namespace cahsor::bridge::serial {

namespace {

std::string describe(const std::string& what, const std::string& path, int err) {
  return what + " " + path + ": " + errno_text(err);
}

bool is_hangup_errno(int err) {
  return err == EIO || err == ENXIO || err == ENODEV;
}

}  // namespace

std::string errno_text(int err) {
  char buf[128];
  return ::strerror_r(err, buf, sizeof buf);  // GNU: returns the text (buf or a static string)
}

bool baud_to_speed(int baud, unsigned int& speed) {
  struct Entry {
    int baud;
    speed_t speed;
  };
  static constexpr Entry kTable[] = {
      {1200, B1200},       {2400, B2400},       {4800, B4800},       {9600, B9600},
      {19200, B19200},     {38400, B38400},     {57600, B57600},     {115200, B115200},
      {230400, B230400},   {460800, B460800},   {500000, B500000},   {576000, B576000},
      {921600, B921600},   {1000000, B1000000}, {1152000, B1152000}, {1500000, B1500000},
      {2000000, B2000000}, {3000000, B3000000}, {4000000, B4000000},
  };
  for (const auto& e : kTable) {
    if (e.baud == baud) {
      speed = e.speed;
      return true;
    }
  }
  return false;
}

SerialPort::~SerialPort() {
  close();
}

SerialPort::SerialPort(SerialPort&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), last_errno_(other.last_errno_) {}

SerialPort& SerialPort::operator=(SerialPort&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = std::exchange(other.fd_, -1);
    last_errno_ = other.last_errno_;
  }
  return *this;
}

bool SerialPort::open(const SerialConfig& config, std::string* error) {
  close();
  unsigned int speed = 0;
  if (!baud_to_speed(config.baud, speed)) {
    if (error) {
      *error = "unsupported baud rate " + std::to_string(config.baud) + " for " + config.path;
    }
    last_errno_ = EINVAL;
    return false;
  }
  int fd = ::open(config.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    last_errno_ = errno;
    if (error) *error = describe("cannot open", config.path, last_errno_);
    return false;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    last_errno_ = errno;
    if (error) *error = describe("not a terminal (tcgetattr)", config.path, last_errno_);
    ::close(fd);
    return false;
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
  tio.c_cflag = (tio.c_cflag & ~CSIZE) | CS8;
  tio.c_iflag &= ~(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    last_errno_ = errno;
    if (error) *error = describe("cannot configure (tcsetattr)", config.path, last_errno_);
    ::close(fd);
    return false;
  }
  if (config.exclusive && ::ioctl(fd, TIOCEXCL) != 0) {
    last_errno_ = errno;
    if (error) {
      *error = describe("cannot get exclusive access (TIOCEXCL)", config.path, last_errno_);
    }
    ::close(fd);
    return false;
  }
  ::tcflush(fd, TCIFLUSH);  // stale bytes from before the open are not this session's
  fd_ = fd;
  last_errno_ = 0;
  return true;
}

void SerialPort::close() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);  // after a hang-up close() may report EIO; the fd is released regardless
    fd_ = -1;
  }
}

ReadStatus SerialPort::read(std::span<std::uint8_t> buf, int timeout_ms, std::size_t& n,
                            MonoTime& rx_time, const Clock& clock) {
  n = 0;
  if (fd_ < 0) return ReadStatus::kNotOpen;
  pollfd pfd{fd_, POLLIN, 0};
  int r = ::poll(&pfd, 1, timeout_ms);
  if (r < 0) {
    last_errno_ = errno;
    return errno == EINTR ? ReadStatus::kTimeout : ReadStatus::kError;
  }
  if (r == 0) return ReadStatus::kTimeout;
  if (pfd.revents & POLLNVAL) {
    last_errno_ = EBADF;
    return ReadStatus::kHangUp;
  }
  // Read first even with POLLHUP: bytes sent just before the hang-up are still delivered.
  if (pfd.revents & POLLIN) {
    ssize_t got = ::read(fd_, buf.data(), buf.size());
    rx_time = clock.now();
    if (got > 0) {
      n = static_cast<std::size_t>(got);
      return ReadStatus::kData;
    }
    if (got == 0) {
      last_errno_ = 0;
      return ReadStatus::kHangUp;
    }
    last_errno_ = errno;
    if (errno == EAGAIN || errno == EINTR) return ReadStatus::kTimeout;
    return is_hangup_errno(errno) ? ReadStatus::kHangUp : ReadStatus::kError;
  }
  if (pfd.revents & (POLLHUP | POLLERR)) {
    last_errno_ = EIO;
    return ReadStatus::kHangUp;
  }
  return ReadStatus::kTimeout;
}

bool SerialPort::write(std::span<const std::uint8_t> bytes, int timeout_ms) {
  if (fd_ < 0) return false;
  std::size_t done = 0;
  while (done < bytes.size()) {
    ssize_t w = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno == EAGAIN) {
      pollfd pfd{fd_, POLLOUT, 0};
      int r = ::poll(&pfd, 1, timeout_ms);
      if (r <= 0 || (pfd.revents & (POLLHUP | POLLERR | POLLNVAL))) {
        last_errno_ = r == 0 ? ETIMEDOUT : EIO;
        return false;
      }
      continue;
    }
    last_errno_ = errno;
    return false;
  }
  return true;
}

const char* to_string(LinkState s) {
  switch (s) {
    case LinkState::kClosed:
      return "closed";
    case LinkState::kOpen:
      return "open";
    case LinkState::kLost:
      return "lost";
  }
  return "?";
}

SerialLink::SerialLink(SerialConfig config, const Clock& clock)
    : config_(std::move(config)), clock_(&clock), backoff_(config_.reopen_min) {
  state_since_ = clock_->now();
  next_attempt_ = state_since_;
}

void SerialLink::try_open() {
  ++counters_.open_attempts;
  std::string err;
  MonoTime now = clock_->now();
  if (port_.open(config_, &err)) {
    ++counters_.opens;
    state_ = LinkState::kOpen;
    state_since_ = now;
    backoff_ = config_.reopen_min;
    reopened_ = true;
    return;
  }
  ++counters_.open_failures;
  last_error_ = err;
  if (state_ == LinkState::kClosed) {
    // The device was never there: report it lost so the consumer sees why there is no data.
    state_ = LinkState::kLost;
    state_since_ = now;
  }
  next_attempt_ = now + backoff_;
  backoff_ = std::min<Duration>(backoff_ * 2, config_.reopen_max);
}

void SerialLink::mark_lost(const std::string& why) {
  port_.close();
  ++counters_.hangups;
  last_error_ = why;
  state_ = LinkState::kLost;
  state_since_ = clock_->now();
  // The first retry waits reopen_min: a replugged USB device needs a moment to settle.
  backoff_ = config_.reopen_min;
  next_attempt_ = state_since_ + backoff_;
}

LinkState SerialLink::poll(int timeout_ms, Chunk& chunk) {
  chunk.bytes = {};
  if (state_ != LinkState::kOpen) {
    MonoTime now = clock_->now();
    if (now >= next_attempt_) try_open();
    if (state_ != LinkState::kOpen) {
      // Wait a little (bounded by the timeout and the next attempt) so a caller's loop does not
      // spin; the wait uses poll() with no fds, which a ManualClock test keeps at 0 ms.
      auto until = std::chrono::duration_cast<std::chrono::milliseconds>(next_attempt_ - now);
      int wait = static_cast<int>(std::clamp<std::int64_t>(until.count(), 0, timeout_ms));
      if (wait > 0) ::poll(nullptr, 0, wait);
      return state_;
    }
  }
  std::size_t n = 0;
  MonoTime t{};
  ReadStatus st = port_.read(std::span<std::uint8_t>(buf_, sizeof buf_), timeout_ms, n, t, *clock_);
  switch (st) {
    case ReadStatus::kData:
      chunk.bytes = std::span<const std::uint8_t>(buf_, n);
      chunk.rx_time = t;
      chunk.stream_offset = counters_.bytes_rx;
      counters_.bytes_rx += n;
      ++counters_.chunks_rx;
      break;
    case ReadStatus::kTimeout:
      break;
    case ReadStatus::kHangUp:
      mark_lost("hang-up on " + config_.path +
                (port_.last_errno() ? std::string(": ") + errno_text(port_.last_errno()) : ""));
      break;
    case ReadStatus::kError:
      ++counters_.read_errors;
      mark_lost("read error on " + config_.path + ": " + errno_text(port_.last_errno()));
      break;
    case ReadStatus::kNotOpen:
      mark_lost("not open: " + config_.path);
      break;
  }
  return state_;
}

bool SerialLink::write(std::span<const std::uint8_t> bytes) {
  if (state_ != LinkState::kOpen) return false;
  if (!port_.write(bytes)) {
    ++counters_.write_errors;
    return false;
  }
  counters_.bytes_tx += bytes.size();
  return true;
}

}  // namespace cahsor::bridge::serial
