#!/usr/bin/python3
"""Checks that hunter-sim's world is worth learning from, and prints the figures.

  tools/sim/check_world.py [--sim B/tools/sim/hunter-sim] [--out build/check_world]
                           [--collect-s 300] [--train-seeds 1,2,3,4] [--quick]

  (a) within each terrain type every property varies continuously over its documented range
      (terrain.yaml): percentiles on the training worlds, the largest step between neighbouring
      points 0.5 m apart, in units of the range;
  (b) the camera appearance follows the property within a type: image statistics of views
      (hunter-sim world) against the friction / stone height of the ground they show: Pearson r
      per statistic, and the cross-validated R^2 of a linear model on all of them, next to a
      per-type lookup (R^2 = 0 within a type by construction);
  (c) driving straight at the same speed on pavement and on grass gives different IMU spectra:
      Welch PSD of acc z and gyro x/y (200 Hz) per band, per terrain;
  (d) the labels follow friction within grass at a fixed command: a full-lock turn at 3 m/s at
      many points of a grass strip, mean sliding against mean friction;
  (e) the world sets are disjoint and the training collection refuses a held-out seed;
  (f) a data-collection run: minutes of driving per wall-clock minute, and per terrain the range
      of the labels (sliding, roll, bumpiness), the speeds and turns driven, the share of each
      property's range visited, and how the labels follow the property.
Writes plots and CSVs into --out. Uses /usr/bin/python3 (Debian's numpy, scipy, matplotlib, yaml).
"""
import argparse
import csv
import glob
import json
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402
from scipy import signal, stats  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONFIG = os.path.join(ROOT, "config", "sim")
TRAINING_TYPES = ["pavement", "grass", "rocks"]
HELDOUT_TYPES = ["gravel", "mud"]
PROPS = ["friction", "rolling_resistance", "roughness_rms", "roughness_wavelength",
         "contact_timeconst", "contact_dampratio", "stone_height", "stone_spacing"]
BANDS = [(0.5, 5), (5, 15), (15, 40), (40, 100)]


def find_sim(explicit):
    if explicit:
        return explicit
    cands = sorted(glob.glob(os.path.join(ROOT, "build", "*", "tools", "sim", "hunter-sim")),
                   key=os.path.getmtime, reverse=True)
    if not cands:
        sys.exit("check_world.py: no hunter-sim under build/*/tools/sim (pass --sim)")
    return cands[0]


def sh(cmd, check=True):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if check and r.returncode != 0:
        sys.exit("check_world.py: %s failed:\n%s" % (" ".join(cmd), r.stderr))
    return r


def load_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    out = {}
    for k in rows[0]:
        try:
            out[k] = np.array([float(r[k]) for r in rows])
        except ValueError:
            out[k] = np.array([r[k] for r in rows])
    return out


def read_ppm(path):
    with open(path, "rb") as f:
        data = f.read()
    parts = data.split(b"\n", 3)
    w, h = (int(v) for v in parts[1].split())
    return np.frombuffer(parts[3], dtype=np.uint8).reshape(h, w, 3).astype(np.float64) / 255.0


def image_features(img, crop_row):
    """Statistics of the near ground (rows >= crop_row) an encoder could pick up."""
    g = img[crop_row:]
    r, gr, b = g[..., 0], g[..., 1], g[..., 2]
    lum = (r + gr + b) / 3
    # Texture: mean absolute difference to the 5x5 box-filtered image (fine contrast).
    k = np.ones((5, 5)) / 25.0
    blur = signal.convolve2d(lum, k, mode="same", boundary="symm")
    tex = np.abs(lum - blur)
    return {
        "brightness": lum.mean(), "brightness_sd": lum.std(), "green_minus_red": (gr - r).mean(),
        "red_minus_blue": (r - b).mean(), "texture": tex.mean(),
        "dark_share": (lum < 0.25).mean(),
        # Stone-like pixels: unsaturated and not dark.
        "grey_share": (((g.max(-1) - g.min(-1)) < 0.15 * g.max(-1)) & (lum > 0.35)).mean(),
    }


