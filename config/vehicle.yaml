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
  freeze_timeout_ms: 500       # frames keep coming with one image: stale once it is older than
  freeze_min_distance_m: 0.25  # this and the vehicle drove this far since (0 ms: not checked)
  record_hz: 10                # frames republished on CAHSOR_CAMERA for the recording (dataset)
  jpeg_quality: 90             # live frames pass through JPEG at this quality, the recorded ones
                               # are these bytes: perception cuts the pixels training cut

vehicle:
  motion_feedback_timeout_ms: 100   # 0x221 every 20 ms
  system_feedback_timeout_ms: 500   # 0x211 every 100 ms
  fault_mask: 0x07FB                # 0x211 error bits that fault with a normal state byte (not
                                    # RC-lost 0x0004); state "exception" faults whatever the bits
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
  unknown_terrain_hold_ms: 1000      # ... held this long after the novelty was last above it
  fault_clear_hold_ms: 1000

model:                         # the learned model (models/FORMAT.md, models/MODEL_CARD.md)
  # A relative path is relative to this file (a clone); the installed profile names the installed copy.
  weights: ../models/weights/cahsor_tron.cahw
  allow_random: false          # true only for tests: a variant-random file is test weights

filter:                        # CAHSOR shared-control filter (daemon/src/learned/shared_control_filter.hpp)
  enabled: true                # false = the envelope only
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

planner:                       # MPPI of autonomous mode (daemon/include/cahsor/daemon/planner/)
  enabled: false               # true: the planner thread runs (needs waypoints; cahsor mode the model)
  mode: cahsor                 # cahsor (the learned VS heads gate every rollout step) | vanilla
  rate_hz: 10
  samples: 550                 # the paper's 550 action samples x 8 steps
  steps: 8
  step_s: 0.15                 # 8 x 0.15 s = 1.2 s horizon (the original planner's step)
  max_speed_mps: 4.8           # the paper's runs: 4.8 and 3.0
  unknown: penalty             # ground the cache has not encoded: penalty | infeasible
  max_sliding_mps: 0           # 0 = the weight file's thresholds (its label quantiles)
  max_roll_radps2: 0
  max_bumpiness_mps3: 0
  wheelbase_m: 0.55            # Hunter SE; steering limit and slew from limits:
  track_m: 0.48
  speed_tau_s: 0.35            # first-order speed lag of the rollouts
  waypoint_radius_m: 1.0       # the original planner's XY threshold
  heading_weight: 2.0          # per step and rad the heading misses the waypoint beyond
  heading_free_rad: 0.785      # this (facing away: turn, do not creep)
  approach_radius_m: 2.3       # within this of a waypoint at most approach_speed_mps (the
  approach_speed_mps: 3.0      # original planner's): corners are not taken at full speed
  max_lateral_accel_mps2: 3.0  # steering at speed v limited to v^2 * curvature <= this: the
                               # kinematic rollouts know no friction (0 = no bound)
  max_speed_lead_mps: 1.0      # speeds at most the measured one + this: a command far above it
                               # spins the rear wheels (traction; 0 = no bound)
  creep_speed_mps: 1.0         # no rollout feasible at the sampled speeds: the same steering
                               # scored again at this speed (0 = stop instead)
  novel_speed_mps: 0           # ground novel to the model (a cell whose psi_VS novelty is over
  novelty_threshold: 0         # novelty_threshold; 0 = the weight file's VS default): no head
                               # judges it and a command there is at most this (0 = off: the
                               # heads judge novel ground like any other)
  loop: false
  course_channel: ""           # course_request_t (authenticated, needs auth.key_file); "" = off
  cell_m: 0.25                 # world-fixed cache: 64 x 0.25 m cells around the vehicle
  cache_cells: 64
  min_visible: 0.9             # footprints less visible, or covering fewer image pixels, are
  min_patch_pixels: 256        # unknown ground (not encoded from a few pixels)

# waypoints:                   # the course: local ENU or geodetic, in order
#   - {x_m: 20.0, y_m: 0.0}
#   - {lat_deg: 30.2849, lon_deg: -97.7341}
