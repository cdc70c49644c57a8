#pragma once
// hunter-sim's camera (config/sim/sensors.yaml) in the daemon's terms, for the perception tests.
#include "cahsor/daemon/config.hpp"

namespace cahsor::daemon::test {

inline CameraCalibrationConfig sim_camera() {
  CameraCalibrationConfig c;
  c.width = 160;
  c.height = 120;
  c.fx = c.fy = 80.0;
  c.cx = 79.5;
  c.cy = 59.5;
  c.x_m = 0.625;
  c.z_m = 0.58;
  c.pitch_deg = 30.0;
  return c;
}

}  // namespace cahsor::daemon::test
