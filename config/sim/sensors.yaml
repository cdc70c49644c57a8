# Sensor models for hunter-sim. IMU figures are datasheet-like for a WitMotion WT901-class MEMS
# unit at 200 Hz; GPS figures for a u-blox ZED-F9P with RTK corrections.
imu:
  rate_hz: 200.0
  accel_noise: 0.025       # m/s² rms per sample (≈180 µg/√Hz at 100 Hz bandwidth)
  gyro_noise: 0.0035       # rad/s rms per sample (≈0.015 °/s/√Hz)
  accel_bias: 0.05         # m/s² turn-on bias σ
  gyro_bias: 0.002         # rad/s turn-on bias σ
  accel_bias_walk: 0.0005  # m/s²/√s
  gyro_bias_walk: 0.0001   # rad/s/√s
  angle_noise_deg: 0.05
gps:
  rate_hz: 10.0
  latency_s: 0.05          # solution age when the message leaves the receiver
  rtk_fixed_sigma: 0.015   # m
  rtk_float_sigma: 0.25
  autonomous_sigma: 1.5
  vel_sigma: 0.03
  fix_change_rate: 0.01    # per s: RTK fixed drops to float
  float_recover_s: 8.0
  nmea: true               # GGA + RMC alongside NAV-PVT
camera:
  width: 160
  height: 120
  hfov_deg: 90.0
  rate_hz: 10.0
  mount: [0.35, 0.0, 0.45] # chassis frame (x forward, z above wheel centre), m
  pitch_deg: 30.0
  jpeg_quality: 80
