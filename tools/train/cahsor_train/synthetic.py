"""A small synthetic dataset in the builder's format (tools/dataset/README.md, format version 1)
and the logs it claims to come from (only their CAHSOR_SIM_TRUTH), for the tests of the training
code. The signal is learnable on purpose: the terrain type sets the patch colour and texture,
the IMU's vibration and how the labels respond to the command, so a test can tell a model that
learnt from one that did not.

    python3 -m cahsor_train.synthetic --out DIR   # DIR/{train,val,eval}/ and DIR/logs/
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os

import numpy as np

from . import lcmlog

FLAG_BITS = {"rollover": 0, "airborne": 1, "held_out": 2, "few_views": 3, "no_command": 4,
             "not_can_mode": 5, "pose_invalid": 6, "imu_gap": 7, "discontinuity": 8}
COLOURS = np.array([[90, 90, 100], [60, 140, 50], [130, 120, 110], [150, 140, 120], [80, 60, 40]],
                   np.float64)
VIBRATION = np.array([0.3, 0.9, 3.0, 1.8, 1.2])  # accel z amplitude per terrain, m/s²
GRIP = np.array([1.0, 0.45, 0.75, 0.55, 0.3])
RATE_HZ = 5.0
HORIZON_S = 0.4
WINDOW = 400


def _npy_bytes(arr: np.ndarray) -> bytes:
    import io
    b = io.BytesIO()
    np.save(b, np.ascontiguousarray(arr), allow_pickle=False)
    return b.getvalue()


def _samples(rng: np.random.Generator, n: int, terrains: list[int], views: int, t0: float):
    """n samples at RATE_HZ from t0 over segments of the given terrain types."""
    seg = np.repeat(rng.choice(terrains, size=(n + 9) // 10), 10)[:n]
    t = t0 + np.arange(n) / RATE_HZ
    v = np.clip(np.cumsum(rng.normal(0, 0.4, n)) % 4.8, 0.3, 4.8)
    steer = np.clip(0.35 * np.sin(t * rng.uniform(0.3, 0.9)) + rng.normal(0, 0.05, n), -0.4, 0.4)
    cmd = np.zeros((n, 8), np.float32)
    for j in range(4):
        cmd[:, 2 * j] = np.roll(v, j) + rng.normal(0, 0.02, n) * (j > 0)
        cmd[:, 2 * j + 1] = np.roll(steer, j) + rng.normal(0, 0.01, n) * (j > 0)
    vel = np.stack([v + rng.normal(0, 0.05, n), rng.normal(0, 0.05, n)], 1).astype(np.float32)
    tt = np.arange(WINDOW) / 200.0
    accel = rng.normal(0, 0.2, (n, WINDOW, 3))
    accel[:, :, 2] += 9.81 + VIBRATION[seg][:, None] * (v[:, None] / 3) * np.sin(
        2 * np.pi * (4 + 3 * seg[:, None]) * tt[None])
    gyro = rng.normal(0, 0.02, (n, WINDOW, 3))
    gyro[:, :, 0] += 0.1 * VIBRATION[seg][:, None] * np.sin(2 * np.pi * 6 * tt[None])
    sliding = v * steer * (1.2 - GRIP[seg]) + rng.normal(0, 0.02, n)
    roll = np.abs(v * steer) * 4 * GRIP[seg] + np.abs(rng.normal(0, 0.1, n))
    bump = VIBRATION[seg] * v * 5 + np.abs(rng.normal(0, 1.0, n))
    labels = np.stack([sliding, roll, bump], 1).astype(np.float32)
    # Patches: the terrain's colour, a speckle whose scale is the terrain's, a per-view shift.
    base = COLOURS[seg]
    yy, xx = np.mgrid[0:64, 0:64]
    patches = np.zeros((n, views, 3, 64, 64), np.uint8)
    for i in range(n):
        for k in range(views):
            f = 0.25 + 0.2 * seg[i]
            tex = 25 * np.sin(f * (xx + 3 * k) + 0.7 * seg[i] * yy) + rng.normal(0, 8, (64, 64))
            patches[i, k] = np.clip(base[i][:, None, None] + tex[None], 0, 255).astype(np.uint8)
    view_count = np.full(n, views, np.uint8)
    view_count[rng.random(n) < 0.1] = 1
    flags = np.zeros(n, np.uint32)
    flags[view_count < 2] |= 1 << FLAG_BITS["few_views"]
    flags[rng.random(n) < 0.02] |= 1 << FLAG_BITS["rollover"]
    return {
        "patches": patches, "view_count": view_count,
        "view_visible": np.ones((n, views), np.float32),
        "view_age_s": np.tile(np.arange(views, dtype=np.float32) * 0.5, (n, 1)),
        "view_frame_seq": np.tile(np.arange(views, dtype=np.int64), (n, 1)),
        "accel": accel.astype(np.float32), "gyro": gyro.astype(np.float32),
        "velocity": vel, "command": cmd, "labels": labels, "flags": flags,
        "time_s": t.astype(np.float64), "sample_index": np.arange(n, dtype=np.int64),
        "pose": np.zeros((n, 2, 5), np.float64),
    }, seg


def write_dataset(directory: str, logs: list[tuple[str, dict]], shard_samples: int = 64) -> str:
    """logs: (file name, arrays) per log. Returns the manifest's SHA-256."""
    os.makedirs(directory)
    shards, entries = [], []
    for li, (fname, arr) in enumerate(logs):
        n = arr["labels"].shape[0]
        for first in range(0, n, shard_samples):
            name = f"shard-{len(shards):05d}"
            os.makedirs(os.path.join(directory, name))
            files = {}
            for key, a in arr.items():
                part = a[first:first + shard_samples]
                b = _npy_bytes(part)
                with open(os.path.join(directory, name, key + ".npy"), "wb") as f:
                    f.write(b)
                files[key + ".npy"] = {"dtype": part.dtype.str, "shape": list(part.shape),
                                       "bytes": len(b), "sha256": hashlib.sha256(b).hexdigest()}
            shards.append({"dir": name, "log": li, "samples": int(min(shard_samples, n - first)),
                           "first_sample": first, "files": files})
        entries.append({"file": fname, "samples": n, "damaged": False, "errors": [], "warnings": []})
    manifest = {"format": "cahsor-dataset", "format_version": 1, "generator": "cahsor_train.synthetic",
                "config": {"sampling": {"rate_hz": RATE_HZ, "horizon_s": HORIZON_S, "imu_window": WINDOW,
                                        "command_period_s": 0.02},
                           "views": {"max": 3, "min": 2}},
                "flag_bits": FLAG_BITS, "samples": sum(s["samples"] for s in shards),
                "logs": entries, "shards": shards}
    text = json.dumps(manifest, indent=1) + "\n"
    with open(os.path.join(directory, "manifest.json"), "w") as f:
        f.write(text)
    return hashlib.sha256(text.encode()).hexdigest()


