#!/usr/bin/env bash
# The shared-control filter's budgets (issue 14 §5), measured in one run on this machine:
#  - the filter's grid tick (>= 1000 candidates, VSI) in ms and against the FLOP bound measured
#    at start-up (bench_shared_control), and against PyTorch on the same work (bench_torch.py
#    --filter; OPENBLAS_CORETYPE unset for that command only);
#  - human sample -> 0x111 with the filter off and on, and the control thread's allocations
#    (bench_human_to_can with the weight file).
#   daemon/bench/run_filter_bench.sh [weights.cahw]       BUILD=build/release by default
#   ISAS="avx512 avx2" (default: both where this CPU has them; the first one's is the main row)
set -euo pipefail
cd "$(dirname "$0")/../.."
ROOT=$(pwd)
BUILD=${BUILD:-$ROOT/build/release}
WEIGHTS=${1:-$ROOT/models/weights/cahsor_tron.cahw}
OUT=$BUILD/filter_bench
mkdir -p "$OUT"
cmake -S "$ROOT" -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCAHSOR_BENCH=ON \
  >"$OUT/configure.log" 2>&1 || { cat "$OUT/configure.log"; exit 1; }
cmake --build "$BUILD" -j2 --target bench_shared_control bench_human_to_can >"$OUT/build.log" 2>&1 ||
  { cat "$OUT/build.log"; exit 1; }

echo "# $(date -u +%FT%TZ) $(uname -n), load average: $(cut -d' ' -f1-3 /proc/loadavg)"
if [ -z "${ISAS:-}" ]; then
  ISAS=avx2
  grep -q avx512f /proc/cpuinfo && ISAS="avx512 avx2"
fi
for isa in $ISAS; do
  "$BUILD/daemon/bench/bench_shared_control" --weights "$WEIGHTS" --isa "$isa" |
    tee "$OUT/ours_$isa.txt"
done
first=${ISAS%% *}
n=$(awk '/^filter_tick\(VSI, grid/ {print $(NF-6) - 1}' "$OUT/ours_$first.txt")
env -u OPENBLAS_CORETYPE PYTHONPATH="$ROOT/tools/train" /usr/bin/python3 \
  "$ROOT/tools/train/bench_torch.py" --weights "$WEIGHTS" --filter "$n" | tee "$OUT/torch.txt"
"$ROOT/tools/netns-run" "$BUILD/daemon/bench/bench_human_to_can" 4000 0 "$WEIGHTS" |
  tee "$OUT/latency.txt"
echo "# load average after: $(cut -d' ' -f1-3 /proc/loadavg)"

/usr/bin/python3 - "$OUT" $ISAS <<'PYEOF'
import re, sys
out, isas = sys.argv[1], sys.argv[2:]
def parse(isa):
    rows = {}
    for line in open(f"{out}/ours_{isa}.txt"):
        if line.startswith("#") or line.startswith("case"):
            continue
        f = line.split()
        name = " ".join(f[:-7])
        rows[name] = dict(cand=int(f[-7]), med=float(f[-6]), min=float(f[-5]), bound=float(f[-2]), xb=float(f[-1]))
    return rows
ours = parse(isas[0])
torch_min = None
for line in open(f"{out}/torch.txt"):
    if line.startswith("filter_tick"):
        torch_min = float(line.split()[-2])
lat = {}
label = None
for line in open(f"{out}/latency.txt"):
    if line.startswith("(a) "):
        label = line[4:].strip()
    m = re.search(r"sample -> frame written\s+n=(\d+)\s+p50=\s*([\d.]+)", line)
    if m and label:
        lat[label] = float(m.group(2))
    m = re.search(r"heap allocations in the control thread during the run: (\d+)", line)
    if m and label:
        lat[label + " allocations"] = int(m.group(1))
g = ours["filter_tick(VSI, grid, new psi)"]
e = ours["filter_tick(VSI, human ok, new psi)"]
c = ours["filter_tick(VSI, human ok, same psi)"]
print()
print("| budget (issue 14 §5) | target | measured |")
print("|---|---|---|")
for isa in isas:
    gi = parse(isa)["filter_tick(VSI, grid, new psi)"]
    print(f"| filter grid tick, {gi['cand']} candidates, VSI, {isa} | - | {gi['min'] / 1e3:.3f} ms (min), {gi['med'] / 1e3:.3f} ms (median) |")
    print(f"| ... against its FLOP bound ({gi['bound']:.0f} us, {isa}) | <= 1.3x | {gi['xb']:.2f}x |")
if torch_min:
    print(f"| ... {isas[0]} against PyTorch on the same work ({torch_min / 1e3:.3f} ms) | >= 10x | {torch_min / g['min']:.1f}x |")
print(f"| filter tick, human's command feasible, new psi, {isas[0]} | - | {e['min']:.1f} us (min), {e['med']:.1f} us (median), {e['xb']:.2f}x bound |")
print(f"| filter tick, human's command feasible, same psi, {isas[0]} | - | {c['min']:.1f} us (min), {c['med']:.1f} us (median) |")
for k, v in lat.items():
    if k.endswith("allocations"):
        print(f"| control-thread allocations, {k[:-12]} | 0 | {v} |")
    else:
        print(f"| human sample -> 0x111 p50, {k} | unchanged | {v:.1f} us |")
PYEOF
