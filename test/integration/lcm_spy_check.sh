#!/usr/bin/env bash
# tools/lcm-spy starts headless (Xvfb) with the project's types jar and finds every LCM type of
# the project. Run inside tools/netns-run.   lcm_spy_check.sh SOURCE_DIR JAR EXPECTED_TYPES
set -euo pipefail
src=$1 jar=$2 expected=$3
out=$(mktemp)
trap 'rm -f "$out"' EXIT
CAHSOR_LCM_JAR=$jar timeout 25 xvfb-run -a "$src/tools/lcm-spy" >"$out" 2>&1 &
pid=$!
for _ in $(seq 1 200); do
  grep -q "Found [0-9]* LCM types" "$out" && break
  sleep 0.1
done
kill "$pid" 2>/dev/null || true
wait "$pid" 2>/dev/null || true
cat "$out"
found=$(sed -n 's/.*Found \([0-9]*\) LCM types.*/\1/p' "$out" | head -1)
[ -n "$found" ] || { echo "lcm-spy did not report its types"; exit 1; }
[ "$found" -ge "$expected" ] || { echo "lcm-spy found $found types, expected >= $expected"; exit 1; }
echo "lcm-spy: $found types"
