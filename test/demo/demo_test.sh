#!/usr/bin/env bash
# run_demo_short: tools/run-demo --duration 8 (per arm: envelope only, then CAHSOR where this
# daemon has it; 16 s of driving, as long as the one 15 s arm it replaced) on an existing build
# tree, then check_summary.py; then the dataset builder on the envelope arm's recording, which
# is cahsord's own (lcm-logger of its CAHSOR_ channels: raw CAN, IMU and GPS bytes, camera
# frames; the simulator's truth is in its own log, not in it), as it would be on the vehicle.
#   demo_test.sh SOURCE_DIR BINARY_DIR OUT_DIR
set -euo pipefail
src=$1 bin=$2 out=$3
"$src/tools/run-demo" --duration 8 --no-install --no-build --build "$bin" --out "$out"
/usr/bin/python3 "$(dirname "$0")/check_summary.py" "$out"

log=$out/envelope/run/telemetry.lcmlog
rm -rf "$out/dataset"
if "$bin/daemon/cahsor-lcm-decode" "$log" --summary | grep -q CAHSOR_SIM_TRUTH; then
  echo "demo_test: $log carries the simulator's truth; it should be cahsord's recording only"
  exit 1
fi
"$bin/tools/dataset/cahsor-dataset" build --vehicle "$src/config/sim.yaml" --out "$out/dataset" \
  --no-progress "$log" 2>&1 | tee "$out/dataset.log"
grep -Eq 'telemetry.lcmlog: .* [1-9][0-9]* samples' "$out/dataset.log" ||
  { echo "demo_test: no dataset sample from cahsord's recording $log"; exit 1; }
