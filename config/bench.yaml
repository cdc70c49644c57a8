# cahsord on the bench: the Hunter on blocks (wheels off the ground), reached through a stock
# cannelloni bridge (`cannelloni -I can0 -R 127.0.0.1 -r 20001 -l 20000` on the bench host), a
# gamepad as the human, the IMU on USB, no GPS and no camera. Slow limits: nobody stands next to a
# fast wheel.
can:
  uri: udp:20001:127.0.0.1:20000

control:
  rate_hz: 50
  realtime_priority: 80
  lock_memory: true
  cpu: -1

human:
  source: gamepad
  timeout_ms: 100
  gamepad_device: /dev/input/js0

imu:
  enabled: true
  required: true
  device: /dev/ttyUSB0
  baud: 115200
  timeout_ms: 50

gps:
  enabled: false

camera:
  enabled: false

vehicle:
  motion_feedback_timeout_ms: 100
  system_feedback_timeout_ms: 500
  fault_mask: 0x07FB

limits:
  max_speed_fwd_mps: 0.5
  max_speed_rev_mps: 0.3
  max_steer_rad: 0.3
  max_accel_mps2: 0.5
  max_decel_mps2: 1.5
  max_jerk_mps3: 5.0
  max_steer_rate_radps: 0.5
  stop_decel_mps2: 1.5

degradation:
  imu_stale_cap_mps: 0.3
  no_representation_cap_mps: 0.3
  unknown_terrain_cap_mps: 0.3       # terrain novel to the model (novelty above filter threshold)
  unknown_terrain_hold_ms: 1000      # ... held this long after the novelty was last above it

model:                         # the learned model (models/FORMAT.md, models/MODEL_CARD.md)
  # A relative path is relative to this file (a clone); the installed profile names the installed copy.
  weights: ../models/weights/cahsor_tron.cahw
  allow_random: false          # true only for tests: a variant-random file is test weights

filter:                        # CAHSOR shared-control filter (daemon/src/learned/shared_control_filter.hpp)
  enabled: false               # wheels off the ground: the terrain model has nothing to judge
  speed_candidates: 41         # from the human's speed down to 0, dense near the human's
  steer_candidates: 25         # odd; the human's steering +- steer_span_rad, dense near it
  steer_span_rad: 0.2          # 41 x 25 = 1025 candidates per tick (at least 1000)
  representation_timeout_ms: 500  # older representation data: passed through, filter fault (cap)
  limits:                      # on |predicted| sliding / roll / bumpiness; 0 = the weight file's
    sliding_mps: 0             # default (labels.default_thresholds, the q95 of training labels)
    roll_radps2: 0
    bumpiness_mps3: 0
  novelty_thresholds:          # above it: unknown terrain (cap); 0 = the file's default
    vs: 0
    i: 0
    vsi: 0

telemetry:
  lcm_url: udpm://239.255.76.67:7667?ttl=0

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
