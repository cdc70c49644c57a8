# cahsord against hunter-sim (tools/sim) or the scripted test peer, all on loopback: CAN over UDP
# (cannelloni format), IMU and GPS on ptys, camera and teleop on LCM. Run inside tools/netns-run.
# Checked exactly like vehicle.yaml.
can:
  uri: udp:20001:127.0.0.1:20000  # we bind 20001, hunter-sim listens on 20000

control:
  rate_hz: 50                  # 0x111 period 20 ms (Hunter SE user manual, CAN protocol)
  realtime_priority: 0         # no SCHED_FIFO in simulation
  lock_memory: false
  cpu: -1

human:
  source: rc                   # hunter-sim scripts the RC sticks on 0x241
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
  device: /tmp/cahsor-sim/imu   # pty (link) made by hunter-sim
  baud: 115200
  timeout_ms: 100              # 20 samples: the simulator shares a loaded CI machine

gps:
  enabled: true
  required: false
  device: /tmp/cahsor-sim/gps   # pty (link) made by hunter-sim
  baud: 115200
  timeout_ms: 500

camera:
  enabled: false               # true: camera + perception threads (patches for the CAHSOR filter)
  required: false
  source: lcm                  # hunter-sim renders image_t on CAHSOR_CAMERA
  device: ""
  channel: CAHSOR_CAMERA
  timeout_ms: 300
  freeze_timeout_ms: 500       # frames keep coming with one image: stale once it is older than
  freeze_min_distance_m: 0.25  # this and the vehicle drove this far since (0 ms: not checked)
  calibration:                 # hunter-sim's pinhole (config/sim/sensors.yaml camera:)
    width: 160
    height: 120
    fx: 80.0                   # (width / 2) / tan(hfov 90 deg / 2)
    fy: 80.0
    cx: 79.5                   # pixel centres at (u + 0.5): the optical axis between 79 and 80
    cy: 59.5
    x_m: 0.625                 # mount x 0.35 ahead of the wheelbase middle + 0.275 to the rear axle
    y_m: 0.0
    z_m: 0.58                  # mount z 0.45 above the wheel centre + 0.13 wheel radius
    pitch_deg: 30.0

perception:                    # ground patches cut from each frame (daemon/.../perception.hpp)
  grid_rows: 15                # MPPI grid: 15 x 51 footprints ahead
  grid_cols: 51
  grid_near_m: 1.5             # nearest row centre ahead of the rear axle
  grid_row_step_m: 0.25
  grid_col_step_m: 0.1         # 51 columns: -2.5 .. +2.5 m (the original CAHSOR's lateral strip)
  patch_length_m: 1.0          # the original CAHSOR footprint, 1.00 m x 0.66 m
  patch_width_m: 0.66
  vehicle_patch_ahead_m: 1.5   # shared control: the footprint the vehicle reaches next
  predict_ahead_s: 0.4         # Δ: the representation's footprint at t + Δ (the dataset's horizon_s)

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
  enabled: false               # false = the envelope only (tools/run-demo sets it for CAHSOR)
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
  enabled: true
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
  unknown_weight: 0.5          # its penalty per step at full speed (default 1.0): chosen in
                               # hunter-sim on the validation worlds 101-102 with the creep pass
                               # (tools/experiments/RESULTS.discussion.md), never on held-out ones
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
  min_patch_pixels: 64         # unknown ground (not encoded from a few pixels). hunter-sim's
                               # 160 x 120 camera: a 1.0 x 0.66 m footprint covers ~3100 px at
                               # 1.5 m, ~270 at 2.75 m, ~77 at 4 m; 64 keeps about 4 m known
                               # (256 would stop at 2.75 m, short of the 5.8 m the rollouts reach
                               # at 4.8 m/s)

# waypoints:                   # the course: local ENU or geodetic, in order
#   - {x_m: 20.0, y_m: 0.0}
#   - {lat_deg: 30.2849, lon_deg: -97.7341}
