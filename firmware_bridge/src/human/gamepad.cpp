#include "cahsor/bridge/human/gamepad.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace cahsor::bridge::human {

namespace {
std::string errno_text(int err) {  // strerror() is not thread-safe
  char buf[128];
  return ::strerror_r(err, buf, sizeof buf);
}
}  // namespace

GamepadMapper::GamepadMapper(GamepadConfig config) : config_(std::move(config)) {}

void GamepadMapper::reset() {
  speed_raw_ = 0;
  steer_raw_ = 0;
  deadman_ = false;
}

void GamepadMapper::set_axis_range(int axis, int min, int max) {
  if (max <= min) return;
  if (axis == config_.speed_axis.axis) {
    config_.speed_axis.min = min;
    config_.speed_axis.max = max;
  }
  if (axis == config_.steer_axis.axis) {
    config_.steer_axis.min = min;
    config_.steer_axis.max = max;
  }
}

double GamepadMapper::normalised(const AxisMapping& m, int raw) const {
  if (m.max <= m.min) return 0.0;
  const double centre = 0.5 * (static_cast<double>(m.min) + m.max);
  const double half = 0.5 * (static_cast<double>(m.max) - m.min);
  const double x = std::clamp((raw - centre) / half, -1.0, 1.0);
  return apply_deadband(m.sign * x, config_.deadband);
}

bool GamepadMapper::on_event(const js_event& e) {
  const std::uint8_t t = e.type & ~JS_EVENT_INIT;  // initial-state events count the same
  if (t == JS_EVENT_AXIS) {
    if (e.number == config_.speed_axis.axis) {
      speed_raw_ = e.value;
      return true;
    }
    if (e.number == config_.steer_axis.axis) {
      steer_raw_ = e.value;
      return true;
    }
  } else if (t == JS_EVENT_BUTTON && e.number == config_.deadman_button) {
    deadman_ = e.value != 0;
    return true;
  }
  return false;
}

bool GamepadMapper::on_event(const input_event& e) {
  if (e.type == EV_ABS) {
    if (e.code == config_.speed_axis.axis) {
      speed_raw_ = e.value;
      return true;
    }
    if (e.code == config_.steer_axis.axis) {
      steer_raw_ = e.value;
      return true;
    }
  } else if (e.type == EV_KEY && e.code == config_.deadman_button) {
    deadman_ = e.value != 0;  // 1 press, 2 autorepeat, 0 release
    return true;
  }
  return false;
}

HumanCommand GamepadMapper::command(MonoTime stamp, std::uint64_t seq) const {
  HumanCommand c;
  c.stamp = stamp;
  c.seq = seq;
  c.source = HumanSource::kGamepad;
  c.speed_mps = normalised(config_.speed_axis, speed_raw_) * config_.max_speed_mps;
  c.steer_rad = normalised(config_.steer_axis, steer_raw_) * config_.max_steer_rad;
  c.enabled = deadman_;
  return c;
}

GamepadSource::GamepadSource(GamepadConfig config, const Clock& clock)
    : mapper_(std::move(config)), clock_(&clock), backoff_(mapper_.config().reopen_min) {
  next_attempt_ = clock_->now();
}

GamepadSource::~GamepadSource() {
  if (fd_ >= 0) ::close(fd_);
}

void GamepadSource::try_open() {
  const auto& cfg = mapper_.config();
  int fd = ::open(cfg.path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  const MonoTime now = clock_->now();
  if (fd < 0) {
    ++counters_.open_failures;
    last_error_ = "cannot open " + cfg.path + ": " + errno_text(errno);
    if (state_ == GamepadState::kClosed) state_ = GamepadState::kLost;
    next_attempt_ = now + backoff_;
    backoff_ = std::min<Duration>(backoff_ * 2, cfg.reopen_max);
    return;
  }
  fd_ = fd;
  state_ = GamepadState::kOpen;
  backoff_ = cfg.reopen_min;
  buf_len_ = 0;
  ++counters_.opens;
  if (cfg.api == GamepadApi::kEvdev) {
    // Real evdev devices report each axis range; a FIFO in a test does not (ioctl fails).
    for (const AxisMapping* m : {&cfg.speed_axis, &cfg.steer_axis}) {
      input_absinfo info{};
      if (::ioctl(fd_, EVIOCGABS(m->axis), &info) == 0 && info.maximum > info.minimum) {
        mapper_.set_axis_range(m->axis, info.minimum, info.maximum);
      }
    }
  }
}

void GamepadSource::lost(const std::string& why) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  state_ = GamepadState::kLost;
  ++counters_.losses;
  last_error_ = why;
  mapper_.reset();
  backoff_ = mapper_.config().reopen_min;
  next_attempt_ = clock_->now() + backoff_;
}

std::optional<HumanCommand> GamepadSource::poll(int timeout_ms) {
  if (state_ != GamepadState::kOpen) {
    if (clock_->now() >= next_attempt_) try_open();
    if (state_ != GamepadState::kOpen) {
      ::poll(nullptr, 0, std::min(timeout_ms, 10));
      return std::nullopt;
    }
  }
  pollfd pfd{fd_, POLLIN, 0};
  const int r = ::poll(&pfd, 1, timeout_ms);
  if (r <= 0) return std::nullopt;
  const bool hup = pfd.revents & (POLLHUP | POLLERR | POLLNVAL);
  bool changed = false;
  MonoTime stamp{};
  if (pfd.revents & POLLIN) {
    const ssize_t n = ::read(fd_, buf_.data() + buf_len_, buf_.size() - buf_len_);
    stamp = clock_->now();
    if (n > 0) {
      buf_len_ += static_cast<std::size_t>(n);
      const std::size_t ev =
          mapper_.config().api == GamepadApi::kJoystick ? sizeof(js_event) : sizeof(input_event);
      std::size_t off = 0;
      for (; off + ev <= buf_len_; off += ev) {
        ++counters_.events;
        if (ev == sizeof(js_event)) {
          js_event e;
          std::memcpy(&e, buf_.data() + off, sizeof e);
          changed |= mapper_.on_event(e);
        } else {
          input_event e;
          std::memcpy(&e, buf_.data() + off, sizeof e);
          changed |= mapper_.on_event(e);
        }
      }
      if (off < buf_len_) ++counters_.short_reads;
      std::memmove(buf_.data(), buf_.data() + off, buf_len_ - off);
      buf_len_ -= off;
    } else if (n == 0 || (errno != EAGAIN && errno != EINTR)) {
      lost(n == 0 ? "end of file on " + mapper_.config().path
                  : "read error on " + mapper_.config().path + ": " + errno_text(errno));
      ++counters_.commands;
      HumanCommand c = mapper_.command(clock_->now(), ++seq_);
      return c;  // deadman released
    }
  } else if (hup) {
    lost("hang-up on " + mapper_.config().path);
    ++counters_.commands;
    return mapper_.command(clock_->now(), ++seq_);
  }
  if (!changed) return std::nullopt;
  ++counters_.commands;
  return mapper_.command(stamp, ++seq_);
}

}  // namespace cahsor::bridge::human
