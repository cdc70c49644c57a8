"""Export CahsorNets to the weight file of models/FORMAT.md (BatchNorm folded), and load it back.

CLI (PYTHONPATH=tools/train, Debian's /usr/bin/python3):
    python3 -m cahsor_nets.export --random-seed 7 --out model.cahw
    python3 -m cahsor_nets.export --checkpoint ckpt.pt --out model.cahw
    python3 -m cahsor_nets.export --list

A training checkpoint is ``torch.save({"state_dict": CahsorNets().state_dict(), "training": {...}})``:
``training`` is free-form JSON-able provenance (datasets, epochs, git commit) copied into the file.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import math
import sys

import numpy as np
import torch
from torch import nn

from . import container
from .nets import BN_EPS, CahsorNets, randomize_

GENERATOR = "cahsor_nets.export 1"


def _bn_prefixes(model: nn.Module) -> dict[str, nn.BatchNorm2d]:
    return {name: m for name, m in model.named_modules() if isinstance(m, nn.BatchNorm2d)}


def folded_tensors(model: CahsorNets) -> dict[str, np.ndarray]:
    """The file's tensors in file order: state_dict order, each BatchNorm replaced by
    <bn>.scale and <bn>.shift at the position of its weight (FORMAT.md §2)."""
    bns = _bn_prefixes(model)
    out: dict[str, np.ndarray] = {}
    for key, value in model.state_dict().items():
        prefix, _, leaf = key.rpartition(".")
        if prefix in bns:
            if leaf != "weight":
                continue
            bn = bns[prefix]
            gamma = bn.weight.detach().double()
            beta = bn.bias.detach().double()
            scale = gamma / torch.sqrt(bn.running_var.detach().double() + bn.eps)
            shift = beta - bn.running_mean.detach().double() * scale
            out[f"{prefix}.scale"] = scale.float().numpy()
            out[f"{prefix}.shift"] = shift.float().numpy()
            continue
        out[key] = value.detach().float().cpu().numpy().copy()
    for name, arr in out.items():
        if not np.isfinite(arr).all():
            raise ValueError(f"tensor {name} has non-finite values; refusing to export")
    return out


def load_folded(tensors: dict[str, np.ndarray], dtype: torch.dtype = torch.float32) -> CahsorNets:
    """A CahsorNets (eval mode, given dtype) that computes exactly what the file describes:
    each BN becomes running_mean 0, running_var 1, weight scale·sqrt(1 + eps), bias shift."""
    model = CahsorNets().to(dtype).eval()
    bns = _bn_prefixes(model)
    expected = set(folded_tensors(model))
    got = set(tensors)
    if expected != got:
        raise ValueError(f"tensor set differs from CahsorNets: missing {sorted(expected - got)}, "
                         f"unexpected {sorted(got - expected)}")
    state = {}
    for key, ref in model.state_dict().items():
        prefix, _, leaf = key.rpartition(".")
        if prefix in bns:
            scale = torch.from_numpy(tensors[f"{prefix}.scale"]).to(torch.float64)
            values = {
                "weight": scale * math.sqrt(1.0 + bns[prefix].eps),
                "bias": torch.from_numpy(tensors[f"{prefix}.shift"]).to(torch.float64),
                "running_mean": torch.zeros_like(scale),
                "running_var": torch.ones_like(scale),
            }
            state[key] = ref.clone() if leaf == "num_batches_tracked" else values[leaf].to(dtype)
            continue
        t = torch.from_numpy(np.asarray(tensors[key]))
        if tuple(t.shape) != tuple(ref.shape):
            raise ValueError(f"tensor {key}: shape {tuple(t.shape)}, CahsorNets needs {tuple(ref.shape)}")
        if not bool(torch.isfinite(t).all()):
            raise ValueError(f"tensor {key} has non-finite values")
        state[key] = t.to(dtype)
    model.load_state_dict(state)
    return model


def provenance(source: dict, training: dict | None = None, kind: str = "cahsor-weights") -> dict:
    return {
        "kind": kind,
        "format_version": container.FORMAT_VERSION,
        "generator": GENERATOR,
        "torch": torch.__version__,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "source": source,
        "training": training or {},
        "bn_eps": BN_EPS,
        "networks": {
            "vs": "VisionSpeedEncoder: patch 3x64x64 [0,1] + speed (vx, vy) m/s -> 512, L2",
            "inertia": "InertiaEncoder: accel, gyro [400][3] at 200 Hz -> PSD -> 512, L2",
            "projector": "Barlow Twins projector 512 -> 1024 (training only)",
            "heads_vs": "KinodynamicHeads on [psi_VS 512 | (v, steering)] -> sliding, roll, bumpiness",
            "heads_i": "KinodynamicHeads on [psi_I 512 | (v, steering)]",
            "heads_vsi": "KinodynamicHeads on [psi_VS | psi_I 1024 | (v, steering)]",
        },
    }


def random_model(seed: int) -> CahsorNets:
    return randomize_(CahsorNets(), seed).eval()


def export(model: CahsorNets, path: str, source: dict, training: dict | None = None) -> None:
    container.write(path, folded_tensors(model.eval()), provenance(source, training))


def load_checkpoint(path: str) -> tuple[CahsorNets, dict]:
    ckpt = torch.load(path, map_location="cpu")
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt:
        raise ValueError(f"{path}: not a cahsor_nets checkpoint (needs a 'state_dict' key)")
    model = CahsorNets()
    model.load_state_dict(ckpt["state_dict"], strict=True)
    return model.eval(), dict(ckpt.get("training", {}))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m cahsor_nets.export", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--random-seed", type=int, help="fixed random weights from this seed")
    src.add_argument("--checkpoint", help="a training checkpoint (see module doc)")
    src.add_argument("--list", action="store_true", help="print every tensor name and shape")
    ap.add_argument("--out", help="weight file to write")
    args = ap.parse_args(argv)
    if args.list:
        for name, arr in folded_tensors(CahsorNets().eval()).items():
            print(f"{name} {list(arr.shape)}")
        return 0
    if not args.out:
        ap.error("--out is required")
    if args.random_seed is not None:
        model, training = random_model(args.random_seed), {}
        source = {"type": "random", "seed": args.random_seed}
    else:
        model, training = load_checkpoint(args.checkpoint)
        with open(args.checkpoint, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        source = {"type": "checkpoint", "path": args.checkpoint, "sha256": digest}
    export(model, args.out, source, training)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
