#!/usr/bin/env bash
# systemd for real: runs inside the systemd guest (tools/vm/run --systemd; systemd is PID 1) as
# root, from the repository root, against cahsord.service exactly as `cmake --install` puts it:
#   test/vm/systemd.sh BUILD_DIR [PART...]     PART: ready watchdog stop hardening (default all)
#   ready      Type=notify: the unit stays "activating" and the daemon silent while no vehicle is
#              on the bus; READY=1 (active) comes only after the vehicle answered
#   watchdog   a hung control thread (CAHSOR_TEST_STALL=control:MS, a test-build hook) stops
#              WATCHDOG=1; systemd kills and restarts the service, which is silent and not ready
#              until the vehicle is back, then drives again
#   stop       `systemctl stop` while the vehicle moves: the daemon ends by itself (not killed),
#              its last 0x111 is a zero command and the vehicle stands still
#   hardening  cahsor-sandbox-probe as an ExecStartPre= of the unit (so under all its settings):
#              writes only to $STATE_DIRECTORY, no address family but AF_CAN/AF_UNIX/AF_INET to
#              loopback and multicast, no new privileges, no capabilities, not root. The same probe
#              outside the unit is allowed everything, so each check fails if the setting is lost.
# What the guest lacks is made here: can0 is a vcan (cahsor-can0.service, which sets a bit rate,
# is masked), the profile is the installed vehicle.yaml without IMU and GPS (no serial devices in
# the guest: a drop-in adds two --set to ExecStart, nothing else). The vehicle is hunter-sim on
# socketcan:can0; candump records the bus (the reference for every frame check).
# CAHSOR_VM_DROP_SETTING=Name removes Name= from the installed unit first: the tests that depend
# on it must then fail (shown once in tools/vm/README.md).
# Outputs: $CAHSOR_VM_OUT/systemd/.
set -uo pipefail
B=$(cd "${1:?usage: test/vm/systemd.sh BUILD_DIR [PART...]}" && pwd)
shift
[ $# -gt 0 ] || set -- all
[ "$*" = all ] && set -- ready watchdog stop hardening
OUT=${CAHSOR_VM_OUT:-$(mktemp -d)}/systemd
mkdir -p "$OUT"
UNIT=cahsord.service
BUS=$OUT/bus.log
PROBE=$B/test/vm/cahsor-sandbox-probe
failures=()
WORLD_PID=""

say() { echo "systemd: $*"; }
check() {
  local what=$1
  shift
  if "$@"; then say "ok   $what"; else say "FAIL $what"; failures+=("$what"); fi
}
prop() { systemctl show -p "$1" --value "$UNIT"; }
wait_until() {  # <seconds> <command...>
  local end=$((SECONDS + $1))
  shift
  until "$@"; do
    [ "$SECONDS" -ge "$end" ] && return 1
    sleep 0.2
  done
}
is_state() { [ "$(prop ActiveState)" = "$1" ]; }
journal_has() { journalctl -u "$UNIT" -o cat --no-pager 2>/dev/null | grep -Eq "$1"; }
# ... in what the current invocation (this start of the unit) logged.
invocation_has() { journalctl "_SYSTEMD_INVOCATION_ID=$(prop InvocationID)" -o cat --no-pager | grep -Eq "$1"; }
uptime_us() { awk '{ printf "%d", $1 * 1000000 }' /proc/uptime; }
daemon_frames() { grep -Ec " can0 (111|421|441|121)#" "$BUS"; }
# 0x221 bytes 0-1: linear speed, signed mm/s, big-endian -> m/s, of a candump -L line.
speed_of() {
  local data=${1##*#} v
  [ ${#data} -ge 4 ] || { echo nan; return; }
  v=$((16#${data:0:4}))
  [ "$v" -ge 32768 ] && v=$((v - 65536))
  awk -v v="$v" 'BEGIN { printf "%.3f", v / 1000 }'
}
last_speed() { speed_of "$(grep " can0 221#" "$BUS" | tail -1)"; }

world_start() {
  [ -n "$WORLD_PID" ] && return
  "$B/tools/sim/hunter-sim" hil --can socketcan:can0 --driver human --laps 100 --duration 3600 \
    >>"$OUT/sim.txt" 2>&1 &
  WORLD_PID=$!
}
world_stop() {
  [ -n "$WORLD_PID" ] || return
  kill -INT "$WORLD_PID"
  wait "$WORLD_PID"
  WORLD_PID=""
}
daemon_ready() {  # the world on, the unit active
  world_start
  is_state active && return 0
  systemctl start "$UNIT"
  wait_until 60 is_state active
}
cleanup() {
  systemctl stop "$UNIT" 2>/dev/null
  world_stop
  [ -n "${CAPTURE_PID:-}" ] && kill -INT "$CAPTURE_PID" 2>/dev/null
  journalctl -u "$UNIT" -o short-monotonic --no-pager >"$OUT/journal.txt" 2>&1
}
trap cleanup EXIT

# ---------------------------------------------------------------------------------- setup
setup() {
  ip link add dev can0 type vcan && ip link set can0 up || return 1
  # A routed, non-loopback address, as any vehicle computer has (nothing answers it: the guest has
  # no network). The probe sends to its subnet; LCM's looped-back multicast gets it as source.
  # (Loading the dummy module made dummy0 already.)
  ip link show dummy0 >/dev/null 2>&1 || ip link add dummy0 type dummy
  ip addr add 192.0.2.2/24 dev dummy0 && ip link set dummy0 up || return 1
  sysctl -qw net.core.rmem_max=67108864
  # SupplementaryGroups=dialout input: Debian's udev makes "input"; this guest's root (the host's,
  # which may have no udev) may lack it, and systemd refuses to start the unit (216/GROUP).
  getent group input >/dev/null || groupadd --system input
  cmake --install "$B" >"$OUT/install.log" 2>&1 || { cat "$OUT/install.log"; return 1; }
  local unit_file
  unit_file=$(sed -nE 's/^-- (Installing|Up-to-date): (.*\/cahsord\.service)$/\2/p' "$OUT/install.log")
  [ -f "$unit_file" ] || { say "cmake --install installed no cahsord.service"; return 1; }
  say "installed $unit_file"
  if [ -n "${CAHSOR_VM_DROP_SETTING:-}" ]; then
    say "removing ${CAHSOR_VM_DROP_SETTING}= from the installed unit (CAHSOR_VM_DROP_SETTING)"
    sed -i "/^${CAHSOR_VM_DROP_SETTING}=/d" "$unit_file"
  fi
  local exec_start
  exec_start=$(sed -n 's/^ExecStart=//p' "$unit_file")
  [ -x "${exec_start%% *}" ] || { say "ExecStart ${exec_start%% *} is not installed"; return 1; }
  systemctl mask cahsor-can0.service >/dev/null
  mkdir -p "/etc/systemd/system/$UNIT.d"
  {
    echo "# test/vm/systemd.sh: the guest has no IMU or GPS device, and under emulation loading the"
    echo "# daemon's ~250 shared libraries takes ~15 s (TimeoutStartSec=15s counts it); nothing else."
    echo "[Service]"
    echo "ExecStart="
    echo "ExecStart=$exec_start --set imu.enabled=false --set gps.enabled=false"
    echo "TimeoutStartSec=120s"
    # LeakSanitizer stops the world with ptrace, which the unit's SystemCallFilter refuses.
    if grep -Eq "^CAHSOR_SANITIZE:STRING=.*address" "$B/CMakeCache.txt"; then
      echo "Environment=ASAN_OPTIONS=detect_leaks=0"
    fi
  } >"/etc/systemd/system/$UNIT.d/50-vm.conf"
  systemctl daemon-reload
  say "unit: $(prop FragmentPath) + $(prop DropInPaths)"
  candump -L -r 67108864 can0 >"$BUS" 2>"$OUT/candump.err" &
  CAPTURE_PID=$!
  sleep 0.5
}

# ---------------------------------------------------------------------------------- ready
part_ready() {
  world_stop
  systemctl stop "$UNIT" 2>/dev/null
  local frames0
  frames0=$(daemon_frames)
  systemctl start --no-block "$UNIT"
  wait_until 90 journal_has "running: " || say "the daemon never logged 'running:'"
  sleep 3
  local state
  state=$(prop ActiveState)/$(prop SubState)
  check "no vehicle on the bus: not ready (unit $state)" test "$state" = activating/start
  check "no vehicle on the bus: silent ($(($(daemon_frames) - frames0)) frames)" \
    test "$(daemon_frames)" -eq "$frames0"
  local t_world
  t_world=$(uptime_us)
  world_start
  wait_until 30 is_state active
  check "the vehicle answers: ready (unit $(prop ActiveState))" is_state active
  local t_ready
  t_ready=$(prop ActiveEnterTimestampMonotonic)
  check "READY=1 came after the vehicle appeared (t $((t_ready / 1000)) ms > $((t_world / 1000)) ms)" \
    test "$t_ready" -gt "$t_world"
  frames_grew() { [ "$(daemon_frames)" -gt "$frames0" ]; }
  check "commands once ready" wait_until 60 frames_grew
  # LCM telemetry works under the unit (its self test: a multicast datagram to itself).
  check "LCM telemetry works under the unit (no failed self test)" \
    bash -c "! journalctl -u $UNIT -o cat --no-pager | grep -q 'LCM self test failed'"
}

# ---------------------------------------------------------------------------------- watchdog
part_watchdog() {
  world_start
  systemctl stop "$UNIT" 2>/dev/null
  # The manager's environment reaches this start only: the restart after the watchdog gets none.
  systemctl set-environment CAHSOR_TEST_STALL=control:4000
  systemctl start "$UNIT"
  systemctl unset-environment CAHSOR_TEST_STALL
  wait_until 20 is_state active
  local pid0 n0
  pid0=$(prop MainPID)
  n0=$(prop NRestarts)
  say "cahsord pid $pid0 runs with CAHSOR_TEST_STALL=control:4000"
  check "the stall hook fired" wait_until 30 journal_has "stalls now \(CAHSOR_TEST_STALL\)"
  world_stop  # the restarted daemon must wait for a vehicle
  new_pid() { local p; p=$(prop MainPID); [ "$p" != 0 ] && [ "$p" != "$pid0" ]; }
  check "systemd restarted the service" wait_until 60 new_pid
  check "because of the watchdog (journal: Watchdog timeout)" journal_has "Watchdog timeout"
  check "NRestarts $n0 -> $(prop NRestarts)" test "$(prop NRestarts)" -eq $((n0 + 1))
  local f1 state
  wait_until 90 invocation_has "running: "  # the new process is up (its libraries loaded)
  f1=$(daemon_frames)
  sleep 3
  state=$(prop ActiveState)/$(prop SubState)
  check "the restarted daemon without a vehicle: not ready (unit $state)" test "$state" = activating/start
  check "the restarted daemon without a vehicle: silent" test "$(daemon_frames)" -eq "$f1"
  world_start
  check "the vehicle back: ready" wait_until 30 is_state active
  frames_grew() { [ "$(daemon_frames)" -gt "$f1" ]; }
  check "the vehicle back: commands again" wait_until 60 frames_grew
}

# ---------------------------------------------------------------------------------- stop
part_stop() {
  daemon_ready || say "cahsord is not ready"
  moving() { awk -v v="$(last_speed)" 'BEGIN { exit !(v > 0.5 || v < -0.5) }'; }
  check "the vehicle drives under cahsord" wait_until 90 moving
  local v0 n0 t0 inv
  inv=$(prop InvocationID)
  v0=$(last_speed)
  n0=$(wc -l <"$BUS")
  t0=$SECONDS
  systemctl stop "$UNIT"
  local took=$((SECONDS - t0))
  sleep 1
  tail -n +"$((n0 + 1))" "$BUS" >"$OUT/stop.log"
  say "systemctl stop at $v0 m/s took ${took} s: Result=$(prop Result)" \
    "ExecMainCode=$(prop ExecMainCode) ExecMainStatus=$(prop ExecMainStatus)"
  # (systemd counts a death by SIGTERM as success too: the daemon's own last line tells them apart.)
  check "the daemon finished its own shutdown (Result=success, journal: 'stopped:')" \
    test "$(prop Result)" = success -a -n "$(journalctl "_SYSTEMD_INVOCATION_ID=$inv" -o cat \
    --no-pager | grep "stopped: ")"
  check "it stopped under control (journal)" journal_has "signal 15: stopping under control"
  local last_cmd
  last_cmd=$(grep -n " can0 111#" "$OUT/stop.log" | tail -1)
  say "last 0x111: ${last_cmd#*:}"
  check "its last 0x111 is a zero speed command" grep -Eq " 111#0000" <<<"$last_cmd"
  # The vehicle's speed when that last command went out: the last 0x221 before it.
  local v_end
  v_end=$(speed_of "$(head -n "${last_cmd%%:*}" "$OUT/stop.log" | grep " can0 221#" | tail -1)")
  check "the vehicle stood still when the daemon exited (0x221: $v_end m/s)" \
    awk -v v="$v_end" 'BEGIN { exit !(v <= 0.05 && v >= -0.05) }'
}

# ---------------------------------------------------------------------------------- hardening
part_hardening() {
  local ww=/srv/cahsor-probe args
  mkdir -p "$ww" && chmod 1777 "$ww"
  args=(--world-writable "$ww" --off-host 192.0.2.1)
  "$PROBE" --expect open "${args[@]}" >"$OUT/probe-open.txt" 2>&1
  check "outside the unit the probe may do everything it tries" test $? -eq 0
  grep -E "UNEXPECTED|unexpected" "$OUT/probe-open.txt"
  world_start
  systemctl stop "$UNIT" 2>/dev/null
  printf '[Service]\nExecStartPre=%s --expect sandboxed %s\n' "$PROBE" "${args[*]}" \
    >"/etc/systemd/system/$UNIT.d/60-probe.conf"
  systemctl daemon-reload
  systemctl start "$UNIT"
  local inv
  inv=$(prop InvocationID)
  journalctl "_SYSTEMD_INVOCATION_ID=$inv" -o cat --no-pager | grep "^probe:" >"$OUT/probe-unit.txt"
  sed 's/^/  /' "$OUT/probe-unit.txt"
  check "inside the unit every check came out as the hardening says" \
    grep -q "^probe: 0 unexpected" "$OUT/probe-unit.txt"
  check "... and the daemon started after it" is_state active
  rm -f "/etc/systemd/system/$UNIT.d/60-probe.conf"
  systemctl daemon-reload
}

say "guest: $(systemctl --version | head -1), PID 1 $(ps -p 1 -o comm=)"
if ! setup; then
  say "setup failed"
  exit 1
fi
for p in "$@"; do
  case $p in
    ready|watchdog|stop|hardening) say "---- $p"; t0=$SECONDS; "part_$p"; say "($p: $((SECONDS - t0)) s)" ;;
    *) say "unknown part '$p'"; failures+=("part $p") ;;
  esac
done
echo
if [ ${#failures[@]} -eq 0 ]; then
  say "all checks passed ($*)"
  exit 0
fi
say "${#failures[@]} checks failed:"
printf '  %s\n' "${failures[@]}"
exit 1
