#!/usr/bin/env bash
# One closed-loop session of cahsord on hunter-sim, run INSIDE tools/netns-run (a private network
# namespace: LCM multicast and the UDP CAN ports exist only on its loopback, so sessions in
# different namespaces can run side by side). Used by tools/run-demo and tools/experiments.
#   tools/demo/session.sh BUILD_DIR RUN_DIR DURATION_S [--daemon ARG]... [--sim ARG]...
#   --daemon ARG  one more argument of cahsord (e.g. --daemon --set --daemon filter.enabled=true)
#   --sim ARG     one more argument of hunter-sim hil (driver, world, seed, start, laps, faults)
# Starts, in this order: lcm-logger (every CAHSOR_ channel -> RUN_DIR/telemetry.lcmlog), cahsord
# with config/sim.yaml, then hunter-sim hil (real time, RC 0x241 from its driver, IMU/GPS on ptys,
# CAN over UDP on config/sim.yaml's ports: cahsord binds 20001 and sends to 20000, hunter-sim the
# reverse; the camera live on LCM; its own lossless recording with the ground truth
# CAHSOR_SIM_TRUTH -> RUN_DIR/sim.lcmlog; the truth every 20 ms -> RUN_DIR/sim.csv).
# CAHSOR_SESSION_PRIO: the command prefix of daemon, simulator and logger (default nice -n -5;
# tools/experiments uses chrt -f 10 as root, so that a loaded machine changes the timing of
# nothing that is measured).
# When the simulator's run ends (it keeps the vehicle answering: hunter-sim --linger) the daemon
# gets SIGTERM and stops under control against a live vehicle; then the simulator, the logger.
# The pty links live in RUN_DIR/dev (not config/sim.yaml's /tmp/cahsor-sim) so runs never share
# them. Writes RUN_DIR/exit_status.json; exit status 0 when the simulator's run completed.
set -euo pipefail
build=$1 run=$2 duration=$3
shift 3
daemon_args=() sim_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --daemon) daemon_args+=("${2:?--daemon needs an argument}"); shift ;;
    --sim) sim_args+=("${2:?--sim needs an argument}"); shift ;;
    *) echo "session: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
root=$(cd "$(dirname "$0")/../.." && pwd)
# shellcheck source=stop_after_run.sh
. "$root/tools/demo/stop_after_run.sh"
lcm_url='udpm://239.255.76.67:7667?ttl=0'
mkdir -p "$run/dev"
rm -f "$run/dev/imu" "$run/dev/gps" "$run/telemetry.lcmlog" "$run/sim.lcmlog" "$run/sim.csv" \
  "$run/hunter-sim.log"

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

read -r -a prio <<< "${CAHSOR_SESSION_PRIO:-nice -n -5}"
"${prio[@]}" lcm-logger -q -f -c 'CAHSOR_.*' --lcm-url="$lcm_url" \
  "$run/telemetry.lcmlog" 2>"$run/lcm-logger.log" &
logger_pid=$!
pids+=("$logger_pid")

# Loading cahsord and hunter-sim (about 250 shared libraries each, OpenCV's video I/O pulls in
# the media stack) takes seconds on a busy machine, so the daemon starts first and waits for its
# sensors; it opens the pty links once the simulator has made them. Both run at a raised priority
# where allowed (root): on the vehicle the control thread is SCHED_FIFO; here other jobs share the
# cores. Without the privilege nice says so and runs them at normal priority.
"${prio[@]}" "$build/daemon/cahsord" --config "$root/config/sim.yaml" \
  --imu "$run/dev/imu" --gps "$run/dev/gps" "${daemon_args[@]}" >"$run/cahsord.log" 2>&1 &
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
  printf '{"sim_rc": -1, "daemon_rc": -1, "why": "cahsord did not start"}\n' >"$run/exit_status.json"
  exit 1
fi

"${prio[@]}" "$build/tools/sim/hunter-sim" hil --can udp:20000:127.0.0.1:20001 \
  --imu-link "$run/dev/imu" --gps-link "$run/dev/gps" --lcm "$lcm_url" --duration "$duration" \
  --csv "$run/sim.csv" --log "$run/sim.lcmlog" --linger 15 "${sim_args[@]}" \
  >"$run/hunter-sim.log" 2>&1 &
sim_pid=$!
pids+=("$sim_pid")

stop_after_run "$sim_pid" "$daemon_pid" "$run/hunter-sim.log" session
sleep 0.3  # let the logger flush the last telemetry
kill -INT "$logger_pid"
wait "$logger_pid" || true
pids=()
printf '{"sim_rc": %d, "daemon_rc": %d}\n' "$sim_rc" "$daemon_rc" >"$run/exit_status.json"
[ "$sim_rc" -eq 0 ] || { echo "session: hunter-sim failed (status $sim_rc)" >&2; cat "$run/hunter-sim.log" >&2; exit 1; }
exit 0
