# cahsord on the AgileX Hunter SE. Every key is checked at start: an unknown key, a wrong type or
# an out-of-range value stops the daemon with this file's name, the line and the key.
can:
  uri: socketcan:can0          # 500 kbit/s, brought up by cahsor-can0.service

control:
  rate_hz: 50                  # 0x111 period 20 ms (Hunter SE user manual, CAN protocol)
  realtime_priority: 80        # SCHED_FIFO; the unit grants LimitRTPRIO
  lock_memory: true
  cpu: -1

human:
  source: rc                   # rc (0x241) | gamepad | lcm
  timeout_ms: 100              # stale human input -> controlled stop (20..250)
  gamepad_device: /dev/input/js0
  lcm_channel: CAHSOR_TELEOP
  lcm_max_speed_mps: 1.5
  rc:
    enable_switch: swa         # deadman: SWA down = engaged
    enable_position: down
    deadband: 0.05
    max_steer_rad: 0.4

imu:
  enabled: true
  required: true
  device: /dev/ttyUSB0         # WitMotion, 200 Hz
  baud: 115200
  timeout_ms: 50               # 10 samples
  mounting:                    # sensor axes in the vehicle frame (x forward, y left, z up)
    roll_rad: 0.0
    pitch_rad: 0.0
    yaw_rad: 0.0

gps:
  enabled: true
  required: false
  device: /dev/ttyACM0         # u-blox ZED-F9P, NAV-PVT 10-20 Hz
  baud: 115200
  timeout_ms: 500

camera:
  enabled: false               # true needs camera.calibration (see config/sim.yaml): perception
  required: false              # cuts its ground patches through it
  source: video
  device: /dev/video0
  channel: CAHSOR_CAMERA
  timeout_ms: 300
  record_hz: 10                # frames republished on CAHSOR_CAMERA for the recording (dataset)

vehicle:
  motion_feedback_timeout_ms: 100   # 0x221 every 20 ms
  system_feedback_timeout_ms: 500   # 0x211 every 100 ms
  fault_mask: 0x07FB                # 0x211 error bits that stop the vehicle (not RC-lost 0x0004)
  enable_retry_ms: 1000
  mode_grace_ms: 1000

limits:
  max_speed_fwd_mps: 3.0
  max_speed_rev_mps: 1.0
  max_steer_rad: 0.38               # inner wheel; CAN limit 0.400
  max_accel_mps2: 1.5
  max_decel_mps2: 3.0
  max_jerk_mps3: 15.0
  max_steer_rate_radps: 1.2
  stop_decel_mps2: 3.0
  standstill_mps: 0.05

degradation:
  imu_stale_cap_mps: 1.5            # VSI -> VS
  camera_stale_cap_mps: 1.5         # VSI -> I
  gps_stale_cap_mps: 0              # shared control does not use GPS: warn only
  no_representation_cap_mps: 0.8
  unknown_terrain_cap_mps: 0.8       # terrain novel to the model (novelty above filter threshold)
  fault_clear_hold_ms: 1000

telemetry:
  lcm_url: udpm://239.255.76.67:7667?ttl=0
  health_period_ms: 1000
  supervisor_period_ms: 100
  raw_can: true
  raw_serial: true

auth:                          # operator messages on LCM (teleop, fault clear) are authenticated
  key_file: ""                 # 64 hex digits, mode 0600 (cahsor-auth keygen FILE); "" = none

fault_clear:                   # operator fault clear: one 0x441 (daemon/.../vehicle_protocols.hpp)
  lcm_channel: ""                   # fault_clear_request_t channel; "" = not accepted on LCM
                                    # (set e.g. CAHSOR_FAULT_CLEAR together with auth.key_file)
  rc_switch: none                   # none | swb | swc | swd (not the engage switch): the gesture
  rc_position: up                   # ... is moving that switch into this position
  retry_ms: 1000                    # no second 0x441 before the vehicle answered or this passed
  code: 0x00                        # 0x441 B0: SE "clear all non-critical faults"

autonomy:                      # autonomous mode: the MPPI planner drives (daemon/README.md)
  enabled: false
  planner_timeout_ms: 250      # planner command older than this while autonomous -> stop
  rc_switch: swd               # RC: autonomy on while SWD is in rc_position (its own switch)
  rc_position: down
  gamepad_button: 5            # gamepad: autonomy on while this button is held (5 = RB)
  # engaging needs the deadman held and a release -> press of the switch while engaged;
  # any stick beyond the deadband, or the switch released, gives the human the vehicle at once

watchdog:
  stall_timeout_ms: 200
