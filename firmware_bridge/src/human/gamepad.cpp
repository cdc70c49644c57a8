#include "cahsor/bridge/human/gamepad.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace cahsor::bridge::human {

GamepadMapper::GamepadMapper(GamepadConfig config) : config_(std::move(config)) {}

void GamepadMapper::reset() {
  speed_raw_ = 0;
  steer_raw_ = 0;
  deadman_ = false;
  autonomy_ = false;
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
  } else if (t == JS_EVENT_BUTTON && config_.autonomy_button >= 0 &&
             e.number == config_.autonomy_button) {
    autonomy_ = e.value != 0;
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
  } else if (e.type == EV_KEY && config_.autonomy_button >= 0 &&
             e.code == config_.autonomy_button) {
    autonomy_ = e.value != 0;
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
  c.autonomy = autonomy_;
  return c;
}

GamepadSource::GamepadSource(GamepadConfig config, const Clock& clock)
    : mapper_(std::move(config)), clock_(&clock), backoff_(mapper_.config().reopen_min) {
  last_error_.reserve(kErrorCapacity);
  next_attempt_ = clock_->now();
}

void GamepadSource::set_error(const char* what, int err) {
  char text[kErrorCapacity];
  const char* path = mapper_.config().path.c_str();
  if (err != 0) {
    char why[128];
    // GNU strerror_r (thread-safe, unlike strerror) returns the text, maybe not in `why`.
    std::snprintf(text, sizeof text, "%s %s: %s", what, path, ::strerror_r(err, why, sizeof why));
  } else {
    std::snprintf(text, sizeof text, "%s %s", what, path);
  }
  last_error_.assign(text);  // fits the reserved capacity (snprintf truncates)
}

GamepadSource::~GamepadSource() {
  if (fd_ >= 0) ::close(fd_);
}

void GamepadSource::try_open() {
  const auto& cfg = mapper_.config();
  int fd = ::open(cfg.path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  const int open_errno = errno;
  const MonoTime now = clock_->now();
  if (fd < 0) {
    ++counters_.open_failures;
    set_error("cannot open", open_errno);
    if (state_ == GamepadState::kClosed) state_ = GamepadState::kLost;
    next_attempt_ = now + backoff_;
    backoff_ = std::min<Duration>(backoff_ * 2, cfg.reopen_max);
    return;
  }
  fd_ = fd;
  state_ = GamepadState::kOpen;
  last_report_ = clock_->now();  // the first republish one period after the open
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

void GamepadSource::lost(const char* what, int err) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  state_ = GamepadState::kLost;
  ++counters_.losses;
  set_error(what, err);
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
  const MonoTime due = last_report_ + mapper_.config().republish_period;
  const auto until_due =
      std::chrono::duration_cast<std::chrono::milliseconds>(due - clock_->now()).count();
  const int wait_ms =
      static_cast<int>(std::clamp<std::int64_t>(until_due, 0, std::max(timeout_ms, 0)));
  pollfd pfd{fd_, POLLIN, 0};
  const int r = ::poll(&pfd, 1, wait_ms);
  if (r <= 0) return republish_if_due();
  const bool hup = pfd.revents & (POLLHUP | POLLERR | POLLNVAL);
  bool changed = false;
  MonoTime stamp{};
  if (pfd.revents & POLLIN) {
    const ssize_t n = ::read(fd_, buf_.data() + buf_len_, buf_.size() - buf_len_);
    const int read_errno = errno;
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
    } else if (n == 0 || (read_errno != EAGAIN && read_errno != EINTR)) {
      if (n == 0) {
        lost("end of file on", 0);
      } else {
        lost("read error on", read_errno);
      }
      ++counters_.commands;
      HumanCommand c = mapper_.command(clock_->now(), ++seq_);
      return c;  // deadman released
    }
  } else if (hup) {
    lost("hang-up on", 0);
    ++counters_.commands;
    return mapper_.command(clock_->now(), ++seq_);
  }
  if (!changed) return republish_if_due();
  ++counters_.commands;
  last_report_ = stamp;
  return mapper_.command(stamp, ++seq_);
}

std::optional<HumanCommand> GamepadSource::republish_if_due() {
  const MonoTime now = clock_->now();
  if (state_ != GamepadState::kOpen || now < last_report_ + mapper_.config().republish_period)
    return std::nullopt;
  ++counters_.commands;
  ++counters_.republished;
  last_report_ = now;
  return mapper_.command(now, ++seq_);
}

}  // namespace cahsor::bridge::human
