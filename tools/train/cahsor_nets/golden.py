"""Golden vectors for the C++ inference path (models/FORMAT.md §5-6).

    python3 -m cahsor_nets.golden --out-dir DIR [--seed 7]   # weights_seed7.cahw + vectors_seed7.cahw
    python3 -m cahsor_nets.golden --kernels FILE              # small kernel-level vectors
    python3 -m cahsor_nets.golden --weights W.cahw --out V.cahw  # vectors for a shipped weight file

References are computed in float64 from the float32 tensors exactly as stored in the files.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import scipy.signal
import torch
import torch.nn.functional as F

from . import container, metadata
from .export import file_tensors, git_commit, load_folded, provenance, random_model
from .nets import CMD_HISTORY, FS_HZ, IMU_WINDOW

F64 = torch.float64


def _f32(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float32)


def _t(a: np.ndarray) -> torch.Tensor:
    """float32 values as float64 tensor (exact)."""
    return torch.from_numpy(_f32(a).astype(np.float64))


def _np(t: torch.Tensor) -> np.ndarray:
    return t.detach().numpy().astype(np.float32)


def imu_windows(rng: np.random.Generator, b: int, gravity: bool) -> np.ndarray:
    """Plausible 2 s IMU windows: offset, a few sinusoids, noise and a drift, [b, 400, 3]."""
    t = np.arange(IMU_WINDOW) / FS_HZ
    out = np.empty((b, IMU_WINDOW, 3))
    for i in range(b):
        for a in range(3):
            x = rng.normal(0, 0.3) + (9.81 if gravity and a == 2 else 0.0)
            for _ in range(3):
                x = x + rng.uniform(0.1, 2.0) * np.sin(2 * np.pi * rng.uniform(0.5, 60) * t + rng.uniform(0, 6.3))
            x = x + rng.normal(0, 0.4, IMU_WINDOW) + rng.normal(0, 0.5) * t
            out[i, :, a] = x
    return _f32(out)


def psd_reference(x: np.ndarray) -> np.ndarray:
    return _f32(scipy.signal.periodogram(_f32(x).astype(np.float64), fs=FS_HZ, axis=-2)[1])


def candidates(rng: np.random.Generator, n: int) -> np.ndarray:
    """Candidate commands (v m/s, δ rad) [n, 2] over the Hunter SE's range."""
    return _f32(np.stack([rng.uniform(-1.0, 4.8, n), rng.uniform(-0.51, 0.51, n)], axis=1))


def history(rng: np.random.Generator, n: int, newest: np.ndarray | None = None) -> np.ndarray:
    """Command histories [n, 6] (v₋₁, δ₋₁, v₋₂, δ₋₂, v₋₃, δ₋₃): a random walk back from `newest`
    (or a random command), in steps of a few cm/s and mrad, like 20 ms apart."""
    h = np.empty((n, 2 * CMD_HISTORY))
    cur = candidates(rng, n).astype(np.float64) if newest is None else np.asarray(newest, np.float64)
    for j in range(CMD_HISTORY):
        cur = cur + np.stack([rng.normal(0, 0.08, n), rng.normal(0, 0.02, n)], axis=1)
        h[:, 2 * j:2 * j + 2] = cur
    return _f32(h)


def commands(rng: np.random.Generator, n: int) -> np.ndarray:
    """Raw command rows [n, 8]: candidate (v, δ), then a history of 3 commands near it."""
    c = candidates(rng, n)
    return _f32(np.concatenate([c, history(rng, n, c)], axis=1))


def speeds(rng: np.random.Generator, n: int) -> np.ndarray:
    return _f32(np.stack([rng.uniform(-1.0, 4.8, n), rng.uniform(-0.6, 0.6, n)], axis=1))


def unit_rows(rng: np.random.Generator, n: int, d: int) -> np.ndarray:
    x = rng.normal(size=(n, d))
    return _f32(x / np.linalg.norm(x, axis=1, keepdims=True))