def cv_r2(X, y, folds=5, ridge=1e-2):
    """5-fold cross-validated R^2 of a linear model with an intercept on standardised features
    (ridge-regularised: a few dozen views, several correlated statistics)."""
    n = len(y)
    idx = np.arange(n)
    pred = np.zeros(n)
    X = np.asarray(X, dtype=float).reshape(n, -1)
    for f in range(folds):
        test = idx % folds == f
        mu, sd = X[~test].mean(0), X[~test].std(0)
        sd = np.where(sd < 1e-6, np.inf, sd)  # a statistic constant in the training folds: unused
        # Test statistics clipped to the training folds' range: no extrapolation from a statistic
        # that is almost constant there.
        lo, hi = X[~test].min(0), X[~test].max(0)
        A, B = (X[~test] - mu) / sd, (np.clip(X[test], lo, hi) - mu) / sd
        ym = y[~test].mean()
        coef = np.linalg.solve(A.T @ A + ridge * len(A) * np.eye(A.shape[1]), A.T @ (y[~test] - ym))
        pred[test] = ym + B @ coef
    return 1.0 - ((y - pred) ** 2).sum() / ((y - y.mean()) ** 2).sum()


def partial_r(y, x, controls):
    """Pearson r of y and x after removing what a linear model of the controls explains."""
    C = np.c_[np.ones(len(y)), controls]
    ry = y - C @ np.linalg.lstsq(C, y, rcond=None)[0]
    rx = x - C @ np.linalg.lstsq(C, x, rcond=None)[0]
    return stats.pearsonr(rx, ry)[0]


def terrain_ranges():
    with open(os.path.join(CONFIG, "terrain.yaml")) as f:
        t = yaml.safe_load(f)["terrain"]
    out = {}
    for typ, kv in t.items():
        out[typ] = {}
        for p in PROPS:
            v = kv.get(p, 0.0)
            out[typ][p] = (float(v[0]), float(v[1])) if isinstance(v, list) else (float(v), float(v))
    return out


# ------------------------------------------------------------------------- (a) fields
def check_fields(worlds, out, report):
    ranges = terrain_ranges()
    print("\n(a) ground truth per type on the training worlds (%s): percentiles, documented range,"
          " share of the range between p5 and p95, largest step between points 0.5 m apart in the"
          " same cell (share of the range)" % ", ".join(w for w in worlds if w.startswith("train")))
    fields = {w: load_csv(os.path.join(out, "worlds", w, "field.csv")) for w in worlds}
    rows = []
    for group, types in (("train", TRAINING_TYPES + HELDOUT_TYPES), ("heldout_location", None)):
        sel = [w for w in worlds if w.startswith(group)]
        if not sel:
            continue
        for typ in (types or TRAINING_TYPES + HELDOUT_TYPES):
            for p in PROPS:
                lo, hi = ranges[typ][p]
                if hi <= lo:
                    continue
                vals, steps = [], []
                for w in sel:
                    d = fields[w]
                    m = d["terrain"] == typ
                    vals.append(d[p][m])
                    steps.append(max_step(d, p, typ))
                v = np.concatenate(vals)
                if len(v) == 0:
                    continue
                pc = np.percentile(v, [0, 5, 50, 95, 100])
                inside = bool(v.min() >= lo - 1e-6 and v.max() <= hi + 1e-6)
                cover = (pc[3] - pc[1]) / (hi - lo)
                step = max(steps) / (hi - lo)
                rows.append([group, typ, p, *pc, lo, hi, cover, step, inside])
    print("%-16s %-8s %-20s %8s %8s %8s %8s %8s  %8s %8s  %5s %5s %s" % (
        "worlds", "type", "property", "min", "p5", "p50", "p95", "max", "lo", "hi", "p5-95",
        "step", "in range"))
    for r in rows:
        print("%-16s %-8s %-20s %8.4g %8.4g %8.4g %8.4g %8.4g  %8.4g %8.4g  %5.2f %5.3f %s" % tuple(r))
    with open(os.path.join(out, "fields.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["worlds", "type", "property", "min", "p5", "p50", "p95", "max", "lo", "hi",
                    "coverage_p5_p95", "max_step_0.5m", "inside_range"])
        w.writerows(rows)
    report["fields"] = rows
    # Plots: friction histogram per type, and one world's friction map.
    fig, axs = plt.subplots(1, 2, figsize=(13, 4.5))
    d = fields[[w for w in worlds if w.startswith("train")][0]]
    for typ in TRAINING_TYPES + HELDOUT_TYPES:
        m = d["terrain"] == typ
        axs[0].hist(d["friction"][m], bins=40, alpha=0.6, label=typ)
    axs[0].set_xlabel("friction μ")
    axs[0].set_title("μ within each type (one training world)")
    axs[0].legend()
    xs, ys = np.unique(d["x"]), np.unique(d["y"])
    grid = d["friction"].reshape(len(ys), len(xs))
    im = axs[1].imshow(grid, origin="lower", extent=[xs[0], xs[-1], ys[0], ys[-1]], cmap="viridis")
    fig.colorbar(im, ax=axs[1], label="μ")
    axs[1].set_title("μ map (cells: type; inside: continuous)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fields.png"), dpi=110)
    plt.close(fig)


