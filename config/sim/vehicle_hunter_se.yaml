# AgileX Hunter SE, physical parameters for hunter-sim. Sources: SE-MAN = AgileX "HUNTER SE User
# Manual" v2.1.0 (2024-05-13), specifications; URDF = agilexrobotics/ugv_gazebo_sim (branch
# humble), hunter_se model; FORK-LRZ = liruizhe1997/hunter_ros2 (branch dev), its Hunter SE
# parameters; issue #30 = agilexrobotics/hunter_ros2 issue 30 (wheelbase l = 0.55 m on the SE).
# Figures marked "assumed" are not published; they are chosen to be plausible for a 42 kg,
# 820 × 640 × 310 mm Ackermann UGV with 2 × 350 W rear hub drives and a 150 W steering motor.
vehicle:
  mass: 42.0              # kerb weight (SE-MAN)
  wheel_mass: 1.5         # assumed, per wheel incl. hub motor share
  length: 0.82            # SE-MAN 820 mm
  width: 0.64             # SE-MAN 640 mm incl. wheels
  height: 0.31            # SE-MAN 310 mm
  ground_clearance: 0.12  # SE-MAN 120 mm
  com_height: 0.21        # assumed: battery low in the chassis, body up to 0.31 m
  com_x: 0.0
  wheelbase: 0.55         # issue #30, FORK-LRZ, URDF
  track: 0.48             # between URDF 0.492-0.504 and SE-MAN 0.46
  wheel_radius: 0.13      # URDF (0.1375 in FORK-LRZ)
  max_speed: 4.8          # CAN range ±4800 mm/s
  max_accel: 3.0          # assumed speed ramp of the motor controller
  max_decel: 4.0          # assumed
  max_steer_inner: 0.40   # CAN limit ±400 mrad (manual: 22° = 0.384)
  steer_rate: 1.5         # assumed steering motor slew, rad/s
  wheel_torque_max: 25.0  # assumed per rear wheel, N·m (350 W, 1:4)
  drive_kv: 6.0           # wheel-speed servo gain, N·m per rad/s
  steer_kp: 100.0
  steer_kd: 1.0
  susp_stiffness: 6000.0  # N/m per wheel: ~15 mm static sag
  susp_damping: 160.0     # N·s/m, ~0.45 of critical for the sprung corner mass
  susp_travel: 0.04
  # Tyre forces come from a saturating slip model with the terrain's friction (World::step), not
  # from MuJoCo's contact friction, whose sliding contacts bounce (soft-contact artefact).
  tyre_slip_min: 0.2      # m/s of slip at which grip saturates at low speed
  tyre_slip_ratio: 0.05   # ... and as a fraction of wheel speed (grip saturates near 5-10 % slip)
  gear_ratio: 4.0
  motor_torque_constant: 0.12
  battery_capacity_ah: 30.0
  battery_full_v: 26.8
  battery_internal_ohm: 0.05
