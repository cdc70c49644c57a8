"""Reading the dataset builder's output (tools/dataset/README.md: manifest.json + shard-NNNNN/
directories of .npy arrays), joining the simulator's truth to it, and the splits the study uses.

A dataset directory holds the samples of one or more logs. What this module adds is never an
input or a label: per sample the terrain type, whether it is a training type, and the ground's
properties under the footprint at t + Δ, from the log's CAHSOR_SIM_TRUTH (lcmlog.py), saved as
`truth.npz` beside the manifest's arrays in the pipeline's own work directory.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field

import numpy as np

from . import lcmlog

FORMAT = "cahsor-dataset"
FORMAT_VERSION = 1
# What a training sample must not have (the builder flags, never drops, them): the labels or
# the inputs of these are not the vehicle driving on its wheels over the ground it sees.
EXCLUDE_FLAGS = ("rollover", "discontinuity", "pose_invalid", "imu_gap", "no_command",
                 "not_can_mode", "held_out")
ARRAYS = ("patches", "view_count", "view_visible", "view_age_s", "accel", "gyro", "velocity",
          "command", "labels", "flags", "time_s", "sample_index")
PER_SAMPLE_DTYPES = {"patches": "|u1", "view_count": "|u1", "view_visible": "<f4",
                     "view_age_s": "<f4", "accel": "<f4", "gyro": "<f4", "velocity": "<f4",
                     "command": "<f4", "labels": "<f4", "flags": "<u4", "time_s": "<f8",
                     "sample_index": "<i8"}


class DatasetError(ValueError):
    """A dataset that is not what the manifest says; the message names the file."""


def sha256_file(path: str, chunk: int = 1 << 22) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            b = f.read(chunk)
            if not b:
                return h.hexdigest()
            h.update(b)


def read_manifest(directory: str) -> tuple[dict, str]:
    """(manifest, its SHA-256). Refuses another format or version, naming the file."""
    path = os.path.join(directory, "manifest.json")
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise DatasetError(f"{path}: cannot read ({e.strerror})") from None
    try:
        m = json.loads(raw)
    except json.JSONDecodeError as e:
        raise DatasetError(f"{path}: not JSON: {e.msg} at byte offset {e.pos}") from None
    if m.get("format") != FORMAT or m.get("format_version") != FORMAT_VERSION:
        raise DatasetError(f"{path}: format {m.get('format')!r} version {m.get('format_version')!r}, "
                           f"this reader knows {FORMAT!r} version {FORMAT_VERSION}")
    for key in ("config", "flag_bits", "logs", "shards"):
        if key not in m:
            raise DatasetError(f"{path}: no key {key!r}")
    return m, hashlib.sha256(raw).hexdigest()


@dataclass
class Dataset:
    """The concatenated arrays of one dataset directory, in manifest order, plus per sample the
    index of its log in `logs`. `truth` is filled by attach_truth()."""
    directory: str
    manifest: dict
    manifest_sha256: str
    arrays: dict[str, np.ndarray]
    log: np.ndarray  # [N] index into manifest["logs"]
    truth: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.log.shape[0])

    @property
    def horizon_s(self) -> float:
        return float(self.manifest["config"]["sampling"]["horizon_s"])

    @property
    def sample_rate_hz(self) -> float:
        return float(self.manifest["config"]["sampling"]["rate_hz"])

    def flag_mask(self, names) -> np.ndarray:
        """Samples with any of the named flags set."""
        bits = self.manifest["flag_bits"]
        mask = 0
        for n in names:
            if n not in bits:
                raise DatasetError(f"{self.directory}/manifest.json: no flag {n!r} in flag_bits")
            mask |= 1 << int(bits[n])
        return (self.arrays["flags"] & np.uint32(mask)) != 0

    def subset(self, idx: np.ndarray) -> "Dataset":
        idx = np.asarray(idx)
        return Dataset(self.directory, self.manifest, self.manifest_sha256,
                       {k: v[idx] for k, v in self.arrays.items()}, self.log[idx],
                       {k: (v[idx] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == len(self)
                            else v) for k, v in self.truth.items()})


def load(directory: str, arrays=ARRAYS, shards: list[int] | None = None,
         verify: bool = False) -> Dataset:
    """Loads the named arrays of every shard (or of the shard indices given: a DDP rank's share).
    Shapes and dtypes are checked against the manifest; `verify` also checks every file's
    SHA-256."""
    m, digest = read_manifest(directory)
    entries = m["shards"]
    chosen = range(len(entries)) if shards is None else shards
    parts: dict[str, list[np.ndarray]] = {a: [] for a in arrays}
    logs = []
    for si in chosen:
        e = entries[si]
        for a in arrays:
            name = a + ".npy"
            meta = e["files"].get(name)
            path = os.path.join(directory, e["dir"], name)
            if meta is None:
                raise DatasetError(f"{directory}/manifest.json: shard {e['dir']} lists no {name}")
            if verify and sha256_file(path) != meta["sha256"]:
                raise DatasetError(f"{path}: SHA-256 differs from the manifest's")
            try:
                arr = np.load(path, mmap_mode="r", allow_pickle=False)
            except (OSError, ValueError) as err:
                raise DatasetError(f"{path}: cannot read as .npy ({err})") from None
            if list(arr.shape) != list(meta["shape"]) or arr.dtype.str != meta["dtype"]:
                raise DatasetError(f"{path}: {arr.dtype.str}{list(arr.shape)}, the manifest says "
                                   f"{meta['dtype']}{meta['shape']}")
            if a in PER_SAMPLE_DTYPES and arr.dtype.str != PER_SAMPLE_DTYPES[a]:
                raise DatasetError(f"{path}: dtype {arr.dtype.str}, expected {PER_SAMPLE_DTYPES[a]}")
            if arr.shape[0] != e["samples"]:
                raise DatasetError(f"{path}: {arr.shape[0]} samples, the manifest says {e['samples']}")
            parts[a].append(np.asarray(arr))
        logs.append(np.full(e["samples"], e["log"], np.int32))
    out = {a: (np.concatenate(p) if p else np.zeros((0,))) for a, p in parts.items()}
    return Dataset(directory, m, digest, out, np.concatenate(logs) if logs else np.zeros(0, np.int32))


def truth_for(ds: Dataset, log_dir: str, cache: str | None = None) -> dict[str, np.ndarray]:
    """Per sample, the simulator's truth at the label time t + Δ (the ground under the footprint
    there): terrain_id, training (a training type), the SURFACE_FIELDS, world_seed, and world_set
    per log. Read from each log's CAHSOR_SIM_TRUTH (log_dir/<manifest logs[i].file>); `cache` is
    an .npz path reused when it is newer than the manifest."""
    man = os.path.join(ds.directory, "manifest.json")
    if cache and os.path.exists(cache) and os.path.getmtime(cache) >= os.path.getmtime(man):
        with np.load(cache, allow_pickle=False) as z:
            got = {k: z[k] for k in z.files}
        if got["terrain_id"].shape[0] == len(ds):
            return got
    n = len(ds)
    res = {"terrain_id": np.full(n, -1, np.int8), "training": np.zeros(n, bool),
           "world_seed": np.full(n, -1, np.int64), "truth_dt_s": np.full(n, np.inf)}
    for f in lcmlog.SURFACE_FIELDS:
        res[f] = np.full(n, np.nan, np.float32)
    world_sets = []
    t = ds.arrays["time_s"] + ds.horizon_s
    for li, entry in enumerate(ds.manifest["logs"]):
        sel = np.nonzero(ds.log == li)[0]
        path = os.path.join(log_dir, entry["file"])
        if not os.path.exists(path):
            raise DatasetError(f"{ds.directory}/manifest.json: log {entry['file']} is not in {log_dir}")
        tr = lcmlog.read_truth(path)
        world_sets.append(str(tr["world_set"]))
        if sel.size == 0:
            continue
        ts = tr["t_s"]
        j = np.clip(np.searchsorted(ts, t[sel]), 1, len(ts) - 1)
        j = np.where(np.abs(ts[j - 1] - t[sel]) <= np.abs(ts[j] - t[sel]), j - 1, j)
        res["truth_dt_s"][sel] = np.abs(ts[j] - t[sel])
        res["terrain_id"][sel] = tr["terrain_id"][j]
        res["training"][sel] = tr["training"][j]
        res["world_seed"][sel] = int(tr["world_seed"])
        for f in lcmlog.SURFACE_FIELDS:
            res[f][sel] = tr[f][j]
    res["log_world_set"] = np.asarray(world_sets)
    if cache:
        os.makedirs(os.path.dirname(os.path.abspath(cache)), exist_ok=True)
        tmp = cache + ".tmp.npz"
        np.savez(tmp, **res)
        os.replace(tmp, cache)
    return res


def attach_truth(ds: Dataset, log_dir: str, cache: str | None = None,
                 max_dt_s: float = 0.01) -> Dataset:
    """Fills ds.truth (truth_for). A sample whose truth is farther than max_dt_s from its label
    time is marked terrain_id -1 (unknown) and left out of every per-terrain figure."""
    tr = truth_for(ds, log_dir, cache)
    far = tr["truth_dt_s"] > max_dt_s
    tr["terrain_id"] = np.where(far, -1, tr["terrain_id"]).astype(np.int8)
    ds.truth = tr
    return ds


def usable(ds: Dataset, min_views: int = 1) -> np.ndarray:
    """Samples fit for training and evaluation: none of EXCLUDE_FLAGS, at least min_views views,
    finite inputs and labels."""
    ok = ~ds.flag_mask(EXCLUDE_FLAGS)
    ok &= ds.arrays["view_count"] >= min_views
    for a in ("labels", "velocity", "command"):
        ok &= np.isfinite(ds.arrays[a]).all(axis=1)
    return ok


def persistence_source(ds: Dataset) -> np.ndarray:
    """For each sample, the index of the sample of the same log whose label time is this sample's
    time t (its label is 'the label at t'), or -1 where there is none within half a sample
    period: the persistence baseline predicts t + Δ with it."""
    t = ds.arrays["time_s"]
    src = np.full(len(ds), -1, np.int64)
    half = 0.5 / ds.sample_rate_hz
    for li in np.unique(ds.log):
        sel = np.nonzero(ds.log == li)[0]
        order = sel[np.argsort(t[sel], kind="stable")]
        tl = t[order] + ds.horizon_s  # label times, sorted
        j = np.clip(np.searchsorted(tl, t[order]), 1, len(tl) - 1) if len(tl) > 1 else np.zeros(len(tl), int)
        if len(tl) > 1:
            j = np.where(np.abs(tl[j - 1] - t[order]) <= np.abs(tl[j] - t[order]), j - 1, j)
        ok = np.abs(tl[j] - t[order]) <= half
        src[order[ok]] = order[j[ok]]
    return src
