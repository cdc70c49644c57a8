#pragma once
// cahsord's composition root: makes the modules and the Channels they share, and runs each module's
// step() on its own thread through one ThreadRunner (daemon/README.md "Threads and data flow"):
//   can_rx     CanRx (can_rx.hpp): Hunter feedback -> vehicle; RC 0x241 -> human (rc source)
//   imu, gps   ImuReader / GpsReader (serial_sensors.hpp) -> sample rings, reception times,
//              the GNSS fix topic
//   human      HumanReader (human_reader.hpp): gamepad or LCM teleop -> human (absent for rc)
//   camera     CameraReader (camera_reader.hpp): newest frame -> frame cell, camera_t_ns,
//              camera.record_hz JPEG republishing (camera enabled)
//   perception Perception (perception.hpp): frame cell -> ground patches -> patch cell
//              + CAHSOR_PERCEPTION (started only with a camera; health reports it off otherwise)
//   control    ControlLoop (control_loop.hpp), SCHED_FIFO, 50 Hz absolute-time: ControlCore
//              (supervisor + envelope -> final transmit check -> 0x421/0x441/0x111)
//   pose       PoseEstimator (pose_estimator.hpp), 50 Hz: wheels + IMU + GNSS -> pose (local ENU)
//   supervisor ServiceNotifier (service_notifier.hpp): stall detection, systemd notify
//   telemetry  Telemetry (telemetry.hpp): rings, pose -> LCM
//   fault_clear FaultClearReceiver (fault_clear_receiver.hpp): authenticated LCM fault-clear
//              requests -> fault_clear_lcm (only when fault_clear.lcm_channel is set)
// Time and the CAN port are injected: main() opens the port and passes the steady clock and
// pacer; the modules take them from here.
//
// Shutdown (SIGTERM/SIGINT): the supervisor stops under control in whatever state it is in; run()
// waits until the command is zero at measured standstill (control.shutdown_timeout at most),
// then the control thread sends a final zero 0x111 and every thread stops.

#include <memory>

#include "cahsor/bridge/can/can_port.hpp"
#include "cahsor/bridge/clock.hpp"
#include "cahsor/daemon/config.hpp"
#include "cahsor/daemon/thread_runner.hpp"

namespace cahsor::daemon {

// Blocks SIGTERM/SIGINT/SIGHUP in the calling thread, so that every thread started afterwards
// inherits the mask and only run()'s sigtimedwait receives them. The Daemon does it on
// construction; main() does it first, before anything can start a thread.
void block_stop_signals();

class Daemon {
 public:
  // Loads the operator key and opens the sensors' configuration; throws std::runtime_error with a
  // message naming what failed (the key file, the device). `port`, `clock` and `pacer` outlive it.
  Daemon(DaemonConfig cfg, bridge::CanPort& port, const Clock& clock = SteadyClock::instance(),
         Pacer& pacer = SteadyPacer::instance());
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  // Runs until SIGTERM/SIGINT/SIGHUP; returns the process exit code.
  int run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cahsor::daemon