@torch.no_grad()
def network_vectors(tensors: dict[str, np.ndarray], seed: int) -> dict[str, np.ndarray]:
    m = load_folded(tensors, F64)
    rng = np.random.default_rng(1000 + seed)
    g: dict[str, np.ndarray] = {}

    x = imu_windows(rng, 4, gravity=True)
    g["golden.psd.in"] = x
    g["golden.psd.out"] = psd_reference(x)

    p = _f32(rng.uniform(0, 1, (8, 3, 64, 64)))
    g["golden.vision.in"] = p
    stages = m.vs.vision.stages(_t(p))
    for i, s in enumerate(stages, 1):
        g[f"golden.vision.stage{i}"] = _np(s)
    g["golden.vision.trunk"] = _np(stages[-1].flatten(1))
    g["golden.vision.out"] = _np(m.vs.vision(_t(p)))

    s = speeds(rng, 16)
    g["golden.speed.in"] = s
    g["golden.speed.out"] = _np(m.vs.speed(_t(s)))

    p = _f32(rng.uniform(0, 1, (8, 3, 64, 64)))
    s = speeds(rng, 8)
    g["golden.vs.in_patch"], g["golden.vs.in_speed"] = p, s
    g["golden.vs.out"] = _np(m.vs(_t(p), _t(s)))

    acc, gyr = imu_windows(rng, 4, gravity=True), _f32(0.3 * imu_windows(rng, 4, gravity=False))
    g["golden.inertia.in_accel"], g["golden.inertia.in_gyro"] = acc, gyr
    inr = m.inertia
    g["golden.inertia.psd_accel"] = _np(inr.psd_features(_t(acc), inr.accel_mean, inr.accel_std))
    g["golden.inertia.psd_gyro"] = _np(inr.psd_features(_t(gyr), inr.gyro_mean, inr.gyro_std))
    g["golden.inertia.out"] = _np(inr(_t(acc), _t(gyr)))

    z = _f32(rng.normal(size=(8, 512)))
    g["golden.projector.in"] = z
    g["golden.projector.out"] = _np(m.projector(_t(z)))

    for name, heads, rep in (("heads_vs", m.heads_vs, unit_rows(rng, 64, 512)),
                             ("heads_i", m.heads_i, unit_rows(rng, 64, 512)),
                             ("heads_vsi", m.heads_vsi,
                              np.concatenate([unit_rows(rng, 64, 512), unit_rows(rng, 64, 512)], 1))):
        c = commands(rng, 64)
        g[f"golden.{name}.in_rep"], g[f"golden.{name}.in_cmd"] = _f32(rep), c
        g[f"golden.{name}.out_z"] = _np(heads.forward_z(_t(rep), _t(c)))
        g[f"golden.{name}.out"] = _np(heads(_t(rep), _t(c)))

    p = _f32(rng.uniform(0, 1, (6, 3, 64, 64)))
    idx = rng.integers(0, 6, 40)
    s, c = speeds(rng, 40), commands(rng, 40)
    g["golden.query.in_patch"], g["golden.query.in_patch_index"] = p, _f32(idx)
    g["golden.query.in_speed"], g["golden.query.in_cmd"] = s, c
    psi = m.vs(_t(p)[torch.from_numpy(idx)], _t(s))
    g["golden.query.out"] = _np(m.heads_vs(psi, _t(c)))

    p = _f32(rng.uniform(0, 1, (1, 3, 64, 64)))
    s = speeds(rng, 1)
    acc, gyr = imu_windows(rng, 1, gravity=True), _f32(0.3 * imu_windows(rng, 1, gravity=False))
    c = candidates(rng, 100)
    h = history(rng, 1)
    g["golden.shared.in_patch"], g["golden.shared.in_speed"] = p, s
    g["golden.shared.in_accel"], g["golden.shared.in_gyro"] = acc, gyr
    g["golden.shared.in_cmd"], g["golden.shared.in_history"] = c, h
    rep = torch.cat([m.vs(_t(p), _t(s)), m.inertia(_t(acc), _t(gyr))], dim=-1)
    g["golden.shared.rep"] = _np(rep)
    rows = torch.cat([_t(c), _t(h).expand(100, -1)], dim=-1)
    g["golden.shared.out"] = _np(m.heads_vsi(rep.expand(100, -1), rows))

    for kind, width in metadata.REP_KINDS.items():
        stats = {f: tensors[f"novelty_{kind}.{f}"] for f in metadata.NOVELTY_FIELDS}
        x = unit_rows(rng, 8, width) if kind != "vsi" else np.concatenate(
            [unit_rows(rng, 8, 512), unit_rows(rng, 8, 512)], 1)
        x[0] = stats["mean"]  # distance 0 up to rounding
        x[1] = stats["mean"] + 0.01 * stats["components"][0]  # along the main direction
        x[2] = 3.0 * x[2]  # far out
        g[f"golden.novelty_{kind}.in"] = _f32(x)
        g[f"golden.novelty_{kind}.out"] = _f32(metadata.novelty_distance(stats, _f32(x)))
    return g


