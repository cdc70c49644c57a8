"""The study: every variant of Table 2 and the baselines, trained on the training worlds, selected
on the validation worlds, evaluated on the held-out worlds; the shipped model (TRON encoders with
the three head sets) exported with its statistics and provenance.

    PYTHONPATH=tools/train /usr/bin/python3 -m cahsor_train.study --data WORK/data \
        --logs WORK/logs --out WORK/study [--profile full|quick] [--variants all]
    torchrun --nproc_per_node=2 -m cahsor_train.study ...   (the same, data-parallel)

WORK/data/{train,val,eval}/ are dataset directories (tools/dataset); the logs they were built
from are in --logs (for the simulator's truth: terrain types, properties). Outputs in --out:
study.npz (labels, truth columns, every variant's predictions on val and eval, embeddings,
novelty scores), study.json (statistics, histories, timings, provenance), tron.pt (the shipped
model's checkpoint) and tron.cahw (its weight file); with e2e-vs, e2e_vs.pt and e2e_vs.cahw (the
end-to-end VS model as a weight file for the planner, Table 1's stand-in for Lee et al.: head set
vs only, its unused slots from --e2e-base).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import sys
import time

import numpy as np
import torch
import yaml

from cahsor_nets import container as ccontainer
from cahsor_nets import export as cexport
from cahsor_nets import metadata as cmeta
from cahsor_nets.nets import CahsorNets

from . import dataset as dsmod
from .dist import Dist
from .loops import Hyper, encode, predict_e2e, predict_heads, train_e2e, train_heads, train_ssl
from .models import HEAD_WEIGHTS
from .tensors import Split, make_split, statistics, z_labels
from .variants import select

HERE = os.path.dirname(os.path.abspath(__file__))
PROFILES = os.path.join(os.path.dirname(HERE), "profiles.yaml")
SHIPPED = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(HERE))), "models", "weights",
                       "cahsor_tron.cahw")
N_TERRAIN = 5


def load_profile(name: str, path: str = PROFILES) -> dict:
    with open(path) as f:
        profiles = yaml.safe_load(f)
    if name not in profiles:
        raise SystemExit(f"{path}: no profile {name!r} (have {sorted(profiles)})")
    return profiles[name]


def hyper(p: dict) -> Hyper:
    return Hyper(**p)


def _seed(base: int, name: str) -> int:
    return base + int(hashlib.sha256(name.encode()).hexdigest()[:6], 16) % 10_000


def load_split(name: str, directory: str, logs: str, cache_dir: str, d: Dist, training: bool,
               shard: bool) -> tuple[Split, dsmod.Dataset]:
    """A dataset directory as a Split: usable samples (dataset.usable) whose persistence source is
    usable too; training and validation splits keep only training terrain types. With `shard`
    (under torchrun), this rank's shards only; which samples are usable is decided on the whole
    dataset first, so that N ranks together train on exactly the samples one process does (a
    persistence source in another rank's shard counts)."""
    m, _ = dsmod.read_manifest(directory)
    if m["config"].get("views", {}).get("level"):
        raise dsmod.DatasetError(f"{directory}/manifest.json: views cut at the body level "
                                 "(views.level: true) are for compare_level_cut.py, not training")
    cache = os.path.join(cache_dir, f"truth_{name}.npz")
    light = dsmod.load(directory, arrays=tuple(a for a in dsmod.ARRAYS if a != "patches"))
    if d.main or not d.enabled:
        dsmod.attach_truth(light, logs, cache)  # rank 0 writes the cache first
    d.barrier()
    if not light.truth:
        dsmod.attach_truth(light, logs, cache)
    ok = dsmod.usable(light)
    ok &= light.truth["terrain_id"] >= 0
    if training:
        ok &= light.truth["training"]
    src = dsmod.persistence_source(light)
    ok &= (src >= 0) & ok[np.maximum(src, 0)]
    if not (shard and d.enabled):
        ds = dsmod.load(directory)
        ds.truth = light.truth
        return make_split(name, ds, np.nonzero(ok)[0], src), ds
    shards = d.shard(len(m["shards"]))
    offs = np.cumsum([0] + [s["samples"] for s in m["shards"]])
    take = np.concatenate([np.arange(offs[i], offs[i + 1]) for i in shards]) if shards else \
        np.zeros(0, np.int64)
    ds = dsmod.load(directory, shards=shards)
    ds.truth = {k: (v[take] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == len(light) else v)
                for k, v in light.truth.items()}
    # The persistence baseline is evaluated on unsharded splits only; a training shard has none.
    return make_split(name, ds, np.nonzero(ok[take])[0], None), ds


def onehot(split: Split) -> torch.Tensor:
    t = torch.from_numpy(split.terrain.astype(np.int64)).clamp(min=0)
    return torch.nn.functional.one_hot(t, N_TERRAIN).float()


def persistence_z(split: Split, stats: dict) -> torch.Tensor:
    src = torch.from_numpy(split.persistence)
    return z_labels(split.labels[src.clamp(min=0)], stats)


def combined(z: torch.Tensor, y: torch.Tensor) -> float:
    per = (z - y).square().mean(0)
    return float((per * torch.tensor(HEAD_WEIGHTS)).sum())


def _git_commit() -> str:
    return cexport.git_commit()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m cahsor_train.study", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="directory with train/ val/ eval/ datasets")
    ap.add_argument("--logs", required=True, help="directory with the logs they were built from")
    ap.add_argument("--out", required=True)
    ap.add_argument("--profile", default="full")
    ap.add_argument("--profiles", default=PROFILES)
    ap.add_argument("--variants", default="all")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: 2 / processes, >= 1)")
    ap.add_argument("--no-progress", action="store_true")
    ap.add_argument("--e2e-base", default=SHIPPED,
                    help="weight file whose inertia encoder, projector and I/VSI heads fill the "
                         "unused slots of e2e_vs.cahw (default: the shipped TRON file)")
    args = ap.parse_args(argv)

    d = Dist()
    torch.set_num_threads(args.threads or max(1, (os.cpu_count() or 2) // d.world))
    prof = load_profile(args.profile, args.profiles)
    variants = select(args.variants)
    names = {v.name for v in variants}
    progress = not args.no_progress
    os.makedirs(args.out, exist_ok=True)
    t_all = time.monotonic()
    say = (lambda *a: print(*a, file=sys.stderr, flush=True)) if d.main else (lambda *a: None)

    # ---- data
    t0 = time.monotonic()
    train, train_ds = load_split("train", os.path.join(args.data, "train"), args.logs, args.out, d,
                                 training=True, shard=True)
    val, val_ds = load_split("val", os.path.join(args.data, "val"), args.logs, args.out, d,
                             training=True, shard=False)
    ev, ev_ds = load_split("eval", os.path.join(args.data, "eval"), args.logs, args.out, d,
                           training=False, shard=False)
    n_train = int(d.all_sum(torch.tensor([len(train)], dtype=torch.float64))[0])
    say(f"study: {n_train} training samples ({d.world} process(es)), {len(val)} validation, "
        f"{len(ev)} held-out; torch threads {torch.get_num_threads()}")
    stats = statistics(train, d.all_sum)
    timings = {"data_s": time.monotonic() - t0}
    hp = {k: hyper(v) for k, v in prof["train"].items()}
    yv, ye = z_labels(val.labels, stats), z_labels(ev.labels, stats)
    preds: dict[str, dict[str, np.ndarray]] = {}
    hist: dict[str, dict] = {}
    best_epoch: dict[str, int] = {}

    def record(name, zv, ze, res=None):
        preds[name] = {"val": zv.numpy(), "eval": ze.numpy()}
        if res is not None:
            hist[name] = res.history
            best_epoch[name] = res.best_epoch
            timings[name + "_s"] = res.seconds
        say(f"study: {name}: val combined {combined(zv, yv):.4f}, held-out combined "
            f"{combined(ze, ye):.4f}")

    # ---- baselines
    if "persistence" in names:
        record("persistence", persistence_z(val, stats), persistence_z(ev, stats))
    if "commands" in names:
        h, r = train_heads(None, None, train.views, train, None, val, stats, hp["heads"], d,
                           _seed(args.seed, "commands"), "commands heads", progress)
        record("commands", predict_heads(h, None, val.cmd), predict_heads(h, None, ev.cmd), r)
    if "oracle" in names:
        h, r = train_heads(N_TERRAIN, onehot(train)[:, None], train.views, train, onehot(val), val,
                           stats, hp["heads"], d, _seed(args.seed, "oracle"), "oracle heads", progress)
        record("oracle", predict_heads(h, onehot(val), val.cmd), predict_heads(h, onehot(ev), ev.cmd), r)

    # ---- end-to-end
    e2e_vs = None
    for v in variants:
        if v.group != "end-to-end":
            continue
        m, r = train_e2e(v.rep, train, val, stats, hp["e2e"], d, _seed(args.seed, v.name), v.name,
                         progress)
        record(v.name, predict_e2e(m, val, 256, d), predict_e2e(m, ev, 256, d), r)
        if v.name == "e2e-vs":
            e2e_vs = m

    extras: dict[str, np.ndarray] = {}
    shipped = None
    # ---- self-supervised + heads on frozen encoders
    for method in ("sterling", "tron"):
        mine = [v for v in variants if v.group == method]
        if not mine:
            continue
        net, r = train_ssl(method, train, val, stats, hp[method], d, _seed(args.seed, method),
                           progress)
        hist[method + "-ssl"] = r.history
        best_epoch[method + "-ssl"] = r.best_epoch
        timings[method + "-ssl_s"] = r.seconds
        t0 = time.monotonic()
        if method == "tron":
            parts = {"VS": lambda p, s, a, g: net.vs(p, s), "I": lambda p, s, a, g: net.inertia(a, g)}
        else:
            parts = {"V": lambda p, s, a, g: torch.nn.functional.normalize(net.vision(p), dim=-1),
                     "I": lambda p, s, a, g: net.inertia(a, g)}
        reps = {}
        for key, fn in parts.items():
            vis = key != "I"
            reps[key] = {
                "train": encode(fn, train, True, 256, d, vis, f"{method} encode {key} train", progress),
                "val": encode(fn, val, False, 256, d, vis, f"{method} encode {key} val", progress),
                "eval": encode(fn, ev, False, 256, d, vis, f"{method} encode {key} eval", progress),
            }
        timings[method + "-encode_s"] = time.monotonic() - t0

        def rep_of(key, split):
            if key in reps:
                return reps[key][split]
            a, b = ("VS", "I") if key == "VSI" else ("V", "I")
            x, y = reps[a][split], reps[b][split]
            if split == "train":  # per view: the inertia part is the same for every view slot
                y = y.expand(-1, x.shape[1], -1)
            return torch.cat([x, y], dim=-1)

        heads = {}
        for v in mine:
            rt = rep_of(v.rep, "train")
            h, r = train_heads(rt.shape[-1], rt, train.views, train, rep_of(v.rep, "val"), val,
                               stats, hp["heads"], d, _seed(args.seed, v.name), f"{v.name} heads",
                               progress)
            heads[v.rep] = h
            record(v.name, predict_heads(h, rep_of(v.rep, "val"), val.cmd),
                   predict_heads(h, rep_of(v.rep, "eval"), ev.cmd), r)
        for key in reps:
            extras[f"{method}_psi_{key.lower()}_eval"] = reps[key]["eval"].numpy()
            extras[f"{method}_psi_{key.lower()}_val"] = reps[key]["val"].numpy()
        if method == "tron":
            shipped = (net, heads, reps, rep_of)

    e2e_file = None
    if e2e_vs is not None:
        e2e_file = e2e_weights(e2e_vs, args.e2e_base, train, val, d, progress)
    ship_rows = None
    if shipped is not None:
        # The statistics of the shipped file are of the whole training set (every rank's shard).
        ship_rows = {"labels": d.gather_rows(train.labels.double().numpy())}
        for key in ("VS", "I", "VSI"):
            ship_rows[key] = d.gather_rows(shipped[3](key, "train")[:, 0].double().numpy())
    timings["total_s"] = time.monotonic() - t_all
    if not d.main:
        d.close()
        return 0
    out = {
        "labels_val": yv.numpy(), "labels_eval": ye.numpy(),
        "terrain_val": val.terrain, "terrain_eval": ev.terrain,
        "training_terrain_eval": ev.training_terrain,
        "friction_val": val.friction, "friction_eval": ev.friction,
        "world_eval": ev.world_seed, "world_val": val.world_seed,
        "speed_eval": ev.speed.numpy(), "cmd_eval": ev.cmd.numpy(),
        "label_mean": stats["label_mean"], "label_std": stats["label_std"],
    }
    for name, p in preds.items():
        out[f"pred_{name}_val"] = p["val"]
        out[f"pred_{name}_eval"] = p["eval"]
    out.update(extras)
    info = {
        "profile": args.profile, "hyper": prof["train"], "processes": d.world,
        "torch_threads": torch.get_num_threads(), "seed": args.seed,
        "samples": {"train": n_train, "val": len(val), "eval": len(ev)},
        "manifest_sha256": {"train": train_ds.manifest_sha256, "val": val_ds.manifest_sha256,
                            "eval": ev_ds.manifest_sha256},
        "stats": {k: np.asarray(v).tolist() for k, v in stats.items()},
        "history": hist, "best_epoch": best_epoch, "timings": timings,
        "git_commit": _git_commit(), "variants": [v.name for v in variants],
    }
    if shipped is not None and {"VS", "I", "VSI"} <= set(shipped[1]):
        info["shipped"] = ship(shipped, ship_rows, val, ev, yv, ye, info, args, out)
    if e2e_file is not None:
        info["e2e_vs"] = ship_e2e_vs(*e2e_file, preds["e2e-vs"], val, ev, yv, ye, info, args)
    np.savez_compressed(os.path.join(args.out, "study.npz"), **out)
    with open(os.path.join(args.out, "study.json"), "w") as f:
        json.dump(info, f, indent=1, sort_keys=True)
    say(f"study: done in {timings['total_s']:.0f} s -> {args.out}")
    d.close()
    return 0


def ship(shipped, rows: dict, val: Split, ev: Split, yv, ye, info, args, out) -> dict:
    """The shipped model: TRON's encoders and the heads trained on ψVS, ψI and [ψVS ‖ ψI], with
    the novelty statistics of each representation (fitted on the training split's view 0,
    quantiles calibrated on the validation split) and the label statistics of the training split."""
    net, heads, reps, rep_of = shipped
    model = CahsorNets()
    model.load_state_dict(net.state_dict())
    for key, target in (("VS", model.heads_vs), ("I", model.heads_i), ("VSI", model.heads_vsi)):
        target.load_state_dict(heads[key].state_dict())
    model.eval()
    novelty, scores = {}, {}
    for key in ("VS", "I", "VSI"):
        tr = rows[key]
        novelty[key.lower()] = cmeta.fit_novelty(tr, calibration=rep_of(key, "val").double().numpy())
        scores[key.lower()] = cmeta.novelty_distance(novelty[key.lower()], rep_of(key, "eval").double().numpy())
        out[f"novelty_{key.lower()}_eval"] = scores[key.lower()]
        out[f"novelty_{key.lower()}_val"] = cmeta.novelty_distance(novelty[key.lower()],
                                                                   rep_of(key, "val").double().numpy())
    metrics = {}
    for key in ("VS", "I", "VSI"):
        metrics.update(mse_metrics(
            key.lower(), lambda part: predict_heads(heads[key], rep_of(key, part),
                                                    (val if part == "val" else ev).cmd),
            val, ev, yv, ye))
    meta = file_metadata("tron", ["vs", "i", "vsi"], {
        "seeds": {"base": args.seed, "tron": _seed(args.seed, "tron"),
                  "heads_vs": _seed(args.seed, "tron-vs"), "heads_i": _seed(args.seed, "tron-i"),
                  "heads_vsi": _seed(args.seed, "tron-vsi")},
        "processes": info["processes"],
        "best_epochs": {k: v for k, v in info["best_epoch"].items() if k.startswith("tron")},
    }, metrics, rows["labels"], novelty, info, val)
    return write_weights(model, meta, args.out, "tron")


def mse_metrics(prefix: str, predict, val: Split, ev: Split, yv, ye) -> dict:
    """Per-head test MSE of the standardised labels, for the weight file's training record:
    `prefix`_val_mse_z on the val split and `prefix`_heldout_location_mse_z on the held-out
    worlds' training terrain types; predict(part) gives the predictions on part "val" or "eval"."""
    out = {}
    for split, y, part, name in ((val, yv, "val", "val"), (ev, ye, "eval", "heldout_location")):
        z = predict(part)
        keep = (torch.from_numpy(split.training_terrain) if part == "eval"
                else torch.ones(len(split), dtype=torch.bool))
        per = (z[keep] - y[keep]).square().mean(0)
        out[f"{prefix}_{name}_mse_z"] = {
            "sliding": float(per[0]), "roll": float(per[1]), "bumpiness": float(per[2]),
            "combined_0.3s_0.4r_0.4b": float((per * torch.tensor(HEAD_WEIGHTS)).sum())}
    return out


def file_metadata(variant: str, head_sets: list, training: dict, metrics: dict, labels, novelty,
                  info: dict, val: Split) -> dict:
    """A weight file's metadata (FORMAT.md 1.5): the run's provenance, `training`'s own keys
    (seeds, ...) and the statistics."""
    return {
        "variant": variant,
        "head_sets": head_sets,
        "command_period_s": cmeta.COMMAND_PERIOD_S,
        "training": {
            "git_commit": info["git_commit"],
            "data_manifest_sha256": info["manifest_sha256"]["train"],
            "data_manifests_sha256": info["manifest_sha256"],
            "metrics": metrics,
            "samples": info["samples"],
            "profile": info["profile"],
            "selection": "lowest loss on the val worlds "
                         f"{sorted(int(w) for w in np.unique(val.world_seed))}; held-out worlds never used",
            **training,
        },
        "quantile_levels": list(cmeta.QUANTILE_LEVELS),
        "labels": cmeta.label_statistics(labels),
        "novelty": novelty,
    }


def write_weights(model, meta: dict, out: str, stem: str) -> dict:
    """`stem`.pt (state dict and metadata) and `stem`.cahw from it, with the checkpoint's SHA-256."""
    ckpt = os.path.join(out, stem + ".pt")
    model.cpu()
    torch.save({"state_dict": model.state_dict(), "metadata": meta}, ckpt)
    with open(ckpt, "rb") as f:
        digest = hashlib.sha256(f.read()).hexdigest()
    path = os.path.join(out, stem + ".cahw")
    cexport.export(model, path, meta, {"type": "checkpoint", "path": stem + ".pt", "sha256": digest})
    return {"weights": path, "checkpoint": ckpt, "metrics": meta["training"]["metrics"]}


def e2e_weights(m, base_path: str, train: Split, val: Split, d: Dist, progress: bool):
    """E2E VS as a CahsorNets for the planner (Table 1's end-to-end row): its vision-speed encoder
    and heads in the vs slots; the inertia encoder, projector and I/VSI heads, which the format
    always holds (FORMAT.md 3.6) and the daemon does not use for this file (head_sets ["vs"]), are
    those of `base_path`, a trained file. The rows the novelty statistics are fitted on (view 0 of
    the training split, every rank's shard) and the validation rows they are calibrated on: this
    file's own encoders."""
    base = ccontainer.read(base_path)
    model = cexport.load_folded(base.tensors)
    model.vs.load_state_dict(m.enc.vs.state_dict())
    model.heads_vs.load_state_dict(m.heads.state_dict())
    model.to(d.device).eval()  # the split's batches go to d.device (encode)
    fns = {"vs": lambda p, s, a, g: model.vs(p, s), "i": lambda p, s, a, g: model.inertia(a, g)}
    reps = {}
    for key, fn in fns.items():
        reps[key] = {"train": encode(fn, train, False, 256, d, key == "vs", f"e2e-vs file {key} train",
                                     progress),
                     "val": encode(fn, val, False, 256, d, key == "vs", f"e2e-vs file {key} val",
                                   progress)}
    for split in ("train", "val"):
        reps.setdefault("vsi", {})[split] = torch.cat([reps["vs"][split], reps["i"][split]], dim=-1)
    rows = {key: d.gather_rows(r["train"].double().numpy()) for key, r in reps.items()}
    rows["labels"] = d.gather_rows(train.labels.double().numpy())
    with open(base_path, "rb") as f:
        base_sha = hashlib.sha256(f.read()).hexdigest()
    return model, reps, rows, os.path.basename(base_path), base_sha


def ship_e2e_vs(model, reps, rows, base_name, base_sha, pred: dict, val: Split, ev: Split, yv, ye,
                info, args) -> dict:
    """Writes e2e_vs.cahw (variant end-to-end-vs, head set vs) with its novelty and label
    statistics and provenance, as ship() does for TRON; `pred` the variant's recorded predictions."""
    novelty = {key: cmeta.fit_novelty(rows[key], calibration=reps[key]["val"].double().numpy())
               for key in ("vs", "i", "vsi")}
    metrics = mse_metrics("vs", lambda part: torch.from_numpy(pred[part]), val, ev, yv, ye)
    meta = file_metadata("end-to-end-vs", ["vs"], {
        "seeds": {"base": args.seed, "e2e-vs": _seed(args.seed, "e2e-vs")},
        "best_epoch": info["best_epoch"].get("e2e-vs"),
        "method": "vision-speed encoder and heads trained together from the head loss, no "
                  "self-supervised stage (Table 1's stand-in for Lee et al., whose code is not public)",
        "unused_slots": {"parts": ["inertia", "projector", "heads_i", "heads_vsi"],
                         "from": base_name, "sha256": base_sha},
    }, metrics, rows["labels"], novelty, info, val)
    return write_weights(model, meta, args.out, "e2e_vs")


if __name__ == "__main__":
    sys.exit(main())