def write_truth_log(path: str, times: np.ndarray, terrain: np.ndarray, world_set: str, seed: int,
                    rng: np.random.Generator) -> None:
    """CAHSOR_SIM_TRUTH at 50 Hz over the samples' span (label times included) and a few events
    on another channel, as a recording has."""
    ts = np.arange(times[0] - 0.5, times[-1] + HORIZON_S + 0.5, 0.02)
    # The terrain at truth time τ is that of the sample whose label time is nearest.
    lab_t = times + HORIZON_S
    events = []
    for k, tau in enumerate(ts):
        j = int(np.clip(np.searchsorted(lab_t, tau), 0, len(lab_t) - 1))
        tid = int(terrain[j])
        mu = float(GRIP[tid] + rng.normal(0, 0.02))
        centre = (mu,) + (0.01,) * (len(lcmlog.SURFACE_FIELDS) - 1)
        events.append((int(tau * 1e6), lcmlog.TRUTH_CHANNEL,
                       lcmlog.encode_truth(int(round(tau * 1e9)), tid, tid < 3, world_set, seed, centre)))
        if k % 25 == 0:
            events.append((int(tau * 1e6), "CAHSOR_OTHER", b"\x00" * 16))
    lcmlog.write_log(path, events)


def make(out: str, seed: int = 0, n_train: int = 160, n_val: int = 64, n_eval: int = 96,
         views: int = 3) -> dict:
    """out/{train,val,eval}/ datasets and out/logs/. Training and validation logs keep to the
    training types (0-2), the evaluation logs add the held-out types (3, 4)."""
    rng = np.random.default_rng(seed)
    logs_dir = os.path.join(out, "logs")
    os.makedirs(logs_dir, exist_ok=True)
    spec = {"train": [("train", 1, n_train // 2, [0, 1, 2]), ("train", 2, n_train - n_train // 2, [0, 1, 2])],
            "val": [("val", 101, n_val, [0, 1, 2])],
            "eval": [("heldout_location", 901, n_eval // 2, [0, 1, 2]),
                     ("heldout_location", 902, n_eval - n_eval // 2, [0, 1, 2, 3, 4])]}
    hashes = {}
    for split, items in spec.items():
        logs = []
        for k, (wset, wseed, n, types) in enumerate(items):
            arr, seg = _samples(rng, n, types, views, t0=100.0 + 1000 * k)
            fname = f"{split}_{wset}_{wseed}.lcmlog"
            write_truth_log(os.path.join(logs_dir, fname), arr["time_s"], seg, wset, wseed, rng)
            logs.append((fname, arr))
        hashes[split] = write_dataset(os.path.join(out, split), logs)
    return hashes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    print(json.dumps(make(args.out, args.seed), indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
