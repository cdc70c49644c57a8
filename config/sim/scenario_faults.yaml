# A fault-injection scenario for a HIL run (hunter-sim hil --scenario config/sim/scenario_faults.yaml).
# Times are simulation seconds; each fault is active on [start, end).
faults:
  - {kind: drop, target: can, start: 10, end: 12, value: 0.3}       # 30 % of feedback frames lost
  - {kind: corrupt, target: imu, start: 15, end: 16, value: 0.2}     # bit errors on the IMU serial line
  - {kind: duplicate, target: gps, start: 18, end: 20, value: 1.0}
  - {kind: delay, target: can, start: 22, end: 24, value: 0.08}      # 80 ms late feedback
  - {kind: unplug, target: imu, start: 26, end: 29}                  # USB IMU pulled, plugged back
  - {kind: fix, target: gps, start: 30, end: 36, value: 2}           # RTK float
  - {kind: freeze, target: camera, start: 38, end: 41}
  - {kind: busoff, target: can, start: 44, end: 46}
  - {kind: vehicle, target: vehicle, start: 50, end: 52, value: 16}  # rear-right driver comm fault
  - {kind: unplug, target: gps, start: 55, end: 58}
  - {kind: freeze, target: rc, start: 60, end: 61}                   # RC receiver stuck on one 0x241
  - {kind: unplug, target: rc, start: 64, end: 66}                   # RC transmitter out of range
  - {kind: commander, target: can, start: 69, end: 70, value: 0}     # a second node sends 0x111
  - {kind: unplug, target: camera, start: 73, end: 75}               # camera cable pulled
