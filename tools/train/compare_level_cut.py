#!/usr/bin/env python3
"""What cutting the ground patch at the body level costs the VS heads.

With its IMU lost, cahsord cuts a camera frame at the body level (roll = pitch = 0: the ground
taken to be the plane the wheels stand on) so that the filter keeps a ψVS (daemon/include/cahsor/
daemon/representation.hpp). The heads were trained on patches cut through the IMU's attitude.
This compares the two on the same drives: build the dataset of the same logs twice, once as
usual and once with `views.level: true` (tools/dataset/README.md), then

    PYTHONPATH=tools/train /usr/bin/python3 tools/train/compare_level_cut.py \
        --imu DIR --level DIR --logs LOG_DIR --weights models/weights/cahsor_tron.cahw

Both datasets must have the same sample times (the same logs and sampling). On the samples usable
in both (dataset.usable, truth known), view 0 of each is encoded (ψVS at the sample's measured
velocity) and the VS heads judge the command the vehicle was sent. Printed per head, in units of
the training label spread (z): the error against the label with IMU patches and with level
patches, the mean |z_level - z_imu|, and how often the verdict on that command against the
weight file's default threshold differs; also the ψVS novelty of both and how often it crosses
the file's VS novelty threshold; then the same per terrain and by the vehicle's tilt at t. --csv writes the per-sample values.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from cahsor_nets import container, export, metadata  # noqa: E402
from cahsor_nets.nets import LABELS  # noqa: E402
from cahsor_train import dataset as dsmod  # noqa: E402
from cahsor_train import lcmlog, loops  # noqa: E402
from cahsor_train.dist import Dist  # noqa: E402
from cahsor_train.tensors import make_split  # noqa: E402


def load(directory: str, logs: str, want_level: bool) -> dsmod.Dataset:
    m, _ = dsmod.read_manifest(directory)
    level = bool(m["config"].get("views", {}).get("level"))
    if level != want_level:
        sys.exit(f"compare_level_cut: {directory}/manifest.json: views.level is {level}, "
                 f"expected {want_level}")
    ds = dsmod.load(directory, arrays=dsmod.ARRAYS + ("view_frame_seq", "pose"))
    dsmod.attach_truth(ds, logs)
    return ds


def verdicts(z: np.ndarray, heads, thresholds: np.ndarray) -> np.ndarray:
    """Physical predictions above the thresholds, [N, 3] bool."""
    phys = z * heads.label_std.numpy() + heads.label_mean.numpy()
    return phys > thresholds


def summary(name: str, sel: np.ndarray, r: dict) -> list[str]:
    n = int(sel.sum())
    out = [f"{name}: {n} samples"]
    if n == 0:
        return out
    for h, label in enumerate(LABELS):
        e_imu = np.mean((r["z_imu"][sel, h] - r["y"][sel, h]) ** 2)
        e_lvl = np.mean((r["z_level"][sel, h] - r["y"][sel, h]) ** 2)
        d = np.mean(np.abs(r["z_level"][sel, h] - r["z_imu"][sel, h]))
        oi, ol = r["over_imu"][sel, h], r["over_level"][sel, h]
        out.append(f"  {label:<10} MSE_z imu {e_imu:.3f}  level {e_lvl:.3f}  "
                   f"mean |dz| {d:.3f}  verdict differs {100 * np.mean(oi != ol):.1f} % "
                   f"(level stricter {100 * np.mean(ol & ~oi):.1f}, looser "
                   f"{100 * np.mean(oi & ~ol):.1f})")
    nv_i, nv_l = r["novelty_imu"][sel], r["novelty_level"][sel]
    thr = r["novelty_threshold"]
    out.append(f"  novelty    median imu {np.median(nv_i):.1f}  level {np.median(nv_l):.1f}  "
               f"above {thr:.1f}: imu {100 * np.mean(nv_i > thr):.1f} %  "
               f"level {100 * np.mean(nv_l > thr):.1f} %")
    out.append(f"  attitude   |roll| median {np.degrees(np.median(np.abs(r['roll'][sel]))):.1f} deg, "
               f"|pitch| {np.degrees(np.median(np.abs(r['pitch'][sel]))):.1f} deg; "
               f"view 0 from another frame {100 * np.mean(r['other_frame'][sel]):.1f} %")
    return out


def compare(imu: dsmod.Dataset, level: dsmod.Dataset, weights: str) -> tuple[dict, list[int]]:
    if len(imu) != len(level) or not np.array_equal(imu.arrays["time_s"], level.arrays["time_s"]):
        sys.exit(f"compare_level_cut: {imu.directory} and {level.directory} do not have the same "
                 "sample times (build both from the same logs with the same sampling)")
    ok = dsmod.usable(imu) & dsmod.usable(level) & (imu.truth["terrain_id"] >= 0)
    idx = np.nonzero(ok)[0]
    if idx.size == 0:
        sys.exit("compare_level_cut: no sample is usable in both datasets")
    wf = container.read(weights)
    model = export.load_folded(wf.tensors).eval()
    meta = metadata.metadata_from_tensors(wf.tensors, wf.provenance)
    thresholds = np.asarray(meta["labels"]["default_thresholds"], np.float64)
    nov = meta["novelty"]["vs"]
    heads = model.heads_vs
    r = {"index": idx}
    for name, ds in (("imu", imu), ("level", level)):
        sp = make_split(name, ds, idx)
        rep = loops.encode(lambda p, s, a, g: model.vs(p, s), sp, False, 64, Dist(), True,
                           progress=False)
        r["z_" + name] = loops.predict_heads(heads, rep, sp.cmd).numpy()
        r["over_" + name] = verdicts(r["z_" + name], heads, thresholds)
        r["novelty_" + name] = metadata.novelty_distance(nov, rep.numpy())
        if name == "imu":
            with torch.no_grad():
                r["y"] = heads.normalise_labels(sp.labels).numpy()
    r["novelty_threshold"] = float(np.asarray(nov["default_threshold"]).reshape(-1)[0])
    r["terrain"] = imu.truth["terrain_id"][idx]
    r["roll"] = imu.arrays["pose"][idx, 0, 3]  # at t
    r["pitch"] = imu.arrays["pose"][idx, 0, 4]
    r["other_frame"] = imu.arrays["view_frame_seq"][idx, 0] != level.arrays["view_frame_seq"][idx, 0]
    return r, sorted(set(int(t) for t in r["terrain"]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--imu", required=True, help="dataset directory, views through the IMU attitude")
    ap.add_argument("--level", required=True, help="the same logs with views.level: true")
    ap.add_argument("--logs", required=True, help="directory of the logs (their simulator truth)")
    ap.add_argument("--weights", required=True)
    ap.add_argument("--csv", help="per-sample values")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    r, terrains = compare(load(a.imu, a.logs, False), load(a.level, a.logs, True), a.weights)
    for line in summary("all usable samples", np.ones(len(r["index"]), bool), r):
        print(line)
    for t in terrains:
        for line in summary(lcmlog.TERRAINS[t], r["terrain"] == t, r):
            print(line)
    # What the level cut ignores grows with the tilt: the same by the vehicle's tilt at t.
    tilt = np.degrees(np.maximum(np.abs(r["roll"]), np.abs(r["pitch"])))
    for lo, hi in ((0, 2), (2, 5), (5, 10), (10, 90)):
        for line in summary(f"tilt {lo}-{hi} deg", (tilt >= lo) & (tilt < hi), r):
            print(line)
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["sample", "terrain", "roll", "pitch", "other_frame", "novelty_imu",
                        "novelty_level"] + [f"{k}_{lab}" for k in ("y", "z_imu", "z_level")
                                            for lab in LABELS])
            for i in range(len(r["index"])):
                w.writerow([int(r["index"][i]), lcmlog.TERRAINS[int(r["terrain"][i])],
                            f"{r['roll'][i]:.5f}", f"{r['pitch'][i]:.5f}", int(r["other_frame"][i]),
                            f"{r['novelty_imu'][i]:.3f}", f"{r['novelty_level'][i]:.3f}"] +
                           [f"{r[k][i, h]:.4f}" for k in ("y", "z_imu", "z_level")
                            for h in range(3)])
    return 0


if __name__ == "__main__":
    sys.exit(main())
