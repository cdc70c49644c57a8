#pragma once
// The systemd notify protocol, implemented directly (no libsystemd): one datagram per message to
// the AF_UNIX socket named by $NOTIFY_SOCKET ("@..." = abstract namespace). See sd_notify(3) and
// systemd.service(5). READY=1 once the daemon is healthy (before that, EXTEND_TIMEOUT_USEC=
// while its threads progress), STATUS=<text> for `systemctl status`, WATCHDOG=1
// at most every WATCHDOG_USEC/2 and only while every critical thread makes progress, STOPPING=1.
// Without $NOTIFY_SOCKET every call is a successful no-op (running outside systemd).
// Sends never block. One instance per thread (error() is not synchronised).

#include <chrono>
#include <string>
#include <string_view>

#include "cahsor/bridge/clock.hpp"

namespace cahsor::daemon {

class SdNotifier {
 public:
  // Reads NOTIFY_SOCKET, WATCHDOG_USEC and WATCHDOG_PID (the watchdog is for us only when
  // WATCHDOG_PID is unset or our pid). Never throws; a bad variable disables that part and is
  // reported by error().
  static SdNotifier from_environment();
  SdNotifier() = default;
  SdNotifier(std::string socket_path, Duration watchdog);
  ~SdNotifier();
  SdNotifier(SdNotifier&& o) noexcept;
  SdNotifier& operator=(SdNotifier&& o) noexcept;
  SdNotifier(const SdNotifier&) = delete;
  SdNotifier& operator=(const SdNotifier&) = delete;

  bool enabled() const { return !path_.empty(); }
  // Zero when systemd does not watch us.
  Duration watchdog_interval() const { return watchdog_; }
  const std::string& error() const { return error_; }

  // Each returns false when the datagram could not be sent (errno text in error()).
  bool send(std::string_view message);
  bool ready() { return send("READY=1"); }
  bool watchdog() { return send("WATCHDOG=1"); }
  bool stopping() { return send("STOPPING=1"); }
  bool status(std::string_view text);

 private:
  std::string path_;
  Duration watchdog_{};
  int fd_ = -1;
  std::string error_;
};

}  // namespace cahsor::daemon
