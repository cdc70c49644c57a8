#pragma once
// cahsord: the threads of daemon/README.md "Threads and data flow" around one ControlCore.
//   can_rx     CAN receive: Hunter feedback -> vehicle mailbox; RC 0x241 -> human mailbox (rc)
//   imu, gps   serial sensors -> sample rings + last-reception times
//   human      gamepad or LCM teleop -> human mailbox (absent for the RC source)
//   camera     newest frame -> frame cell (TripleBuffer) + last-reception time (camera enabled)
//   perception frame cell -> ground patches (PatchExtractor) -> patch cell for the learned filter
//              + CAHSOR_PERCEPTION (started only with a camera; health reports it off otherwise)
//   control    SCHED_FIFO, 50 Hz absolute-time: supervisor + envelope -> final transmit check
//              -> 0x421/0x441/0x111
//   supervisor stall detection, systemd notify (READY, STATUS, WATCHDOG gated on progress)
//   telemetry  rings -> LCM
// The learned CAHSOR filter (a CommandFilter reading the patch cell) lands with the models; no
// model runs in the perception thread today.
//
// Test-only fault hook, compiled only with CMake CAHSOR_TEST_HOOKS=ON (never in a shipped
// binary): CAHSOR_TEST_STALL=<thread>:<ms> makes that thread stop making progress <ms> after
// start (it keeps sleeping, so the watchdog path is exercised exactly as a hang).
//
// Shutdown (SIGTERM/SIGINT): the supervisor stops under control in whatever state it is in; main
// waits until the command is zero at measured standstill (control.shutdown_timeout at most),
// then the control thread sends a final zero 0x111 and every thread stops.

#include <memory>

#include "cahsor/daemon/config.hpp"

namespace cahsor::daemon {

class Daemon {
 public:
  // Opens the CAN port and the sensors' configuration; throws std::runtime_error with a message
  // naming what failed (the CAN uri, the device).
  explicit Daemon(DaemonConfig cfg);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  // Runs until SIGTERM/SIGINT; returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cahsor::daemon
