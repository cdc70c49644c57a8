#!/usr/bin/env bash
# The dataset tests' recordings and datasets (CTest fixture cahsor_dataset_logs), all made here
# from the simulator in a few seconds, nothing committed:
#   collect_truth.lcmlog   hunter-sim collect, 30 s (CAHSOR_SIM_TRUTH included)
#   maneuver_truth.lcmlog  the test strip (config/sim/course_test.yaml): 4.8 m/s, full lock on
#                          pavement (the inside wheels lift, it rolls over, is put back on its
#                          wheels, at a pose the simulator draws), then standing
#   straight_truth.lcmlog  the test strip from its start, 11 s at 2 m/s along it, from the
#                          pavement cell into the grass cell
#   collect.lcmlog, maneuver.lcmlog, straight.lcmlog: the same without the truth channel (what a
#                          vehicle records)
#   collect_a, collect_b   the collect log built twice (determinism)
#   maneuver, straight     those logs, with the grass cell declared held out (maneuver.yaml)
#   maneuver_level         the maneuver log with every view cut at the body level (views.level)
# usage: make_logs.sh HUNTER_SIM CAHSOR_DATASET SOURCE_DIR OUT_DIR
set -euo pipefail
sim=$1 ds=$2 root=$3 out=$4
rm -rf "$out"
mkdir -p "$out"
"$sim" collect --duration 30 --seed 3 --log "$out/collect_truth.lcmlog" --quiet
"$sim" course --course "$root/config/sim/course_test.yaml" --seed 4 --recover 1.5 \
  --driver "maneuver:2.0:4.8:0,2.0:4.8:0.4,4.0:0:0" \
  --log "$out/maneuver_truth.lcmlog" --quiet
"$sim" course --course "$root/config/sim/course_test.yaml" --seed 4 --driver "maneuver:11.0:2.0:0" \
  --log "$out/straight_truth.lcmlog" --quiet
for l in collect maneuver straight; do
  "$ds" strip "$out/${l}_truth.lcmlog" "$out/$l.lcmlog"
done
for d in collect_a collect_b; do
  "$ds" build --vehicle "$root/config/sim.yaml" --out "$out/$d" --no-progress "$out/collect.lcmlog"
done
for l in maneuver straight; do
  "$ds" build --vehicle "$root/config/sim.yaml" --config "$root/test/dataset/maneuver.yaml" \
    --out "$out/$l" --no-progress "$out/$l.lcmlog"
done
{ cat "$root/test/dataset/maneuver.yaml"; printf 'views:\n  level: true\n'; } >"$out/maneuver_level.yaml"
"$ds" build --vehicle "$root/config/sim.yaml" --config "$out/maneuver_level.yaml" \
  --out "$out/maneuver_level" --no-progress "$out/maneuver.lcmlog"
