"""Export CahsorNets and its metadata to the weight file of models/FORMAT.md (BatchNorm folded),
and load it back.

CLI (PYTHONPATH=tools/train, Debian's /usr/bin/python3):
    python3 -m cahsor_nets.export --random-seed 7 --out model.cahw
    python3 -m cahsor_nets.export --checkpoint ckpt.pt --out model.cahw
    python3 -m cahsor_nets.export --list

A training checkpoint is ``torch.save({"state_dict": CahsorNets().state_dict(), "metadata": meta})``
with ``meta`` the metadata dict of cahsor_nets.metadata (variant, head sets, command period,
training provenance, label and novelty statistics; arrays as numpy arrays, tensors or lists).
``--random-seed`` writes fixed random weights with synthetic statistics, variant "random", for
tests; a checkpoint may not claim that variant.
"""

from __future__ import annotations

import argparse
import datetime
import hashlib
import math
import os
import subprocess
import sys

import numpy as np
import torch
from torch import nn

from . import container, metadata
from .nets import BN_EPS, CMD_HISTORY, LN_EPS, CahsorNets, randomize_

GENERATOR = "cahsor_nets.export 2"
# Tensor name prefixes of the metadata (FORMAT.md §3.8-§3.9); everything else is a network tensor.
METADATA_PREFIXES = ("stats.", "labels.", "novelty_")
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))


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
    tensors = network_tensors(tensors)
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


def network_tensors(tensors: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The network tensors of a file's tensors (the metadata tensors left out)."""
    return {k: v for k, v in tensors.items() if not k.startswith(METADATA_PREFIXES)}


def git_commit(repo: str = REPO) -> str:
    """HEAD of the repository this exporter runs from, with "-dirty" for local changes; "unknown"
    outside a git checkout."""
    try:
        head = subprocess.run(["git", "-C", repo, "rev-parse", "HEAD"], check=True,
                              capture_output=True, text=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", repo, "status", "--porcelain", "--untracked-files=no"],
                               check=True, capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return head + ("-dirty" if dirty else "")


def provenance(source: dict, meta: dict | None = None, kind: str = "cahsor-weights") -> dict:
    """The provenance JSON object (FORMAT.md §1.5). Weight files carry the metadata's variant,
    head sets, command period and training record; golden and kernel files do not."""
    p = {
        "kind": kind,
        "format_version": container.FORMAT_VERSION,
        "generator": GENERATOR,
        "torch": torch.__version__,
        "created_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "source": source,
    }
    if kind == "cahsor-weights":
        if meta is None:
            raise ValueError("a weight file needs its metadata (variant, head sets, training, statistics)")
        metadata.validate_json_fields(meta)
        p.update({key: meta[key] for key in ("variant", "head_sets", "command_period_s", "training")})
        p["generator_commit"] = git_commit()
        p["bn_eps"] = BN_EPS
        p["ln_eps"] = LN_EPS
        p["command_features"] = (f"v, steer of the candidate, then of the last {CMD_HISTORY} commands "
                                 "sent (newest first, command_period_s apart), then v - v_1, steer - steer_1")
        p["networks"] = {
            "vs": "VisionSpeedEncoder: patch 3x64x64 [0,1] + speed (vx, vy) m/s -> 512, L2",
            "inertia": "InertiaEncoder: accel, gyro [400][3] at 200 Hz -> PSD -> 512, L2",
            "projector": "Barlow Twins projector 512 -> 1024 (training only)",
            "heads_vs": "KinodynamicHeads on [LN(psi_VS 512) | standardised command features 10]",
            "heads_i": "KinodynamicHeads on [LN(psi_I 512) | command features]",
            "heads_vsi": "KinodynamicHeads on [LN(psi_VS | psi_I 1024) | command features]",
        }
    return p


def random_model(seed: int) -> CahsorNets:
    return randomize_(CahsorNets(), seed).eval()


def file_tensors(model: CahsorNets, meta: dict) -> dict[str, np.ndarray]:
    """Every tensor of a weight file in file order: the networks, then the metadata."""
    out = folded_tensors(model.eval())
    out.update(metadata.metadata_tensors(meta))
    return out


def export(model: CahsorNets, path: str, meta: dict, source: dict) -> None:
    """Write a complete weight file: networks, metadata tensors, provenance."""
    container.write(path, file_tensors(model, meta), provenance(source, meta))


def export_random(seed: int, path: str) -> None:
    """Fixed random weights with synthetic statistics, variant "random" (tests, benchmarks)."""
    export(random_model(seed), path, metadata.synthetic_metadata(seed, git_commit()),
           {"type": "random", "seed": seed})


def _plain(value):
    """Tensors and numpy arrays in a checkpoint's metadata as numpy arrays."""
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().double().numpy()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def load_checkpoint(path: str) -> tuple[CahsorNets, dict]:
    ckpt = torch.load(path, map_location="cpu")
    if not isinstance(ckpt, dict) or "state_dict" not in ckpt or "metadata" not in ckpt:
        raise ValueError(f"{path}: not a cahsor_nets checkpoint (needs 'state_dict' and 'metadata' keys)")
    model = CahsorNets()
    model.load_state_dict(ckpt["state_dict"], strict=True)
    meta = _plain(dict(ckpt["metadata"]))
    if meta.get("variant") == metadata.RANDOM_VARIANT:
        raise ValueError(f"{path}: variant '{metadata.RANDOM_VARIANT}' is reserved for --random-seed exports")
    return model.eval(), meta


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
        for name, arr in file_tensors(CahsorNets().eval(), metadata.synthetic_metadata(0)).items():
            shape = list(arr.shape)
            if name.startswith("novelty_") and name.endswith((".components", ".variances")):
                shape[0] = "k"  # the number of novelty components is the file's choice
            if name.endswith("quantiles") or name.endswith("quantile_levels"):
                shape[-1] = "Q"  # so is the number of quantile levels
            print(f"{name} {shape}".replace("'", ""))
        return 0
    if not args.out:
        ap.error("--out is required")
    if args.random_seed is not None:
        export_random(args.random_seed, args.out)
    else:
        model, meta = load_checkpoint(args.checkpoint)
        with open(args.checkpoint, "rb") as f:
            digest = hashlib.sha256(f.read()).hexdigest()
        source = {"type": "checkpoint", "path": os.path.basename(args.checkpoint), "sha256": digest}
        export(model, args.out, meta, source)
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
