#!/usr/bin/env bash
# One soak session, run by tools/soak INSIDE tools/netns-run (LCM multicast and the UDP CAN ports
# exist only on this namespace's loopback).
#   tools/reliability/soak_session.sh BUILD_DIR RUN_DIR DURATION_S SEED SAMPLE_S NICE
# Starts a notify socket (systemd's side of sd_notify, WATCHDOG_USEC as the unit's WatchdogSec),
# lcm-logger (the daemon's health and supervisor channels only: an hour of every channel would be
# gigabytes), cahsord with config/sim.yaml, the camera on and the CAHSOR filter on the shipped
# weights (shared control as it ships: tools/run-demo's cahsor arm), hunter-sim hil (real time,
# scripted human on RC 0x241, IMU/GPS on ptys, camera on LCM) and the /proc sampler; when the
# simulator's run ends the daemon gets SIGTERM (controlled stop, the vehicle still answering:
# hunter-sim --linger), then the simulator and the logger.
set -euo pipefail
build=$1 run=$2 duration=$3 seed=$4 sample_s=$5 niceness=$6
root=$(cd "$(dirname "$0")/../.." && pwd)
# shellcheck source=../demo/stop_after_run.sh
. "$root/tools/demo/stop_after_run.sh"
url='udpm://239.255.76.67:7667?ttl=0'
mkdir -p "$run/dev"

pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

lcm-logger -q -f -c 'CAHSOR_(HEALTH|SUPERVISOR)' --lcm-url="$url" "$run/soak.lcmlog" \
  2>"$run/lcm-logger.log" &
logger_pid=$!
pids+=("$logger_pid")

# systemd's side: the unit's WatchdogSec=2s, so WATCHDOG=1 is due at least every second.
/usr/bin/python3 "$root/tools/reliability/soak_notify.py" --socket "$run/notify.sock" \
  --out "$run/notify.csv" &
notify_pid=$!
pids+=("$notify_pid")
for _ in $(seq 100); do [ -S "$run/notify.sock" ] && break; sleep 0.05; done

NOTIFY_SOCKET="$run/notify.sock" WATCHDOG_USEC=2000000 \
  nice -n "$niceness" "$build/daemon/cahsord" --config "$root/config/sim.yaml" \
  --imu "$run/dev/imu" --gps "$run/dev/gps" --set camera.enabled=true --set filter.enabled=true >"$run/cahsord.log" 2>&1 &
daemon_pid=$!
pids+=("$daemon_pid")
for _ in $(seq 600); do
  grep -q "waiting_for_sensors" "$run/cahsord.log" 2>/dev/null && break
  kill -0 "$daemon_pid" 2>/dev/null || break
  sleep 0.05
done
kill -0 "$daemon_pid" 2>/dev/null || { echo "soak: cahsord did not start:" >&2; cat "$run/cahsord.log" >&2; exit 1; }

nice -n "$niceness" "$build/tools/sim/hunter-sim" hil --can udp:20000:127.0.0.1:20001 \
  --driver human --laps 100000 --imu-link "$run/dev/imu" --gps-link "$run/dev/gps" --lcm "$url" \
  --duration "$duration" --seed "$seed" --linger 15 >"$run/hunter-sim.log" 2>&1 &
sim_pid=$!
pids+=("$sim_pid")

/usr/bin/python3 "$root/tools/reliability/soak_sampler.py" --pid "$daemon_pid" --sim-pid "$sim_pid" \
  --period "$sample_s" --out "$run/proc.csv" &
sampler_pid=$!
pids+=("$sampler_pid")

stop_after_run "$sim_pid" "$daemon_pid" "$run/hunter-sim.log" soak
wait "$sampler_pid" || true
sleep 0.3  # the logger's last health report
kill -INT "$logger_pid"
wait "$logger_pid" || true
kill -TERM "$notify_pid"
wait "$notify_pid" || true
pids=()
printf '{"sim_rc": %d, "daemon_rc": %d}\n' "$sim_rc" "$daemon_rc" >"$run/exit_status.json"