def max_step(d, p, typ):
    xs, ys = np.unique(d["x"]), np.unique(d["y"])
    g = d[p].reshape(len(ys), len(xs))
    t = d["terrain"].reshape(len(ys), len(xs))
    steps = [0.0]
    for a, b, ta, tb in ((g[:, 1:], g[:, :-1], t[:, 1:], t[:, :-1]),
                         (g[1:], g[:-1], t[1:], t[:-1])):
        same = (ta == typ) & (tb == typ)
        if same.any():
            steps.append(np.abs(a - b)[same].max())
    return max(steps)


# ------------------------------------------------------------------------- (b) appearance
def check_appearance(worlds, out, report):
    print("\n(b) camera appearance vs the ground it shows, within a type (views at random poses;"
          " only views whose near ground is >= 95 % of their own type)")
    feats_all = {}
    for w in worlds:
        v = load_csv(os.path.join(out, "worlds", w, "views.csv"))
        for i in range(len(v["view"])):
            if v["same_type"][i] < 0.95:
                continue
            img = read_ppm(os.path.join(out, "worlds", w, "views", "%04d.ppm" % int(v["view"][i])))
            f = image_features(img, int(v["crop_row"][i]))
            group = w.split("_")[0] if not w.startswith("heldout") else "heldout_location"
            feats_all.setdefault(group, []).append(
                dict(f, terrain=v["terrain"][i], friction=v["friction_mean"][i],
                     stone_height=v["stone_height_mean"][i], stone_spacing=v["stone_spacing_mean"][i],
                     wetness=v["wetness_mean"][i], density=v["density_mean"][i]))
    names = ["brightness", "brightness_sd", "green_minus_red", "red_minus_blue", "texture",
             "dark_share", "grey_share"]
    res = []
    for group, rows in feats_all.items():
        for typ in TRAINING_TYPES + HELDOUT_TYPES:
            sel = [r for r in rows if r["terrain"] == typ]
            if len(sel) < 15:
                continue
            X = np.array([[r[n] for n in names] for r in sel])
            for target in ["friction"] + (["stone_height", "stone_spacing"] if typ in ("rocks", "gravel") else []):
                y = np.array([r[target] for r in sel])
                if y.std() < 1e-9:
                    continue
                rs = {n: stats.pearsonr(X[:, k], y)[0] for k, n in enumerate(names)}
                best = max(rs, key=lambda n: abs(rs[n]))
                r2 = cv_r2(X, y)
                res.append([group, typ, target, len(sel), best, rs[best], r2, rs["brightness"]])
    print("%-16s %-8s %-14s %5s  %-16s %7s  %8s  %s" % ("worlds", "type", "property", "views",
                                                       "best statistic", "r", "CV R^2", "r(brightness)"))
    for r in res:
        print("%-16s %-8s %-14s %5d  %-16s %7.2f  %8.2f  %7.2f" % tuple(r))
    # Pooled over the training types of the training worlds: a per-type lookup of mu vs the
    # lookup plus image statistics.
    rows = [r for r in feats_all.get("train", []) if r["terrain"] in TRAINING_TYPES]
    if rows:
        y = np.array([r["friction"] for r in rows])
        onehot = np.array([[r["terrain"] == t for t in TRAINING_TYPES] for r in rows], dtype=float)
        X = np.array([[r[n] for n in names] for r in rows])
        r2_lookup = cv_r2(onehot[:, 1:], y)
        r2_both = cv_r2(np.c_[onehot[:, 1:], X, onehot[:, 1:2] * X, onehot[:, 2:3] * X], y)
        print("training types pooled (%d views): per-type lookup of mu CV R^2 %.2f; lookup + image "
              "statistics (per type) CV R^2 %.2f; residual sd of the lookup %.3f" % (
                  len(y), r2_lookup, r2_both, np.sqrt(np.mean((y - onehot @ np.linalg.lstsq(onehot, y, rcond=None)[0]) ** 2))))
        res.append(["train", "pooled", "friction", len(y), "lookup", 0, r2_lookup, 0])
        res.append(["train", "pooled", "friction", len(y), "lookup+image", 0, r2_both, 0])
    report["appearance"] = res
    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    for ax, typ in zip(axs, TRAINING_TYPES):
        for group, mk in (("train", "o"), ("heldout_location", "^")):
            sel = [r for r in feats_all.get(group, []) if r["terrain"] == typ]
            if sel:
                ax.scatter([r["friction"] for r in sel], [r["brightness"] for r in sel], s=10,
                           marker=mk, label=group)
        ax.set_xlabel("μ of the ground in view")
        ax.set_ylabel("image brightness (near ground)")
        ax.set_title(typ)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "appearance.png"), dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------- (c) IMU spectra
