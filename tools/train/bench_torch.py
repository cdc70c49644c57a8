#!/usr/bin/env python3
"""PyTorch baseline for the C++ inference benchmarks: same weight file, one thread.

Run it as a benchmark command, with OPENBLAS_CORETYPE unset for this command only (the
environment forces OpenBLAS's AVX2 kernel otherwise; never unset it in tests):

    env -u OPENBLAS_CORETYPE PYTHONPATH=tools/train /usr/bin/python3 tools/train/bench_torch.py \
        --weights build/<you>/models_golden/weights_seed7.cahw

Without --weights it uses fixed random weights (seed 7, the golden weights). Prints one line per
case: network, batch, median and min wall time per call, and per item, over --repeats timed
calls after warm-up. Figures are only comparable with C++ figures taken in the same run on the
same machine.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

# Before torch/OpenBLAS load: one thread everywhere (OpenMP, OpenBLAS), as the C++ side gets.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import torch  # noqa: E402

from cahsor_nets import container  # noqa: E402
from cahsor_nets.export import file_tensors, load_folded, random_model  # noqa: E402
from cahsor_nets.metadata import synthetic_metadata  # noqa: E402
from cahsor_nets.nets import CMD_RAW  # noqa: E402


def timeit(fn, repeats: int, min_seconds: float) -> tuple[float, float]:
    fn()
    fn()
    times = []
    t_end = time.perf_counter() + min_seconds
    while len(times) < repeats or (time.perf_counter() < t_end and len(times) < 50 * repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times)


def filter_tick(m, n: int, g, row) -> None:
    """The shared-control filter's grid tick as PyTorch writes it: the VSI heads on the human's
    command and n candidates sharing one representation and history, the limits, the argmin of
    the normalised distance among the feasible ones (the slowest-safe fallback when none is)."""
    rep = torch.cat([torch.nn.functional.normalize(torch.randn(1, 512, generator=g), dim=-1)
                     for _ in range(2)], dim=-1)
    cand = torch.rand(n + 1, 2, generator=g) * torch.tensor([2.2, 0.4]) - torch.tensor([0.0, 0.2])
    hist = torch.tensor([[2.0, 0.1, 1.9, 0.09, 1.8, 0.08]])
    limits = torch.tensor([1e-7, 1e-7, 1e-7])  # nothing feasible, as in the C++ case
    scale = torch.tensor([1 / 3.0, 1 / 0.38])
    human = cand[:1]

    def tick():
        y = m.heads_vsi(rep.expand(n + 1, -1), torch.cat([cand, hist.expand(n + 1, -1)], -1))
        ok = (y.abs() <= limits).all(-1)
        cost = (((cand - human) * scale) ** 2).sum(-1)
        cost = torch.where(ok, cost, torch.full_like(cost, float("inf")))
        best = int(cost.argmin())
        if not bool(ok[best]):
            best = int((y.abs() / limits).amax(-1).argmin())
        return best

    row(f"filter_tick(VSI, {n} cand)", n + 1, tick)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weights", help="a .cahw weight file (default: random weights, seed 7)")
    ap.add_argument("--repeats", type=int, default=7, help="at least this many timed calls per case")
    ap.add_argument("--min-seconds", type=float, default=0.3, help="keep timing at least this long")
    ap.add_argument("--quick", action="store_true", help="skip the 765-patch, 4400-query and MPPI cases")
    ap.add_argument("--filter", type=int, metavar="N",
                    help="only the shared-control filter's grid tick on N candidates "
                         "(daemon/bench/bench_shared_control.cpp, the same work)")
    args = ap.parse_args(argv)

    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)
    if args.weights:
        tensors = container.read(args.weights).tensors
        source = args.weights
    else:
        tensors = file_tensors(random_model(7), synthetic_metadata(7))
        source = "random seed 7"
    m = load_folded(tensors, torch.float32).eval()
    g = torch.Generator().manual_seed(0)
    cores = os.environ.get("OPENBLAS_CORETYPE", "<unset>")
    print(f"# PyTorch {torch.__version__}, threads {torch.get_num_threads()}, "
          f"OPENBLAS_CORETYPE={cores}, weights: {source}")
    print(f"# {torch.__config__.parallel_info().splitlines()[0]}")
    print(f"{'case':<28}{'batch':>7}{'median_us':>14}{'min_us':>12}{'per_item_us':>14}")

    def row(name: str, batch: int, fn) -> None:
        med, mn = timeit(fn, args.repeats, args.min_seconds)
        print(f"{name:<28}{batch:>7}{med * 1e6:>14.1f}{mn * 1e6:>12.1f}{med * 1e6 / batch:>14.2f}",
              flush=True)

    if args.filter:
        with torch.inference_mode():
            filter_tick(m, args.filter, g, row)
        return 0

    patch_batches = [1, 51] if args.quick else [1, 51, 765]
    query_batches = [1, 100, 1000] if args.quick else [1, 100, 1000, 4400]
    with torch.inference_mode():
        for b in patch_batches:
            p = torch.rand(b, 3, 64, 64, generator=g)
            row("vision_encoder", b, lambda p=p: m.vs.vision(p))
        for b in patch_batches:
            p = torch.rand(b, 3, 64, 64, generator=g)
            s = torch.randn(b, 2, generator=g)
            row("vs_encoder(patch,speed)", b, lambda p=p, s=s: m.vs(p, s))
        for b in query_batches:
            s = torch.randn(b, 2, generator=g)
            row("speed_encoder", b, lambda s=s: m.vs.speed(s))
        for b in query_batches:
            pv, ps = torch.randn(b, 512, generator=g), torch.randn(b, 512, generator=g)
            row("vs_fusion(psiV,psiS)", b, lambda pv=pv, ps=ps: m.vs.fuse(pv, ps))
        x = torch.randn(1, 400, 3, generator=g)
        row("psd(400x3)", 1, lambda: m.inertia.psd_features(x, m.inertia.accel_mean, m.inertia.accel_std))
        a, w = torch.randn(1, 400, 3, generator=g), torch.randn(1, 400, 3, generator=g)
        row("inertia_encoder", 1, lambda: m.inertia(a, w))
        for name, heads, r in (("heads_vs", m.heads_vs, 512), ("heads_i", m.heads_i, 512),
                               ("heads_vsi", m.heads_vsi, 1024)):
            for b in query_batches:
                rep = torch.nn.functional.normalize(torch.randn(b, r, generator=g), dim=-1)
                cmd = torch.randn(b, CMD_RAW, generator=g)  # candidate + 3 history commands
                row(f"{name}(3 heads)", b, lambda h=heads, rep=rep, cmd=cmd: h(rep, cmd))

        for kind, r in (("vs", 512), ("i", 512), ("vsi", 1024)):
            nv = {f: torch.from_numpy(tensors[f"novelty_{kind}.{f}"]) for f in
                  ("mean", "components", "variances", "residual_variances")}
            psi = torch.nn.functional.normalize(torch.randn(1, r, generator=g), dim=-1)

            def novelty(nv=nv, psi=psi):  # FORMAT.md §3.8, as a trainer would write it
                d = psi - nv["mean"]
                p = d @ nv["components"].T
                e = d - p @ nv["components"]
                return torch.sqrt((p * p / nv["variances"]).sum(-1) + (e * e / nv["residual_variances"]).sum(-1))

            row(f"novelty_{kind}", 1, novelty)

        # Composite cycles, batched the obvious way in PyTorch (each patch encoded once, no
        # algebraic factoring), for side-by-side with the C++ query paths.
        grid_v = m.vs.vision(torch.rand(765, 3, 64, 64, generator=g)) if not args.quick else None
        if grid_v is not None:
            new = torch.rand(51, 3, 64, 64, generator=g)
            q = 4400  # 550 samples x 8 steps, speed varying per step
            idx = torch.randint(0, 765, (q,), generator=g)
            spd, cmd = torch.randn(q, 2, generator=g), torch.randn(q, CMD_RAW, generator=g)

            def mppi_cycle():
                grid_v[:51] = m.vs.vision(new)  # the 51 new patches of this frame
                psi = m.vs.fuse(grid_v[idx], m.vs.speed(spd))
                return m.heads_vs(psi, cmd)

            row("mppi_cycle(51 new, 4400 q)", q, mppi_cycle)
        p1, s1 = torch.rand(1, 3, 64, 64, generator=g), torch.randn(1, 2, generator=g)
        cand = torch.randn(1000, 2, generator=g)
        hist = torch.randn(1, CMD_RAW - 2, generator=g)

        def shared_tick():
            rep = torch.cat([m.vs(p1, s1), m.inertia(a, w)], dim=-1)
            return m.heads_vsi(rep.expand(1000, -1), torch.cat([cand, hist.expand(1000, -1)], -1))

        row("shared_tick(VSI, 1000 cand)", 1000, shared_tick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
