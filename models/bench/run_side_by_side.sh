#!/usr/bin/env bash
# Side-by-side benchmark in one run: our kernels (each x86 backend) and PyTorch on the same
# weight file and machine, then one table with the FLOP bound of this machine.
#
#   models/bench/run_side_by_side.sh            # full run (a few minutes)
#   QUICK=1 models/bench/run_side_by_side.sh    # skip the 765-patch / 4400-query cases
#   ISAS="avx512 avx2 scalar" ...               # which of our backends (scalar is slow: quick only)
#
# OPENBLAS_CORETYPE (set in this environment, forcing OpenBLAS's AVX2 kernel) is unset for the
# PyTorch command only. Both sides run one thread except the rows marked thr=2.
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
BUILD=${BUILD:-$ROOT/build/models-bench}
ISAS=${ISAS:-"avx512 avx2"}
PY=/usr/bin/python3
OUT=$BUILD/side_by_side
mkdir -p "$OUT"

cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAHSOR_MODELS_ONLY=ON \
  -DCAHSOR_TESTS=OFF -DCAHSOR_BENCH=ON >"$OUT/configure.log" 2>&1 || { cat "$OUT/configure.log"; exit 1; }
cmake --build "$BUILD" -j2 --target bench_models >"$OUT/build.log" 2>&1 || { cat "$OUT/build.log"; exit 1; }

WEIGHTS=$OUT/weights_seed7.cahw
PYTHONPATH=$ROOT/tools/train $PY -m cahsor_nets.export --random-seed 7 --out "$WEIGHTS" >/dev/null

quick=()
[ "${QUICK:-0}" = 1 ] && quick=(--quick)
echo "# $(date -u +%FT%TZ) $(uname -n), load average: $(cut -d' ' -f1-3 /proc/loadavg)"
for isa in $ISAS; do
  q=("${quick[@]}")
  [ "$isa" = scalar ] && q=(--quick)
  "$BUILD/models/bench/bench_models" --weights "$WEIGHTS" --isa "$isa" "${q[@]}" | tee "$OUT/ours_$isa.txt"
done
env -u OPENBLAS_CORETYPE PYTHONPATH=$ROOT/tools/train $PY "$ROOT/tools/train/bench_torch.py" \
  --weights "$WEIGHTS" "${quick[@]}" | tee "$OUT/torch.txt"
echo "# load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

$PY - "$OUT" $ISAS <<'PYEOF'
import sys, os
out, isas = sys.argv[1], sys.argv[2:]
def parse_ours(path):
    rows = {}
    for line in open(path):
        if line.startswith("#") or line.startswith("case"):
            continue
        # case names contain spaces: the last 11 fields are numeric/isa columns
        f = line.split()
        name = " ".join(f[:-11]); isa, batch, thr = f[-11], int(f[-10]), int(f[-9])
        med, mn, cpu, _, mflop, gfl, bound, xb = f[-8:]
        rows[(name, batch, thr)] = dict(med=float(med), min=float(mn), cpu=float(cpu), mflop=float(mflop),
                                        bound=bound, xb=xb, gfl=float(gfl))
    return rows
def parse_torch(path):
    rows = {}
    for line in open(path):
        if line.startswith("#") or line.startswith("case"):
            continue
        f = line.split()
        name = " ".join(f[:-4]); batch = int(f[-4])
        rows[(name, batch)] = dict(med=float(f[-3]), min=float(f[-2]))
    return rows
ours = {i: parse_ours(os.path.join(out, f"ours_{i}.txt")) for i in isas}
torch = parse_torch(os.path.join(out, "torch.txt"))
keys = []
for i in isas:
    for k in ours[i]:
        if k not in keys:
            keys.append(k)
hdr = f"{'case':<30}{'batch':>6}{'thr':>4}"
for i in isas:
    hdr += f"{i + ' min_us':>16}{'med_us':>11}"
hdr += f"{'cpu_us':>11}{'torch min_us':>14}{'med_us':>11}{'speedup':>9}{'MFLOP':>10}{'bound_us':>10}{'x_bound':>8}"
print()
print("Side by side (min and median wall time per call; cpu_us = mean CPU time per call of the calling"
      " thread, first backend; speed-up = torch min / ours min, first backend; bound = FLOP at the"
      " first backend's peak x threads, x_bound = ours min / bound)")
print(hdr)
for k in keys:
    name, batch, thr = k
    line = f"{name:<30}{batch:>6}{thr:>4}"
    first = None
    for i in isas:
        r = ours[i].get(k)
        if r is None:
            line += f"{'-':>16}{'-':>11}"
            continue
        first = first or r
        line += f"{r['min']:>16.1f}{r['med']:>11.1f}"
    line += f"{first['cpu']:>11.1f}" if first else f"{'-':>11}"
    t = torch.get((name, batch)) if thr == 1 or name.startswith("mppi_cycle") else None
    if t:
        sp = t['min'] / first['min'] if first else float('nan')
        line += f"{t['min']:>14.1f}{t['med']:>11.1f}{sp:>8.1f}x"
    else:
        line += f"{'-':>14}{'-':>11}{'-':>9}"
    line += f"{first['mflop']:>10.2f}{first['bound']:>10}{first['xb']:>8}" if first else ""
    print(line)
PYEOF