def check_spectra(sim, out, report, quick):
    print("\n(c) IMU spectra driving straight at 3.0 m/s (line driver, config/sim/course_strips.yaml,"
          " 200 Hz IMU as the daemon reads it, t > 2 s): PSD band power per terrain")
    course = os.path.join(CONFIG, "course_strips.yaml")
    lines = {"pavement": [4.0, 8.0], "grass": [16.0, 20.0], "rocks": [28.0, 32.0]}
    psd = {}
    res = []
    for typ, ys in lines.items():
        acc = {}
        for y in ys[:1] if quick else ys:
            path = os.path.join(out, "straight_%s_%g.csv" % (typ, y))
            sh([sim, "course", "--course", course, "--start", "2,%g,0" % y, "--driver", "line:3.0",
                "--duration", "20", "--csv", path, "--csv-every", "1", "--quiet"])
            d = load_csv(path)
            m = (d["t"] > 2.0) & (d["terrain"] == typ)
            for ch in ("az", "gx", "gy"):
                f, p = signal.welch(d[ch][m] - d[ch][m].mean(), fs=200.0, nperseg=256)
                acc.setdefault(ch, []).append(p)
            acc.setdefault("bump", []).append(d["bumpiness"][m].mean())
            acc.setdefault("load0", []).append((d["wheel_load_min"][m] <= 0).mean())
        psd[typ] = {ch: np.mean(v, axis=0) for ch, v in acc.items() if ch in ("az", "gx", "gy")}
        psd[typ]["f"] = f
        for ch in ("az", "gx", "gy"):
            bands = [np.trapz(psd[typ][ch][(f >= a) & (f < b)], f[(f >= a) & (f < b)]) for a, b in BANDS]
            res.append([typ, ch] + [np.sqrt(v) for v in bands] + [np.sqrt(sum(bands))])
        res.append([typ, "bumpiness mean", np.mean(acc["bump"]), 0, 0, 0, 0])
        res.append([typ, "share of ticks a wheel is unloaded", np.mean(acc["load0"]), 0, 0, 0, 0])
    print("%-9s %-6s " % ("terrain", "signal") + " ".join("%12s" % ("%g-%g Hz" % b) for b in BANDS) + "   total RMS")
    for r in res:
        if isinstance(r[2], float) and r[1] in ("az", "gx", "gy"):
            print("%-9s %-6s " % (r[0], r[1]) + " ".join("%12.4f" % v for v in r[2:6]) + "   %9.4f" % r[6])
        else:
            print("%-9s %s: %.4g" % (r[0], r[1], r[2]))
    # Ratio grass / pavement per band.
    for ch in ("az", "gx", "gy"):
        pv = [r for r in res if r[0] == "pavement" and r[1] == ch][0]
        gr = [r for r in res if r[0] == "grass" and r[1] == ch][0]
        print("grass / pavement RMS, %s: " % ch + " ".join("%6.2f" % (g / p) for g, p in zip(gr[2:7], pv[2:7])))
    # Spectral shape: the share of acc z power above 15 Hz.
    for typ in lines:
        f, p = psd[typ]["f"], psd[typ]["az"]
        hi = np.trapz(p[f >= 15], f[f >= 15]) / np.trapz(p[f >= 0.5], f[f >= 0.5])
        print("%-9s acc z: share of the power above 15 Hz %.2f, centroid %.1f Hz" % (
            typ, hi, np.trapz(f * p, f) / np.trapz(p, f)))
        res.append([typ, "az share above 15 Hz", hi, 0, 0, 0, 0])
    report["spectra"] = res
    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    for ax, ch in zip(axs, ("az", "gx", "gy")):
        for typ in lines:
            ax.semilogy(psd[typ]["f"], psd[typ][ch], label=typ)
        ax.set_xlabel("Hz")
        ax.set_title({"az": "acc z PSD [(m/s²)²/Hz]", "gx": "gyro x PSD", "gy": "gyro y PSD"}[ch])
        ax.legend()
    fig.suptitle("straight at 3.0 m/s")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "imu_psd.png"), dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------- (d) labels vs mu
