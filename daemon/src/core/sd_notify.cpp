#include "cahsor/daemon/sd_notify.hpp"

#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <utility>

namespace cahsor::daemon {

SdNotifier SdNotifier::from_environment() {
  const char* sock = std::getenv("NOTIFY_SOCKET");
  if (sock == nullptr || *sock == '\0') return {};
  Duration wd{};
  std::string err;
  if (const char* usec = std::getenv("WATCHDOG_USEC")) {
    char* end = nullptr;
    const unsigned long long v = std::strtoull(usec, &end, 10);
    bool mine = true;
    if (const char* pid = std::getenv("WATCHDOG_PID")) {
      mine = std::strtoll(pid, nullptr, 10) == static_cast<long long>(getpid());
    }
    if (end == usec || *end != '\0' || v == 0) {
      err = std::string("WATCHDOG_USEC='") + usec + "' is not a positive integer";
    } else if (mine) {
      wd = std::chrono::microseconds{v};
    }
  }
  SdNotifier n(sock, wd);
  if (!err.empty()) n.error_ = err;
  return n;
}

SdNotifier::SdNotifier(std::string socket_path, Duration watchdog)
    : path_(std::move(socket_path)), watchdog_(watchdog) {
  fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) error_ = std::string("socket(AF_UNIX): ") + std::strerror(errno);
}

SdNotifier::~SdNotifier() {
  if (fd_ >= 0) ::close(fd_);
}

SdNotifier::SdNotifier(SdNotifier&& o) noexcept
    : path_(std::move(o.path_)),
      watchdog_(o.watchdog_),
      fd_(std::exchange(o.fd_, -1)),
      error_(std::move(o.error_)) {
  o.path_.clear();
}

SdNotifier& SdNotifier::operator=(SdNotifier&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(o.path_);
    o.path_.clear();
    watchdog_ = o.watchdog_;
    fd_ = std::exchange(o.fd_, -1);
    error_ = std::move(o.error_);
  }
  return *this;
}

bool SdNotifier::send(std::string_view message) {
  if (path_.empty()) return true;
  if (fd_ < 0) return false;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path)) {
    error_ = "NOTIFY_SOCKET path too long: " + path_;
    return false;
  }
  std::memcpy(addr.sun_path, path_.data(), path_.size());
  socklen_t len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path_.size());
  if (path_[0] == '@') {
    addr.sun_path[0] = '\0';  // abstract namespace: no terminating NUL counted
  } else {
    len += 1;
  }
  // Never block: a notify socket nobody reads must not stall the daemon (the message is lost
  // and reported instead).
  const ssize_t n = ::sendto(fd_, message.data(), message.size(), MSG_NOSIGNAL | MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&addr), len);
  if (n < 0) {
    error_ = "sendto(" + path_ + "): " + std::strerror(errno);
    return false;
  }
  return true;
}

bool SdNotifier::status(std::string_view text) {
  char buf[256];
  const int n =
      std::snprintf(buf, sizeof buf, "STATUS=%.*s", static_cast<int>(text.size()), text.data());
  return send(std::string_view(buf, static_cast<std::size_t>(std::min<int>(n, sizeof buf - 1))));
}

}  // namespace cahsor::daemon
