#!/bin/sh
# hunter-can send -> hunter-can dump over the UDP backend on loopback. Run inside tools/netns-run.
# usage: send_dump.sh HUNTER_CAN WORKDIR
set -eu
tool=$1
dir=$2
mkdir -p "$dir"
out=$dir/dump.out
err=$dir/dump.err
rm -f "$out" "$err"
"$tool" dump udp:21001:127.0.0.1:21002 --count 4 --timeout 20 >"$out" 2>"$err" &
pid=$!
# Wait until dump has bound its socket (it says so on stderr), polling, no fixed sleep.
i=0
until grep -q "listening" "$err" 2>/dev/null; do
  i=$((i + 1))
  if [ "$i" -gt 400 ]; then echo "dump never started"; cat "$err"; kill "$pid"; exit 1; fi
  sleep 0.05
done
"$tool" send udp:21002:127.0.0.1:21001 111#04B000000000012C 421#0100000000000000 123#R 20000040#0000000000000000
wait "$pid"
# Strip the "(timestamp) " prefix; the rest is exact.
got=$(sed 's/^([0-9.]*) //' "$out")
want="udp 111#04B000000000012C
udp 421#0100000000000000
udp 123#R
udp 20000040#0000000000000000"
if [ "$got" != "$want" ]; then
  echo "dump output differs"; echo "--- got"; echo "$got"; echo "--- want"; echo "$want"; exit 1
fi
grep -q "hunter-can: bus bus_off" "$err" || { echo "bus-off not reported"; cat "$err"; exit 1; }
echo "send -> dump ok"