@torch.no_grad()
def kernel_vectors(seed: int = 11) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    g: dict[str, np.ndarray] = {}

    def case(name: str, **parts) -> None:
        for role, value in parts.items():
            g[f"golden.{name}.{role}"] = _f32(value)

    x = _f32(np.concatenate([np.linspace(-30, 30, 241),
                             [-20.0001, -20, -19.9999, 19.9999, 20, 20.0001, 0, 1e-6, -1e-6,
                              -1e-30, 50, 88, -88, -100, 100], rng.normal(0, 3, 64)]))
    case("mish", **{"in": x, "out": F.mish(_t(x))})
    case("leaky_relu", **{"in": x, "out": F.leaky_relu(_t(x), 0.01)})
    w = _f32([0.23])
    case("prelu", **{"in": x, "weight": w, "out": F.prelu(_t(x), _t(w))})

    xi, wi = _f32(rng.normal(size=(2, 3, 9, 7))), _f32(rng.normal(size=(5, 3, 3, 3)))
    case("conv3x3", **{"in": xi, "weight": wi, "out": F.conv2d(_t(xi), _t(wi), stride=1, padding=1)})
    xi, wi = _f32(rng.normal(size=(2, 4, 8, 8))), _f32(rng.normal(size=(6, 4, 5, 5)))
    case("conv5x5s3p1", **{"in": xi, "weight": wi, "out": F.conv2d(_t(xi), _t(wi), stride=3, padding=1)})
    xi, wi = _f32(rng.normal(size=(2, 3, 6, 6))), _f32(rng.normal(size=(4, 3, 3, 3)))
    sc, sh = _f32(rng.uniform(0.5, 1.5, 4)), _f32(rng.normal(0, 0.2, 4))
    y = F.mish(F.conv2d(_t(xi), _t(wi), padding=1)) * _t(sc)[:, None, None] + _t(sh)[:, None, None]
    case("cbm", **{"in": xi, "weight": wi, "scale": sc, "shift": sh, "out": y})

    xi = _f32(rng.normal(size=(2, 3, 6, 8)))
    case("maxpool", **{"in": xi, "out": F.max_pool2d(_t(xi), 2, 2)})
    case("avgpool", **{"in": xi, "out": F.avg_pool2d(_t(xi), 2, 2)})

    xi, wi, bi = _f32(rng.normal(size=(5, 37))), _f32(rng.normal(size=(19, 37))), _f32(rng.normal(size=19))
    case("linear", **{"in": xi, "weight": wi, "bias": bi, "out": F.linear(_t(xi), _t(wi), _t(bi))})
    xi = _f32(rng.normal(0.3, 2.0, size=(5, 514)))
    wi, bi = _f32(rng.uniform(0.5, 1.5, 514)), _f32(rng.normal(0, 0.1, 514))
    case("layer_norm", **{"in": xi, "weight": wi, "bias": bi,
                          "out": F.layer_norm(_t(xi), (514,), _t(wi), _t(bi), 1e-5)})
    xi = _f32(rng.normal(size=(5, 33)))
    xi[0] = 0
    case("l2_normalize", **{"in": xi, "out": F.normalize(_t(xi), dim=-1)})
    xi = imu_windows(rng, 2, gravity=True)
    case("psd", **{"in": xi, "out": psd_reference(xi)})
    return g


