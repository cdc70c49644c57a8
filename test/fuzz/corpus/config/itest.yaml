can:
  uri: udp:21001:127.0.0.1:21000
control:
  rate_hz: 50
  realtime_priority: 0
  lock_memory: false
human:
  source: rc
  timeout_ms: 250
imu:
  device: /dev/pts/3
  timeout_ms: 300
gps:
  device: /dev/pts/4
  timeout_ms: 500
limits:
  max_speed_fwd_mps: 1.2
  max_speed_rev_mps: 0.5
  max_steer_rad: 0.38
  max_accel_mps2: 2.0
  max_decel_mps2: 3.0
  max_jerk_mps3: 50
  max_steer_rate_radps: 1.0
  stop_decel_mps2: 3.0
vehicle:
  motion_feedback_timeout_ms: 300
  system_feedback_timeout_ms: 800
degradation:
  fault_clear_hold_ms: 500
watchdog:
  stall_timeout_ms: 400
auth:
  key_file: /tmp/operator.key
fault_clear:
  lcm_channel: CAHSOR_FAULT_CLEAR
  rc_switch: swd
  rc_position: down
camera:
  enabled: true
  source: lcm
  channel: CAHSOR_CAMERA
  timeout_ms: 300
  calibration: {width: 160, height: 120, fx: 80.0, fy: 80.0, cx: 79.5, cy: 59.5, x_m: 0.625, z_m: 0.58, pitch_deg: 30.0}
