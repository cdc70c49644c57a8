#!/usr/bin/env bash
# One shared-control session, run by tools/run-demo INSIDE tools/netns-run (private network
# namespace: LCM multicast and the UDP CAN ports exist only on this loopback).
#   tools/demo/session.sh BUILD_DIR RUN_DIR DURATION_S SEED
# Starts, in this order: lcm-logger (every CAHSOR_ channel), cahsord with config/sim.yaml, then
# hunter-sim hil (real time, scripted aggressive human on RC 0x241, IMU/GPS on ptys, CAN over UDP
# on config/sim.yaml's ports: cahsord binds 20001 and sends to 20000, hunter-sim the reverse).
# When the simulator's run ends the daemon gets SIGTERM (controlled stop), then the logger.
# The pty links live in RUN_DIR/dev (not config/sim.yaml's /tmp/cahsor-sim) so runs never share
# them; cahsord gets them with --imu/--gps.
set -euo pipefail
build=$1 run=$2 duration=$3 seed=$4
root=$(cd "$(dirname "$0")/../.." && pwd)
mkdir -p "$run/dev"
rm -f "$run/dev/imu" "$run/dev/gps" "$run/telemetry.lcmlog"

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

lcm-logger -q -f -c 'CAHSOR_.*' --lcm-url='udpm://239.255.76.67:7667?ttl=0' \
  "$run/telemetry.lcmlog" 2>"$run/lcm-logger.log" &
logger_pid=$!
pids+=("$logger_pid")

# Loading cahsord and hunter-sim (about 250 shared libraries each, OpenCV's video I/O pulls in
# the media stack) takes seconds on a busy machine, so the daemon starts first and waits for its
# sensors; it opens the pty links once the simulator has made them. Both run at a raised priority
# where allowed (root): on the vehicle the control thread is SCHED_FIFO; here other jobs share the
# cores. Without the privilege nice says so and runs them at normal priority.
prio=(nice -n -5)
"${prio[@]}" "$build/daemon/cahsord" --config "$root/config/sim.yaml" \
  --imu "$run/dev/imu" --gps "$run/dev/gps" >"$run/cahsord.log" 2>&1 &
daemon_pid=$!
pids+=("$daemon_pid")
for _ in $(seq 600); do
  grep -q "waiting_for_sensors" "$run/cahsord.log" 2>/dev/null && break
  kill -0 "$daemon_pid" 2>/dev/null || break
  sleep 0.05
done
if ! kill -0 "$daemon_pid" 2>/dev/null; then
  echo "session: cahsord did not start:" >&2
  cat "$run/cahsord.log" >&2
  exit 1
fi

# --laps: the scripted human stops after its laps; enough of them that --duration ends the run.
"${prio[@]}" "$build/tools/sim/hunter-sim" hil --can udp:20000:127.0.0.1:20001 --driver human \
  --laps 1000 --imu-link "$run/dev/imu" --gps-link "$run/dev/gps" --duration "$duration" --seed "$seed" \
  --csv "$run/sim.csv" >"$run/hunter-sim.log" 2>&1 &
sim_pid=$!
pids+=("$sim_pid")

sim_rc=0
wait "$sim_pid" || sim_rc=$?
daemon_rc=0
if kill -0 "$daemon_pid" 2>/dev/null; then
  kill -TERM "$daemon_pid"
  wait "$daemon_pid" || daemon_rc=$?
else
  wait "$daemon_pid" || daemon_rc=$?
  echo "session: cahsord exited before the end of the run (status $daemon_rc)" >&2
fi
sleep 0.3  # let the logger flush the last telemetry
kill -INT "$logger_pid"
wait "$logger_pid" || true
pids=()
printf '{"sim_rc": %d, "daemon_rc": %d}\n' "$sim_rc" "$daemon_rc" >"$run/exit_status.json"
[ "$sim_rc" -eq 0 ] || { echo "session: hunter-sim failed (status $sim_rc)" >&2; cat "$run/hunter-sim.log" >&2; exit 1; }
exit 0
