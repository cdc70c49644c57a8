#pragma once
// The IMU window topic (topics.hpp ImuWindow): its writer, run in the IMU reader's step, and the
// attitude lookup perception does in it.
//
// ImuWindowWriter keeps the last models::kImuWindow samples that carry both accelerometer and
// gyroscope (the dataset builder's rule: a period without both is not a sample), in the vehicle
// frame, oldest first, and publishes the whole window to its mailbox on every sample. A reception
// gap longer than `max_gap`, or a reopened device, restarts the window: the encoder's PSD assumes
// evenly spaced samples, and the dataset flags windows with a gap (`imu_gap`) out of training.
// Real-time: no allocation, no lock, no system call (the window lives in the writer).

#include <chrono>

#include "cahsor/bridge/clock.hpp"
#include "cahsor/bridge/imu/imu_sample.hpp"
#include "cahsor/daemon/mailbox.hpp"
#include "cahsor/daemon/topics.hpp"
#include "cahsor/features/ground_camera.hpp"

namespace cahsor::daemon {

// 20 periods at 200 Hz: far beyond the jitter of serial reception (samples arrive in bursts of a
// read), short enough that a lost device never joins two stretches of motion into one window.
inline constexpr Duration kImuWindowMaxGap = std::chrono::milliseconds{100};

class ImuWindowWriter {
 public:
  explicit ImuWindowWriter(Mailbox<ImuWindow>& out, Duration max_gap = kImuWindowMaxGap);
  ImuWindowWriter(const ImuWindowWriter&) = delete;
  ImuWindowWriter& operator=(const ImuWindowWriter&) = delete;

  // One parsed sample, already in the vehicle frame. Ignored without both accel and gyro.
  void push(const bridge::imu::ImuSample& s);
  // The device was reopened: what follows does not continue what came before.
  void restart();
  const ImuWindow& window() const { return w_; }

 private:
  Mailbox<ImuWindow>& out_;
  Duration max_gap_;
  ImuWindow w_;
};

// The body attitude at time t from the window's samples: linear between the two samples around
// t; at the newest sample's attitude when t is at most `max_extrapolation` after it. False (and
// `out` untouched) when t lies before the oldest sample, too far after the newest, or next to a
// sample without attitude.
bool attitude_at(const ImuWindow& w, MonoTime t, features::Attitude& out,
                 Duration max_extrapolation = std::chrono::milliseconds{50});

}  // namespace cahsor::daemon