def check_grass_turns(sim, out, report, quick):
    print("\n(d) full-lock turn at 3.0 m/s (2 s straight, 3 s at 0.4 rad) at points of the grass"
          " strip (config/sim/course_strips.yaml, seeds 1-3): mean sliding and roll during the turn"
          " vs the mean friction under the vehicle")
    course = os.path.join(CONFIG, "course_strips.yaml")
    rows = []
    for seed in ([1] if quick else [1, 2, 3]):
        for x in np.arange(4.0, 60.0, 8.0):
            for y in ([18.0] if quick else [15.0, 19.0]):
                path = os.path.join(out, "turn_%d_%g_%g.csv" % (seed, x, y))
                sh([sim, "course", "--course", course, "--seed", str(seed), "--start",
                    "%g,%g,0" % (x, y), "--driver", "maneuver:2.0:3.0:0,3.0:3.0:0.4", "--duration",
                    "5", "--csv", path, "--quiet"])
                d = load_csv(path)
                m = (d["t"] > 2.5) & (d["terrain"] == "grass")
                if m.sum() < 50:
                    continue
                rows.append([seed, x, y, d["mu"][m].mean(), d["wheel_mu_min"][m].mean(),
                             d["sliding"][m].mean(), np.abs(d["v_lat"][m]).mean(),
                             d["roll_metric"][m].mean(), d["bumpiness"][m].mean(),
                             d["density"][m].mean(), d["roughness_rms"][m].mean()])
    a = np.array(rows)[:, 1:]  # x y mu wheel_mu_min sliding |v_lat| roll bumpiness density rms
    r_s = stats.pearsonr(a[:, 2], a[:, 4])[0]
    rho = stats.spearmanr(a[:, 2], a[:, 4])[0]
    r_b = stats.pearsonr(a[:, 9], a[:, 7])[0]
    print("%d turns, mu %.2f..%.2f: sliding %.2f..%.2f m/s; r(mu, sliding) %.2f (Spearman %.2f); "
          "r(roughness, bumpiness) %.2f" % (len(a), a[:, 2].min(), a[:, 2].max(), a[:, 4].min(),
                                              a[:, 4].max(), r_s, rho, r_b))
    fit = np.polyfit(a[:, 2], a[:, 4], 1)
    print("sliding = %.2f %+.2f * mu  (m/s; per 0.1 of mu: %+.3f m/s)" % (fit[1], fit[0], fit[0] * 0.1))
    with open(os.path.join(out, "grass_turns.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["seed", "x", "y", "mu", "wheel_mu_min", "sliding", "abs_v_lat", "roll",
                    "bumpiness", "density", "roughness_rms"])
        w.writerows(rows)
    report["grass_turns"] = {"n": len(a), "r_mu_sliding": r_s, "spearman": rho, "slope": fit[0],
                             "r_roughness_bumpiness": r_b}
    fig, axs = plt.subplots(1, 2, figsize=(10, 4))
    axs[0].scatter(a[:, 2], a[:, 4])
    axs[0].set_xlabel("mean μ under the vehicle")
    axs[0].set_ylabel("mean sliding in the turn [m/s]")
    axs[0].set_title("full lock at 3.0 m/s on grass (r = %.2f)" % r_s)
    axs[1].scatter(a[:, 9] * 1000, a[:, 7])
    axs[1].set_xlabel("mean micro-roughness RMS [mm]")
    axs[1].set_ylabel("mean bumpiness [m/s³]")
    axs[1].set_title("same turns (r = %.2f)" % r_b)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "grass_turns.png"), dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------- (e) world sets
