#include "cahsor/bridge/serial/serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <utility>

namespace cahsor::bridge::serial {

namespace {

// Capacity reserved for error texts: assigning a shorter text never allocates.
constexpr std::size_t kErrorCapacity = 256;

// GNU strerror_r: returns the text (in buf or a static string); thread-safe, no allocation.
const char* errno_cstr(int err, char* buf, std::size_t n) {
  return ::strerror_r(err, buf, n);
}

void describe(std::string* out, const char* what, const std::string& path, int err) {
  if (out == nullptr) return;
  char ebuf[128];
  char text[kErrorCapacity];
  std::snprintf(text, sizeof text, "%s %s: %s", what, path.c_str(),
                errno_cstr(err, ebuf, sizeof ebuf));
  out->assign(text);
}

bool is_hangup_errno(int err) {
  return err == EIO || err == ENXIO || err == ENODEV;
}

}  // namespace

std::string errno_text(int err) {
  char buf[128];
  return errno_cstr(err, buf, sizeof buf);
}

void SteadySleeper::sleep_for(Duration d) {
  if (d <= Duration::zero()) return;
  const std::int64_t ns = d.count();
  const timespec ts{static_cast<time_t>(ns / 1000000000), static_cast<long>(ns % 1000000000)};
  ::clock_nanosleep(CLOCK_MONOTONIC, 0, &ts, nullptr);  // EINTR: the caller's loop comes back
}

SteadySleeper& SteadySleeper::instance() {
  static SteadySleeper s;
  return s;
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
      char text[kErrorCapacity];
      std::snprintf(text, sizeof text, "unsupported baud rate %d for %s", config.baud,
                    config.path.c_str());
      error->assign(text);
    }
    last_errno_ = EINVAL;
    return false;
  }
  int fd = ::open(config.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    last_errno_ = errno;
    describe(error, "cannot open", config.path, last_errno_);
    return false;
  }
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    last_errno_ = errno;
    describe(error, "not a terminal (tcgetattr)", config.path, last_errno_);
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
    describe(error, "cannot configure (tcsetattr)", config.path, last_errno_);
    ::close(fd);
    return false;
  }
  if (config.exclusive && ::ioctl(fd, TIOCEXCL) != 0) {
    last_errno_ = errno;
    describe(error, "cannot get exclusive access (TIOCEXCL)", config.path, last_errno_);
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

SerialLink::SerialLink(SerialConfig config, const Clock& clock, Sleeper& sleeper)
    : config_(std::move(config)), clock_(&clock), sleeper_(&sleeper), backoff_(config_.reopen_min) {
  last_error_.reserve(kErrorCapacity);
  state_since_ = clock_->now();
  next_attempt_ = state_since_;
}

void SerialLink::set_error(const char* fmt, ...) {
  char text[kErrorCapacity];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(text, sizeof text, fmt, ap);
  va_end(ap);
  last_error_.assign(text);
}

void SerialLink::try_open() {
  ++counters_.open_attempts;
  const MonoTime now = clock_->now();
  if (port_.open(config_, &last_error_)) {
    ++counters_.opens;
    state_ = LinkState::kOpen;
    state_since_ = now;
    backoff_ = config_.reopen_min;
    reopened_ = true;
    return;
  }
  ++counters_.open_failures;
  if (state_ == LinkState::kClosed) {
    // The device was never there: report it lost so the consumer sees why there is no data.
    state_ = LinkState::kLost;
    state_since_ = now;
  }
  next_attempt_ = now + backoff_;
  backoff_ = std::min<Duration>(backoff_ * 2, config_.reopen_max);
}

void SerialLink::mark_lost() {
  port_.close();
  ++counters_.hangups;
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
    if (now >= next_attempt_) {
      try_open();
      now = clock_->now();
    }
    if (state_ != LinkState::kOpen) {
      // Block until the next attempt (at most the timeout): the caller's loop runs about once
      // per timeout while the device is absent. Exact nanoseconds, never rounded down to a
      // zero wait (a millisecond poll() timeout truncated the last fraction into a busy loop).
      const Duration wait =
          std::min<Duration>(next_attempt_ - now, std::chrono::milliseconds{timeout_ms});
      if (wait > Duration::zero()) sleeper_->sleep_for(wait);
      return state_;
    }
  }
  std::size_t n = 0;
  MonoTime t{};
  ReadStatus st = port_.read(std::span<std::uint8_t>(buf_, sizeof buf_), timeout_ms, n, t, *clock_);
  char ebuf[128];
  const int err = port_.last_errno();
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
      set_error("hang-up on %s%s%s", config_.path.c_str(), err ? ": " : "",
                err ? errno_cstr(err, ebuf, sizeof ebuf) : "");
      mark_lost();
      break;
    case ReadStatus::kError:
      ++counters_.read_errors;
      set_error("read error on %s: %s", config_.path.c_str(), errno_cstr(err, ebuf, sizeof ebuf));
      mark_lost();
      break;
    case ReadStatus::kNotOpen:
      set_error("not open: %s", config_.path.c_str());
      mark_lost();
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
