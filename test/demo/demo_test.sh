#!/usr/bin/env bash
# run_demo_short: tools/run-demo --duration 8 (per arm: envelope only, then CAHSOR where this
# daemon has it; 16 s of driving, as long as the one 15 s arm it replaced) on an existing build
# tree, then check_summary.py.
#   demo_test.sh SOURCE_DIR BINARY_DIR OUT_DIR
set -euo pipefail
src=$1 bin=$2 out=$3
"$src/tools/run-demo" --duration 8 --no-install --no-build --build "$bin" --out "$out"
/usr/bin/python3 "$(dirname "$0")/check_summary.py" "$out"