def check_sets(sim, out, report):
    print("\n(e) world sets (config/sim/worlds.yaml)")
    with open(os.path.join(CONFIG, "worlds.yaml")) as f:
        w = yaml.safe_load(f)
    sets = {k: set(v["seeds"]) for k, v in w["sets"].items()}
    for k, v in w["sets"].items():
        st = w["styles"][v["style"]]
        print("%-17s style %-18s season %-7s sun %s deg, %s cells of %g m, seeds %s" % (
            k, v["style"], st["season"], st["sun_elevation_deg"], "x".join(map(str, st["grid"])),
            st["cell_size"], ",".join(map(str, v["seeds"]))))
    ok = True
    names = list(sets)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            common = sets[a] & sets[b]
            print("%s ∩ %s = %s" % (a, b, sorted(common) or "∅"))
            ok = ok and not common
    r = sh([sim, "collect", "--world", "train", "--seed", str(min(sets["heldout_location"])),
            "--duration", "1", "--log", os.path.join(out, "refused.lcmlog")], check=False)
    refused = r.returncode != 0
    print("hunter-sim collect --world train --seed %d: %s (%s)" % (
        min(sets["heldout_location"]), "refused" if refused else "ACCEPTED", r.stderr.strip()))
    report["sets"] = {"disjoint": ok, "heldout_seed_refused": refused}


