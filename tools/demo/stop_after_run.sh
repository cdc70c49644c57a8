# Sourced by tools/demo/session.sh and tools/reliability/soak_session.sh: the end of a HIL
# session. hunter-sim (started with --linger) prints "hunter-sim: run over" when its run ends
# and keeps the vehicle answering; then the daemon gets SIGTERM and stops under control against
# a live vehicle, and only then is the simulator stopped.
#   stop_after_run SIM_PID DAEMON_PID SIM_LOG WHO   sets sim_rc and daemon_rc (exit statuses)
stop_after_run() {
  local sim=$1 daemon=$2 log=$3 who=$4
  while kill -0 "$sim" 2>/dev/null && ! grep -qs '^hunter-sim: run over' "$log"; do
    sleep 0.2
  done
  daemon_rc=0
  if kill -0 "$daemon" 2>/dev/null; then
    kill -TERM "$daemon"
    wait "$daemon" || daemon_rc=$?
  else
    wait "$daemon" || daemon_rc=$?
    echo "$who: cahsord exited before the end of the run (status $daemon_rc)" >&2
  fi
  kill -TERM "$sim" 2>/dev/null || true
  sim_rc=0
  wait "$sim" || sim_rc=$?
}
