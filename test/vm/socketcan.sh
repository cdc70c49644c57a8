#!/usr/bin/env bash
# SocketCAN for real: runs inside the test guest (tools/vm/run; a kernel with can, can-raw and vcan)
# as root, from the repository root:
#   test/vm/socketcan.sh BUILD_DIR PART...     PART: contract interop hil flood (or all)
#   contract  the CanPort contract suite and the SocketCAN specifics on vcan0, every case
#             mandatory (CAHSOR_REQUIRE_SOCKETCAN=1, CAHSOR_REQUIRE_SOCKETCAN_IFDOWN=1), none skipped
#   interop   can-utils against our tools: cansend -> hunter-can dump, candump -L -> hunter-can decode
#   hil       cahsord against hunter-sim over socketcan:vcan0 (CAHSOR_VM_HIL_SECONDS of simulated time)
#   flood     the same pair while cangen floods vcan0 at full rate (CAHSOR_VM_FLOOD_FRAMES frames): the
#             daemon lives on and its counters tell the truth (received + dropped = sent to it)
# Every frame on the bus is captured by candump with a receive buffer large enough to lose none
# (checked against the interface's own TX count), and is the reference the counters are held to.
# Outputs: $CAHSOR_VM_OUT/socketcan/<part>/ (tools/vm/run --out DIR keeps them).
set -uo pipefail
B=$(cd "${1:?usage: test/vm/socketcan.sh BUILD_DIR PART...}" && pwd)
shift
[ $# -gt 0 ] || set -- all
[ "$*" = all ] && set -- contract interop hil flood
ROOT=$(pwd)
OUT=${CAHSOR_VM_OUT:-$(mktemp -d)}/socketcan
# Everything is written to a local tmpfs first and copied to OUT at the end: OUT is a 9p share in
# the guest, too slow for a capture keeping up with a flood.
WORK=$(mktemp -d /tmp/cahsor-socketcan.XXXXXX)
CAHSOR_VM_HIL_SECONDS=${CAHSOR_VM_HIL_SECONDS:-10}
CAHSOR_VM_FLOOD_FRAMES=${CAHSOR_VM_FLOOD_FRAMES:-20000}
IFACE=vcan0
HUNTER_CAN=$B/tools/hunter-can/hunter-can
failures=()
pids=()

say() { echo "socketcan: $*"; }
check() {  # <description> <command...>: records a failure instead of stopping
  local what=$1
  shift
  if "$@"; then say "ok   $what"; else say "FAIL $what"; failures+=("$what"); fi
}
wait_for() {  # <file> <extended regex> <seconds>
  local end=$((SECONDS + $3))
  until grep -Eq "$2" "$1" 2>/dev/null; do
    [ "$SECONDS" -ge "$end" ] && return 1
    sleep 0.05
  done
}
stop_all() {
  local p
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  pids=()
  mkdir -p "$OUT" && cp -R "$WORK"/. "$OUT"/
}
trap stop_all EXIT

fresh_bus() {  # a new vcan0, so its TX count is this part's alone
  ip link del "$IFACE" 2>/dev/null
  ip link add dev "$IFACE" type vcan && ip link set "$IFACE" up
}
tx_packets() { ip -s link show "$IFACE" | awk '/TX:/ { getline; print $2; exit }'; }
# Starts candump -L on the bus into $1 (64 MiB receive buffer, drops reported) and returns once
# it demonstrably hears the bus: it has logged a sentinel frame 7FF#.
start_capture() {
  candump -L -d -r 67108864 "$IFACE" >"$1" 2>"$1.err" &
  CAPTURE_PID=$!
  pids+=("$CAPTURE_PID")
  local _
  for _ in $(seq 100); do
    cansend "$IFACE" 7FF#C0FFEE
    grep -q " 7FF#C0FFEE" "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  say "candump never heard the bus"
  return 1
}
# Stops it once it has logged a last sentinel 7FE#: every frame sent before is in the log.
stop_capture() {
  cansend "$IFACE" 7FE#E0
  wait_for "$1" " 7FE#E0" 60 || say "candump missed the last sentinel"
  kill -INT "$CAPTURE_PID" 2>/dev/null
  wait "$CAPTURE_PID" 2>/dev/null
}
frames_of() { grep -Ec " $IFACE ($1)#" "$2"; }  # <id regex> <candump -L log>
daemon_counter() {  # <name> <daemon log>: from the "CAN ...: rx N frames ..." line
  sed -nE "s/.*CAN [^ ]+:.*[ (]$1 ([0-9]+).*/\1/p" "$2" | tail -1
}
DAEMON_IDS='111|421|441|121|4A1'

# ---------------------------------------------------------------------------------- contract
part_contract() {
  local d=$WORK/contract bin=$B/test/can/test_can_contract
  mkdir -p "$d"
  fresh_bus
  local udp can
  udp=$("$bin" --list-test-names-only "*- UdpBackend" | grep -c "UdpBackend")
  can=$("$bin" --list-test-names-only "*- SocketCanBackend,[socketcan]" | grep -c .)
  say "contract: $can SocketCAN cases (the $udp contract cases + $((can - udp)) SocketCAN specifics)"
  CAHSOR_REQUIRE_SOCKETCAN=1 CAHSOR_REQUIRE_SOCKETCAN_IFDOWN=1 CAHSOR_TEST_CAN_IFACE=$IFACE \
    "$bin" "*- SocketCanBackend,[socketcan]" >"$d/contract.txt" 2>&1
  local rc=$?
  tail -4 "$d/contract.txt"
  check "contract suite on $IFACE exits 0" test "$rc" -eq 0
  [ "$rc" -eq 0 ] || cat "$d/contract.txt"
  check "no case skipped" bash -c "! grep -q CAHSOR-SKIPPED '$d/contract.txt'"
  check "every contract case has its SocketCAN instance" test "$((can - udp))" -ge 3
  check "all $can cases ran and passed" grep -Eq "All tests passed \(.* in $can test cases\)" \
    "$d/contract.txt"
}

# ---------------------------------------------------------------------------------- interop
part_interop() {
  local d=$WORK/interop
  mkdir -p "$d"
  fresh_bus
  # cansend -> hunter-can dump
  "$HUNTER_CAN" dump "socketcan:$IFACE" --count 5 --timeout 20 >"$d/dump.out" 2>"$d/dump.err" &
  local dump=$!
  wait_for "$d/dump.err" listening 20 || say "hunter-can dump never started"
  local sent=(111#04B000000000012C 421#01 123#R 1ABCDEF0#0102 7AB#)
  for f in "${sent[@]}"; do cansend "$IFACE" "$f"; done
  wait "$dump"
  local rc=$?
  check "hunter-can dump heard all 5 cansend frames" test "$rc" -eq 0
  local want
  want=$(printf "$IFACE %s\n" 111#04B000000000012C 421#01 123#R 1ABCDEF0#0102 7AB#)
  check "hunter-can dump prints them as candump -L does" \
    test "$(sed -E 's/^\([0-9.]+\) //' "$d/dump.out")" = "$want"

  # candump -L -> hunter-can decode: every frame the vehicle or the daemon puts on the bus, and
  # three that are not Hunter frames; decoded exactly as the same frames without a capture.
  local frames=(111#04B000000000012C 221#04B000000000012C 211#020300F301140007 7AB#00
    361#50640A5AFFEC010E 362#04000000 241#B610F0649C000005 252#0BB8FFCE000186A0
    263#010600232D400000 311#00003039FFFFFF9C 421#01 441#0000000000000000
    121#0101000000000003 4A1#4853452056312E32 1FFFFFFF#0102 123#R)
  start_capture "$d/candump.log" || return
  local t0 t1
  t0=$(date +%s.%N)
  for f in "${frames[@]}"; do cansend "$IFACE" "$f"; done
  t1=$(date +%s.%N)
  stop_capture "$d/candump.log"
  # The capture without the sentinels, and the same frames typed in.
  grep -v -e " 7FF#C0FFEE" -e " 7FE#E0" "$d/candump.log" >"$d/capture.log"
  printf '%s\n' "${frames[@]}" >"$d/typed.log"
  "$HUNTER_CAN" decode <"$d/capture.log" >"$d/capture.jsonl"
  "$HUNTER_CAN" decode <"$d/typed.log" >"$d/typed.jsonl"
  local strip='s/"line":[0-9]+,//; s/"timestamp_s":[0-9.]+,//; s/"interface":"[^"]*",//'
  check "candump -L captured all ${#frames[@]} frames" test "$(wc -l <"$d/capture.log")" -eq "${#frames[@]}"
  check "hunter-can decode reads the capture as it reads the frames" \
    diff <(sed -E "$strip" "$d/capture.jsonl") <(sed -E "$strip" "$d/typed.jsonl")
  check "every decoded line names $IFACE" \
    test "$(grep -c "\"interface\":\"$IFACE\"" "$d/capture.jsonl")" -eq "${#frames[@]}"
  # candump's times are the kernel's reception times (CLOCK_REALTIME): in order, inside the send.
  # shellcheck disable=SC2016  # (awk's $1)
  check "kernel timestamps lie in order inside the sending window" awk -v t0="$t0" -v t1="$t1" '
    { t = substr($1, 2, length($1) - 2) + 0; if (t < t0 || t > t1 || t < last) bad = 1; last = t }
    END { exit bad }' "$d/capture.log"
}

# ---------------------------------------------------------------------------------- hil
# cahsord (config/sim.yaml on socketcan:vcan0) and hunter-sim (the scripted human on RC 0x241,
# IMU and GPS on ptys). The guest is emulated (TCG: the simulator runs slower than real time,
# see tools/vm/README.md), so the daemon's staleness limits are 4 x the profile's: a slow world
# is not a stale one; everything else is config/sim.yaml.
SLOW_WORLD=(--set vehicle.motion_feedback_timeout_ms=400 --set vehicle.system_feedback_timeout_ms=2000
  --set human.timeout_ms=400 --set imu.timeout_ms=400 --set gps.timeout_ms=2000)
start_pair() {  # <dir>: daemon first (its socket is open before any vehicle frame), then the world
  local d=$1
  mkdir -p /tmp/cahsor-sim
  "$B/daemon/cahsord" --config "$ROOT/config/sim.yaml" --can "socketcan:$IFACE" "${SLOW_WORLD[@]}" \
    >"$d/daemon.txt" 2>&1 &
  DAEMON_PID=$!
  pids+=("$DAEMON_PID")
  wait_for "$d/daemon.txt" "running: " 60 || say "cahsord did not start"
  "$B/tools/sim/hunter-sim" hil --can "socketcan:$IFACE" --imu-link /tmp/cahsor-sim/imu \
    --gps-link /tmp/cahsor-sim/gps --driver human --laps 100 --duration "$2" \
    --csv "$d/sim.csv" >"$d/sim.txt" 2>&1 &
  SIM_PID=$!
  pids+=("$SIM_PID")
}
finish_pair() {  # <dir>: the world ends (its run is over), then the daemon (SIGINT)
  local d=$1
  wait "$SIM_PID"
  SIM_RC=$?
  sleep 0.5
  kill -INT "$DAEMON_PID"
  wait "$DAEMON_PID"
  DAEMON_RC=$?
  pids=("$CAPTURE_PID")
  stop_capture "$d/candump.log"
  cat "$d/sim.txt"
  grep -E "state |CAN $IFACE|stopped:" "$d/daemon.txt" | tail -12
}
# The counters the daemon, the world and the kernel keep, against the capture.
check_counters() {  # <dir>
  local d=$1 log=$1/candump.log
  local lines sentinels daemon_frames vcan_tx sim_tx rx dropped tx
  lines=$(wc -l <"$log")
  sentinels=$(frames_of "7FF|7FE" "$log")
  daemon_frames=$(frames_of "$DAEMON_IDS" "$log")
  vcan_tx=$(tx_packets)
  sim_tx=$(sed -nE 's/.*can rx [0-9]+ tx ([0-9]+).*/\1/p' "$d/sim.txt")
  rx=$(daemon_counter "rx" "$d/daemon.txt")
  dropped=$(daemon_counter "us" "$d/daemon.txt")
  tx=$(daemon_counter "tx" "$d/daemon.txt")
  say "bus: $lines frames captured, $vcan_tx sent on $IFACE (kernel), daemon $daemon_frames," \
    "world ${sim_tx:-?}, cangen $(frames_of 555 "$log")"
  say "daemon port: rx ${rx:-?}, dropped before it ${dropped:-?}, tx ${tx:-?}"
  check "the capture lost nothing (no DROPCOUNT, as many frames as $IFACE sent)" \
    test "$lines" -eq "$vcan_tx" -a "$(grep -c DROPCOUNT "$log" "$log.err" | awk -F: '{s += $2} END {print s}')" -eq 0
  check "the world's tx count is what the bus carried from it" \
    test "${sim_tx:-x}" = "$((lines - sentinels - daemon_frames - $(frames_of 555 "$log")))"
  check "daemon rx + dropped = every frame sent to it" \
    test "$((${rx:-0} + ${dropped:-0}))" -eq "$((lines - sentinels - daemon_frames))"
  check "daemon tx <= its frames on the bus" test "${tx:-x}" -le "$daemon_frames"
  check "daemon tx failed 0" test "$(daemon_counter failed "$d/daemon.txt")" = 0
}

part_hil() {
  local d=$WORK/hil
  mkdir -p "$d"
  fresh_bus
  start_capture "$d/candump.log" || return
  start_pair "$d" "$CAHSOR_VM_HIL_SECONDS"
  finish_pair "$d"
  check "hunter-sim ran to its end" test "$SIM_RC" -eq 0
  check "cahsord stopped on SIGINT with status 0" test "$DAEMON_RC" -eq 0
  check_counters "$d"
  check "cahsord enabled CAN mode (one 0x421)" test "$(frames_of 421 "$d/candump.log")" -ge 1
  local moving
  moving=$(grep -E " $IFACE 111#" "$d/candump.log" | grep -vc " 111#0000000000000000")
  check "cahsord drove: $moving non-zero 0x111 commands" test "$moving" -gt 0
  local top
  top=$(awk -F, 'NR > 1 && $8 > m { m = $8 } END { printf "%.2f", m }' "$d/sim.csv")
  check "the simulated vehicle moved (top speed $top m/s)" awk -v v="$top" 'BEGIN { exit !(v > 0.3) }'
}

part_flood() {
  local d=$WORK/flood
  mkdir -p "$d"
  fresh_bus
  start_capture "$d/candump.log" || return
  start_pair "$d" 600
  # Once the daemon drives, cangen floods at full rate (no gap; it polls when the socket's send
  # buffer is full, so every frame is sent), then the world runs on for a few seconds.
  wait_for "$d/candump.log" " 111#(0[1-9A-F]|[1-9A-F][0-9A-F])" 120 || say "no non-zero 0x111 before the flood"
  local t0=$SECONDS
  cangen "$IFACE" -g 0 -p 10 -I 555 -L 8 -D i -n "$CAHSOR_VM_FLOOD_FRAMES"
  local flood_rc=$? flood_s=$((SECONDS - t0))
  say "cangen: $CAHSOR_VM_FLOOD_FRAMES frames in ${flood_s} s"
  local before
  before=$(frames_of 111 "$d/candump.log")
  sleep 3
  check "cahsord still commands after the flood" test "$(frames_of 111 "$d/candump.log")" -gt "$before"
  check "cahsord is alive" kill -0 "$DAEMON_PID"
  kill -INT "$SIM_PID"
  finish_pair "$d"
  check "cangen sent every frame" test "$flood_rc" -eq 0 -a "$(frames_of 555 "$d/candump.log")" -eq "$CAHSOR_VM_FLOOD_FRAMES"
  check "cahsord stopped on SIGINT with status 0" test "$DAEMON_RC" -eq 0
  check_counters "$d"
}

modprobe -q vcan 2>/dev/null
# The reference capture needs a receive buffer no flood fills (candump -r; guest only).
sysctl -qw net.core.rmem_max=67108864
for p in "$@"; do
  case $p in
    contract|interop|hil|flood) say "---- $p"; "part_$p" ;;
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
