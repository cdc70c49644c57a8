#!/bin/sh
# HIL run of the scripted aggressive human: hunter-sim (vehicle, RC sticks on 0x241, WitMotion and
# u-blox ptys, camera on LCM) + cahsord (config/sim.yaml) + lcm-logger, in one private network
# namespace. Usage (from the repository root):
#   tools/sim/run_hil.sh BUILD_DIR OUT_DIR [SECONDS] [extra hunter-sim options, e.g. --scenario F]
# Writes OUT_DIR/hil_human.lcmlog (every CAHSOR_* channel), hil_sim.csv (ground truth + metrics),
# sim.txt, daemon.txt, logger.txt. Plot: tools/sim/run_course.py --out OUT_DIR --plot-csv OUT_DIR/hil_sim.csv
set -eu
if [ "${CAHSOR_IN_NETNS:-}" != 1 ]; then
  exec env CAHSOR_IN_NETNS=1 "$(dirname "$0")/../netns-run" "$0" "$@"
fi
B=$1
OUT=$2
DUR=${3:-120}
shift 2
[ $# -gt 0 ] && shift
mkdir -p /tmp/cahsor-sim "$OUT"
"$B/tools/sim/hunter-sim" hil --can udp:20000:127.0.0.1:20001 --imu-link /tmp/cahsor-sim/imu \
  --gps-link /tmp/cahsor-sim/gps --lcm "udpm://239.255.76.67:7667?ttl=0" --driver human --laps 100 \
  --duration "$DUR" --csv "$OUT/hil_sim.csv" "$@" > "$OUT/sim.txt" 2>&1 &
SIM=$!
sleep 1
lcm-logger -c 'CAHSOR_.*' -f "$OUT/hil_human.lcmlog" > "$OUT/logger.txt" 2>&1 &
LOGGER=$!
"$B/daemon/cahsord" --config config/sim.yaml > "$OUT/daemon.txt" 2>&1 &
DAEMON=$!
wait $SIM || true
kill -INT $DAEMON $LOGGER 2>/dev/null || true
wait $DAEMON $LOGGER 2>/dev/null || true
cat "$OUT/sim.txt"