# ------------------------------------------------------------------------- (f) collection
def check_collect(sim, out, report, seconds):
    print("\n(f) data collection: hunter-sim collect --world train --seed 1 --duration %g" % seconds)
    csv_path, log = os.path.join(out, "collect.csv"), os.path.join(out, "collect.lcmlog")
    r = sh([sim, "collect", "--world", "train", "--seed", "1", "--duration", str(seconds),
            "--log", log, "--csv", csv_path])
    line = r.stdout.strip()
    print(line)
    parts = line.split("real-time factor ")[1].split(",")[0]
    rtf = float(parts)
    print("collect: %.1f minutes of driving per wall-clock minute (with the CSV)" % rtf)
    d = load_csv(csv_path)
    ranges = terrain_ranges()
    up = (np.abs(d["roll"]) < 0.5) & (d["reset"] < 0.5)
    res = []
    print("%-9s %6s %6s %6s  %-22s %-22s %-22s  %s" % (
        "terrain", "time", "v>4", "|δ|>.3", "sliding p50/p90/p99", "roll p50/p90/p99",
        "bump p50/p90/p99", "mu visited / range"))
    for typ in TRAINING_TYPES + HELDOUT_TYPES:
        m = (d["terrain"] == typ) & up
        if m.sum() == 0:
            print("%-9s not driven" % typ)
            continue
        dt = np.median(np.diff(d["t"]))
        pct = lambda v: "%5.2f/%5.2f/%5.2f" % tuple(np.percentile(v, [50, 90, 99]))
        lo, hi = ranges[typ]["friction"]
        cover = (np.percentile(d["mu"][m], 97.5) - np.percentile(d["mu"][m], 2.5)) / (hi - lo)
        print("%-9s %5.0fs %5.0f%% %5.0f%%  %-22s %-22s %-22s  %.2f" % (
            typ, m.sum() * dt, 100 * (np.abs(d["speed"][m]) > 4).mean(),
            100 * (np.abs(d["cmd_steer"][m]) > 0.3).mean(), pct(d["sliding"][m]),
            pct(d["roll_metric"][m]), pct(d["bumpiness"][m]), cover))
        # The labels against the property at comparable driving: hard turns at speed for sliding,
        # straight-ish at speed for bumpiness.
        # The labels against the property with the driving held fixed: partial correlations
        # given speed and steering (hard turns at speed for sliding, straight-ish at speed for
        # bumpiness).
        v, st = np.abs(d["speed"]), np.abs(d["cmd_steer"])
        turn = m & (st > 0.3) & (v > 2.5)
        cruise = m & (st < 0.15) & (v > 2.5)
        ctl = lambda k: np.c_[v[k], v[k] ** 2, st[k], v[k] ** 2 * st[k]]
        r_slide = partial_r(d["sliding"][turn], d["mu"][turn], ctl(turn)) if turn.sum() > 50 else float("nan")
        prop = "stone_height" if typ in ("rocks", "gravel") else "roughness_rms"
        r_bump = partial_r(d["bumpiness"][cruise], d[prop][cruise], ctl(cruise)) if cruise.sum() > 50 else float("nan")
        res.append([typ, m.sum() * dt, r_slide, prop, r_bump])
    for typ, t, r_slide, prop, r_bump in res:
        print("%-9s hard turns at speed: partial r(mu, sliding | speed, steer) %+.2f; straight at "
              "speed: partial r(%s, bumpiness | speed, steer) %+.2f" % (typ, r_slide, prop, r_bump))
    report["collect"] = {"rtf": rtf, "line": line, "per_terrain": res}
    fig, axs = plt.subplots(1, 3, figsize=(14, 4))
    for ax, (k, label) in zip(axs, [("sliding", "sliding [m/s]"), ("roll_metric", "roll [rad/s²]"),
                                    ("bumpiness", "bumpiness [m/s³]")]):
        data = [d[k][(d["terrain"] == t) & up] for t in TRAINING_TYPES]
        ax.boxplot(data, labels=TRAINING_TYPES, showfliers=False)
        ax.set_title(label)
    fig.suptitle("collect --world train --seed 1: labels per training terrain")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "collect_labels.png"), dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sim")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "check_world"))
    ap.add_argument("--collect-s", type=float, default=300.0)
    ap.add_argument("--train-seeds", default="1,2,3,4")
    ap.add_argument("--heldout-seeds", default="901,902")
    ap.add_argument("--views", type=int, default=60, help="camera views per terrain type and world")
    ap.add_argument("--quick", action="store_true", help="fewer runs (a smoke test of the script)")
    ap.add_argument("--only", default="abcdef", help="the checks to run, e.g. bd")
    a = ap.parse_args()
    sim = find_sim(a.sim)
    os.makedirs(a.out, exist_ok=True)
    worlds = []
    for group, seeds in (("train", a.train_seeds), ("heldout_location", a.heldout_seeds)):
        for s in seeds.split(","):
            name = "%s_%s" % (group, s)
            worlds.append(name)
            if set(a.only) & set("ab"):
                sh([sim, "world", "--world", group, "--seed", s, "--out",
                    os.path.join(a.out, "worlds", name), "--grid", "0.5", "--views",
                    str(a.views // (3 if a.quick else 1))])
    report = {}
    if "a" in a.only:
        check_fields(worlds, a.out, report)
    if "b" in a.only:
        check_appearance(worlds, a.out, report)
    if "c" in a.only:
        check_spectra(sim, a.out, report, a.quick)
    if "d" in a.only:
        check_grass_turns(sim, a.out, report, a.quick)
    if "e" in a.only:
        check_sets(sim, a.out, report)
    if "f" in a.only:
        check_collect(sim, a.out, report, a.collect_s / (5 if a.quick else 1))
    with open(os.path.join(a.out, "report.json"), "w") as f:
        json.dump(report, f, indent=1, default=float)
    print("\nplots and CSVs in", a.out)


if __name__ == "__main__":
    main()
