"""A split held as torch tensors, the dataset statistics the networks normalise with, and the
batch helpers the training loops share."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from cahsor_nets.nets import command_features

from .dataset import Dataset

STD_FLOOR = {"speed": 1e-3, "accel": 1e-3, "gyro": 1e-4, "cmd": 1e-3, "label": 1e-6}


@dataclass
class Split:
    """Inputs, labels and the truth columns of one split; patches stay uint8 until a batch."""
    name: str
    patches: torch.Tensor   # [N, V, 3, 64, 64] uint8
    views: torch.Tensor     # [N] int64, views present (the first ones)
    speed: torch.Tensor     # [N, 2]
    accel: torch.Tensor     # [N, 400, 3]
    gyro: torch.Tensor      # [N, 400, 3]
    cmd: torch.Tensor       # [N, 8]
    labels: torch.Tensor    # [N, 3] physical: sliding, roll, bumpiness
    terrain: np.ndarray     # [N] int8 truth terrain id at t + Δ (-1 unknown)
    training_terrain: np.ndarray  # [N] bool
    friction: np.ndarray    # [N] float32 truth μ under the footprint
    world_seed: np.ndarray  # [N]
    persistence: np.ndarray  # [N] index of the sample whose label is the label at t (-1 none)

    def __len__(self) -> int:
        return int(self.labels.shape[0])


def make_split(name: str, ds: Dataset, idx: np.ndarray, persistence: np.ndarray | None = None) -> Split:
    a = ds.arrays
    idx = np.asarray(idx, np.int64)
    t = ds.truth
    n = len(idx)
    pers = np.full(n, -1, np.int64)
    if persistence is not None:
        # Re-index the persistence source into this split (it must be in the split too).
        where = np.full(len(ds), -1, np.int64)
        where[idx] = np.arange(n)
        src = persistence[idx]
        pers = np.where(src >= 0, where[np.maximum(src, 0)], -1)
    return Split(
        name=name,
        patches=torch.from_numpy(np.ascontiguousarray(a["patches"][idx])),
        views=torch.from_numpy(a["view_count"][idx].astype(np.int64)),
        speed=torch.from_numpy(a["velocity"][idx].astype(np.float32)),
        accel=torch.from_numpy(a["accel"][idx].astype(np.float32)),
        gyro=torch.from_numpy(a["gyro"][idx].astype(np.float32)),
        cmd=torch.from_numpy(a["command"][idx].astype(np.float32)),
        labels=torch.from_numpy(a["labels"][idx].astype(np.float32)),
        terrain=(t["terrain_id"][idx] if "terrain_id" in t else np.full(n, -1, np.int8)),
        training_terrain=(t["training"][idx] if "training" in t else np.ones(n, bool)),
        friction=(t["friction"][idx] if "friction" in t else np.full(n, np.nan, np.float32)),
        world_seed=(t["world_seed"][idx] if "world_seed" in t else np.full(n, -1, np.int64)),
        persistence=pers,
    )


def _moments(x: torch.Tensor) -> torch.Tensor:
    """[count, Σx, Σx²] per column of x [M, C] in float64."""
    x = x.double()
    return torch.stack([torch.full((x.shape[1],), float(x.shape[0]), dtype=torch.float64),
                        x.sum(0), (x * x).sum(0)])


def statistics(train: Split, all_sum=lambda t: t) -> dict[str, np.ndarray]:
    """Normalisation statistics of the training split (over every rank's shard: all_sum adds the
    moments of the ranks): speed (2), accel and gyro per axis over every sample of every window
    (3 each), the 10 command features, the 3 labels. std has a floor (STD_FLOOR)."""
    cols = {
        "speed": train.speed,
        "accel": train.accel.reshape(-1, 3),
        "gyro": train.gyro.reshape(-1, 3),
        "cmd": command_features(train.cmd),
        "label": train.labels,
    }
    out = {}
    for k, x in cols.items():
        m = all_sum(_moments(x))
        n = m[0].clamp(min=2)
        mean = m[1] / n
        var = (m[2] - n * mean * mean) / (n - 1)
        std = var.clamp(min=0).sqrt().clamp(min=STD_FLOOR[k])
        out[f"{k}_mean"] = mean.numpy()
        out[f"{k}_std"] = std.numpy()
    return out


def patch_batch(split: Split, idx: torch.Tensor, view: torch.Tensor) -> torch.Tensor:
    """Float patches [B, 3, 64, 64] in [0, 1] of samples idx, view view[b] each, channels-last."""
    x = split.patches[idx, view].float().div_(255.0)
    return x.contiguous(memory_format=torch.channels_last)


def random_views(views: torch.Tensor, g: torch.Generator, distinct: int = 1) -> list[torch.Tensor]:
    """`distinct` different view indices per sample among its available views (views ≥ distinct)."""
    v = views.clamp(min=1).double()
    first = (torch.rand(views.shape[0], generator=g, dtype=torch.float64) * v).long()
    out = [first]
    if distinct >= 2:
        # A different one: shift by 1..v-1.
        shift = 1 + (torch.rand(views.shape[0], generator=g, dtype=torch.float64)
                     * (v - 1).clamp(min=1)).long()
        out.append((first + shift) % views.clamp(min=1))
    return out


def epoch_batches(n: int, batch: int, g: torch.Generator, steps: int) -> list[torch.Tensor]:
    """`steps` batches of a fresh permutation of range(n) (drop last)."""
    perm = torch.randperm(n, generator=g)
    return [perm[i * batch:(i + 1) * batch] for i in range(steps)]


def z_labels(labels: torch.Tensor, stats: dict) -> torch.Tensor:
    return (labels - torch.as_tensor(stats["label_mean"], dtype=torch.float32)) / \
        torch.as_tensor(stats["label_std"], dtype=torch.float32)