def write_network_files(out_dir: str, seed: int) -> list[str]:
    os.makedirs(out_dir, exist_ok=True)
    meta = metadata.synthetic_metadata(seed, git_commit())
    tensors = file_tensors(random_model(seed), meta)
    source = {"type": "random", "seed": seed}
    prov = provenance(source, meta)
    wpath = os.path.join(out_dir, f"weights_seed{seed}.cahw")
    vpath = os.path.join(out_dir, f"vectors_seed{seed}.cahw")
    container.write(wpath, tensors, prov)
    stored = container.read(wpath).tensors  # the references use exactly what the file holds
    container.write(vpath, network_vectors(stored, seed),
                    provenance({"type": "random", "seed": seed, "weights": os.path.basename(wpath)},
                               kind="cahsor-golden"))
    written = [wpath, vpath]
    for suffix, bad in bad_weight_sets(tensors).items():
        path = os.path.join(out_dir, f"weights_seed{seed}_{suffix}.cahw")
        container.write(path, bad, dict(prov, source=dict(source, defect=suffix)))
        written.append(path)
    for suffix, bad in bad_provenances(prov).items():
        path = os.path.join(out_dir, f"weights_seed{seed}_{suffix}.cahw")
        container.write(path, {"stats.quantile_levels": tensors["stats.quantile_levels"]}, bad)
        written.append(path)
    return written


def bad_weight_sets(tensors: dict[str, np.ndarray]) -> dict[str, dict[str, np.ndarray]]:
    """Container-valid files the model loader must refuse, naming the tensor (FORMAT.md §5)."""
    def changed(name: str, fn) -> dict[str, np.ndarray]:
        t = dict(tensors)
        t[name] = fn(tensors[name].copy())
        return t

    def set_at(index, value):
        def fn(a):
            a[index] = value
            return a
        return fn

    bad_shape = changed("heads_vsi.bumpiness.fc1.weight", lambda a: a[:, :1033])
    missing = {k: v for k, v in tensors.items() if k != "heads_i.roll.fc3.bias"}
    extra = dict(tensors)
    extra["heads_vs.roll.fc4.weight"] = np.ones((1, 1), np.float32)
    # Defects of the metadata tensors' values are patched into copies of the good file by the C++
    # tests (test/models/golden_loader.cpp), which keeps the build tree small.
    return {"bad_shape": bad_shape, "missing_tensor": missing, "extra_tensor": extra,
            "nan": changed("vs.fc2.bias", set_at(17, np.nan))}


def bad_provenances(prov: dict) -> dict[str, dict]:
    """Weight-file provenances the model loader must refuse, naming the key (FORMAT.md §5). The
    loader checks the provenance before any tensor, so these files hold one small tensor."""
    no_commit = dict(prov, training={k: v for k, v in prov["training"].items() if k != "git_commit"})
    no_variant = {k: v for k, v in prov.items() if k != "variant"}
    return {"no_commit": no_commit, "no_variant": no_variant,
            "bad_head_set": dict(prov, head_sets=["vs", "xyz"]),
            "bad_period": dict(prov, command_period_s=-0.02)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m cahsor_nets.golden", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out-dir", help="write weights_seed<S>.cahw and vectors_seed<S>.cahw here")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--kernels", help="write the kernel-level vectors to this file")
    ap.add_argument("--weights", help="an existing weight file (e.g. a shipped one): write its vectors to --out")
    ap.add_argument("--out", help="vectors file for --weights")
    args = ap.parse_args(argv)
    if not args.out_dir and not args.kernels and not args.weights:
        ap.error("give --out-dir, --kernels and/or --weights with --out")
    if bool(args.weights) != bool(args.out):
        ap.error("--weights and --out go together")
    torch.set_num_threads(1)
    if args.out_dir:
        for p in write_network_files(args.out_dir, args.seed):
            print(f"wrote {p}", file=sys.stderr)
    if args.weights:
        w = container.read(args.weights)
        if w.kind != "cahsor-weights":
            ap.error(f"{args.weights}: kind {w.kind!r} is not a weight file")
        container.write(args.out, network_vectors(w.tensors, args.seed),
                        provenance({"type": "file", "seed": args.seed, "weights": os.path.basename(args.weights),
                                    "variant": w.provenance.get("variant")}, kind="cahsor-golden"))
        print(f"wrote {args.out}", file=sys.stderr)
    if args.kernels:
        container.write(args.kernels, kernel_vectors(),
                        provenance({"type": "random", "seed": 11}, kind="cahsor-kernels"))
        print(f"wrote {args.kernels}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
