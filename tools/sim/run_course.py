#!/usr/bin/python3
"""Run hunter-sim headless on a course and write plots + metrics CSVs.

  tools/sim/run_course.py --out build/sim-plots/human --driver human -- --laps 2
  tools/sim/run_course.py --out build/sim-plots/collect --driver collect --duration 300
  tools/sim/run_course.py --out build/sim-plots/heldout --driver human --world heldout_location --seed 901
  tools/sim/run_course.py --out build/sim-plots/failure --preset failure-modes
  tools/sim/run_course.py --out build/sim-plots/hil --plot-csv hil_sim.csv

Writes into --out: run.csv (per 20 ms: pose, speed, the paper's metrics, terrain), summary.csv
(metrics per terrain), path.png (path over the terrain map), speed.png, metrics.png (sliding =
lateral ground velocity, roll = |angular acceleration about x|, bumpiness = |jerk along z|, each
averaged over 0.1 s, over time with the terrain underneath). The failure-modes preset runs the
three scripted failure manoeuvres and their baselines on the test strip and writes
failure_modes.png and failure_modes.csv.
Uses /usr/bin/python3 (Debian's matplotlib, numpy, yaml).
"""
import argparse
import csv
import glob
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
TERRAIN_COLORS = {"pavement": "#8a8a8f", "grass": "#4c9a3a", "rocks": "#8b6b4a", "gravel": "#c9bca8",
                  "mud": "#5a3d22"}
METRICS = [("sliding", "sliding |v_lat| [m/s]"), ("roll_metric", "roll |dω_x/dt| [rad/s²]"),
           ("bumpiness", "bumpiness |da_z/dt| [m/s³]")]


def find_sim(explicit):
    if explicit:
        return explicit
    if os.environ.get("HUNTER_SIM"):
        return os.environ["HUNTER_SIM"]
    cands = sorted(glob.glob(os.path.join(ROOT, "build", "*", "tools", "sim", "hunter-sim")),
                   key=os.path.getmtime, reverse=True)
    if not cands:
        sys.exit("run_course.py: no hunter-sim found under build/*/tools/sim (pass --sim)")
    return cands[0]


def run_sim(sim, csv_path, driver, duration, course, seed, extra, world=None):
    cmd = [sim, "course", "--driver", driver, "--duration", str(duration), "--csv", csv_path,
           "--seed", str(seed)] + (["--world", world] if world else ["--course", course]) + extra
    print("+", " ".join(cmd), flush=True)
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    print(out.strip())
    return out


def load_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    cols = {}
    for k in rows[0].keys():
        try:
            cols[k] = np.array([float(r[k]) for r in rows])
        except ValueError:
            cols[k] = np.array([r[k] for r in rows])
    return cols


def terrain_training():
    """Which terrain types are training terrain (config/sim/terrain.yaml)."""
    with open(os.path.join(ROOT, "config", "sim", "terrain.yaml")) as f:
        return {k: v.get("training", True) for k, v in yaml.safe_load(f)["terrain"].items()}


def course_cells(course_yaml):
    """Cell size, rows (south first), legend char -> type, char -> training, waypoints: of a course
    file, or of a generated world given as a `hunter-sim world` directory (its world.txt)."""
    if os.path.isdir(course_yaml):
        rows, wps, size = {}, [], 12.0
        for line in open(os.path.join(course_yaml, "world.txt")):
            k, _, v = line.strip().partition(" ")
            if k == "row":
                i, r = v.split()
                rows[int(i)] = r
            elif k == "waypoint":
                wps.append([float(x) for x in v.split()])
            elif k == "cell_size":
                size = float(v)
        legend = {"P": "pavement", "G": "grass", "R": "rocks", "X": "gravel", "M": "mud"}
        rows = [rows[i] for i in sorted(rows)]
    else:
        with open(course_yaml) as f:
            c = yaml.safe_load(f)["course"]
        legend = {k: v["type"] for k, v in c["legend"].items()}
        rows, wps, size = c["rows"], c.get("waypoints", []), c["cell_size"]
    tr = terrain_training()
    training = {k: tr.get(t, True) for k, t in legend.items()}
    return size, rows, legend, training, wps


def shade_terrain(ax, d):
    t, terr = d["t"], d["terrain"]
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or terr[i] != terr[start]:
            ax.axvspan(t[start], t[min(i, len(t) - 1)], color=TERRAIN_COLORS.get(terr[start], "w"),
                       alpha=0.3, lw=0)
            start = i


def plot_run(d, course_yaml, out, title):
    size, rows, legend, training, wps = course_cells(course_yaml)
    fig, ax = plt.subplots(figsize=(8, 6.5))
    for r, row in enumerate(rows):
        for c, ch in enumerate(row):
            typ = legend[ch]
            ax.add_patch(plt.Rectangle((c * size, r * size), size, size, color=TERRAIN_COLORS[typ],
                                       alpha=0.55, lw=0))
            ax.text(c * size + size / 2, r * size + size / 2,
                    typ + ("" if training[ch] else "\n(held out)"), ha="center", va="center",
                    fontsize=7, color="k", alpha=0.7)
    sc = ax.scatter(d["x"], d["y"], c=np.abs(d["speed"]), s=2, cmap="viridis", vmin=0, vmax=4.8)
    fig.colorbar(sc, ax=ax, label="speed [m/s]")
    if wps:
        w = np.array(wps + [wps[0]])
        ax.plot(w[:, 0], w[:, 1], "w--", lw=0.8)
        ax.plot(w[:, 0], w[:, 1], "r*", ms=10)
    resets = d["reset"] > 0.5
    if resets.any():
        ax.plot(d["x"][resets], d["y"][resets], "kx", ms=9, label="rolled over → reset")
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlim(0, len(rows[0]) * size)
    ax.set_ylim(0, len(rows) * size)
    ax.set_aspect("equal")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(title + ": path over the terrain map")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "path.png"), dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(10, 3.2))
    shade_terrain(ax, d)
    ax.plot(d["t"], d["speed"], label="speed (0x221)")
    ax.plot(d["t"], d["cmd_speed"], "--", lw=0.8, label="commanded")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("m/s")
    ax.legend(fontsize=8)
    ax.set_title(title + ": speed (background: terrain)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "speed.png"), dpi=120)
    plt.close(fig)

    fig, axs = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True)
    for ax, (k, label) in zip(axs, METRICS):
        shade_terrain(ax, d)
        ax.plot(d["t"], d[k], lw=0.8)
        ax.set_ylabel(label, fontsize=8)
    axs[-1].set_xlabel("t [s]")
    handles = [plt.Rectangle((0, 0), 1, 1, color=c, alpha=0.4) for c in TERRAIN_COLORS.values()]
    axs[0].legend(handles, TERRAIN_COLORS.keys(), fontsize=7, ncol=5, loc="upper right")
    axs[0].set_title(title + ": the paper's metrics over time")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "metrics.png"), dpi=120)
    plt.close(fig)

    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["terrain", "seconds", "mean_speed", "mean_sliding", "p95_sliding", "mean_roll",
                    "p95_roll", "mean_bumpiness", "p95_bumpiness", "wheel_lift_s", "resets"])
        dt = np.median(np.diff(d["t"])) if len(d["t"]) > 1 else 0.02
        for typ in TERRAIN_COLORS:
            m = d["terrain"] == typ
            if not m.any():
                continue
            w.writerow([typ, round(m.sum() * dt, 2), round(np.abs(d["speed"][m]).mean(), 3)] +
                       [round(v, 3) for k, _ in METRICS
                        for v in (d[k][m].mean(), np.percentile(d[k][m], 95))] +
                       [round((d["wheels"][m] <= 2).sum() * dt, 2), int(d["reset"][m].sum())])
    print(open(os.path.join(out, "summary.csv")).read())


FAILURE_RUNS = [
    # name, start x on the test strip, manoeuvre, window [t0, t1)
    ("pavement full lock 4.8 m/s", 2, "2.0:4.8:0,2.0:4.8:0.4", (2.0, 3.5)),
    ("pavement slow turn 1.0 m/s", 2, "2.0:1.0:0,2.0:1.0:0.4", (2.0, 3.5)),
    ("grass full lock 4.8 m/s", 18, "2.0:4.8:0,2.0:4.8:0.4", (2.0, 3.5)),
    ("rocks straight 3.0 m/s", 33, "4.0:3.0:0", (1.5, 4.0)),
    ("pavement straight 3.0 m/s", 2, "4.0:3.0:0", (1.5, 4.0)),
]


def dry_pavement_start(sim, out):
    """A start on the test strip's pavement whose full-lock turn circle (5..9.5 m ahead, 0.5 m
    right .. 4.5 m left) has friction above 1.25 everywhere (wet and dusty patches grip less),
    from the terrain truth (hunter-sim world), the first seed from 7 on: as test_plausibility."""
    course = os.path.join(ROOT, "config", "sim", "course_test.yaml")
    for seed in range(7, 40):
        d = os.path.join(out, "strip_seed%d" % seed)
        subprocess.run([sim, "world", "--course", course, "--seed", str(seed), "--out", d,
                        "--grid", "0.25", "--views", "0"], check=True)
        f = load_csv(os.path.join(d, "field.csv"))
        dry = {(round(x, 3), round(y, 3)) for x, y, t, mu in zip(f["x"], f["y"], f["terrain"], f["friction"])
               if t == "pavement" and mu > 1.25}
        for y0 in np.arange(1.5, 11.01, 0.5):
            for x0 in np.arange(0.5, 6.01, 0.5):
                pts = [(round(x, 3), round(y, 3)) for x in np.arange(x0 + 5.125, x0 + 9.5, 0.25)
                       for y in np.arange(y0 - 0.375, y0 + 4.5, 0.25)]
                if all(p in dry for p in pts):
                    return seed, x0, y0
    sys.exit("run_course.py: no dry pavement on the test strip")


def failure_modes(sim, out, seed):
    course = os.path.join(ROOT, "config", "sim", "course_test.yaml")
    dry_seed, dx, dy = dry_pavement_start(sim, out)
    print("dry pavement: seed %d start %.1f, %.1f" % (dry_seed, dx, dy))
    data = {}
    for name, x, spec, _ in FAILURE_RUNS:
        path = os.path.join(out, name.replace(" ", "_").replace("/", "") + ".csv")
        on_pavement = name.startswith("pavement")
        start = "%g,%g,0" % ((dx, dy) if on_pavement else (x, 8.0))
        run_sim(sim, path, "maneuver:" + spec, 10, course, dry_seed if on_pavement else seed,
                ["--recover", "0", "--start", start])
        data[name] = load_csv(path)
    fig, axs = plt.subplots(1, 3, figsize=(15, 4))
    pairs = [(axs[0], "roll_metric", ["pavement full lock 4.8 m/s", "pavement slow turn 1.0 m/s"],
              "roll over on pavement"),
             (axs[1], "sliding", ["grass full lock 4.8 m/s", "pavement full lock 4.8 m/s"],
              "slide on grass"),
             (axs[2], "bumpiness", ["rocks straight 3.0 m/s", "pavement straight 3.0 m/s"],
              "shake on rocks")]
    for ax, key, names, title in pairs:
        for n in names:
            ax.plot(data[n]["t"], data[n][key], label=n)
        ax.set_title(title)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(dict(METRICS)[key], fontsize=8)
        ax.legend(fontsize=8)
    # Roll angle inset for the rollover.
    a2 = axs[0].twinx()
    a2.plot(data["pavement full lock 4.8 m/s"]["t"],
            np.degrees(np.abs(data["pavement full lock 4.8 m/s"]["roll"])), "k:", lw=0.8)
    a2.set_ylabel("|roll angle| [deg] (dotted)", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "failure_modes.png"), dpi=120)
    plt.close(fig)
    with open(os.path.join(out, "failure_modes.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "window_s", "mean_sliding", "mean_roll", "mean_bumpiness", "max_abs_roll_deg",
                    "min_wheels_on_ground", "mean_mu"])
        for name, _, _, (t0, t1) in FAILURE_RUNS:
            d = data[name]
            m = (d["t"] >= t0) & (d["t"] < t1)
            w.writerow([name, "%.1f-%.1f" % (t0, t1), round(d["sliding"][m].mean(), 3),
                        round(d["roll_metric"][m].mean(), 3), round(d["bumpiness"][m].mean(), 3),
                        round(np.degrees(np.abs(d["roll"][m]).max()), 1), int(d["wheels"][m].min()),
                        round(d["mu"][m].mean(), 3)])
    print(open(os.path.join(out, "failure_modes.csv")).read())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--sim", help="hunter-sim binary (default: newest build/*/tools/sim/hunter-sim)")
    ap.add_argument("--driver", default="human")
    ap.add_argument("--duration", type=float, default=120)
    ap.add_argument("--course", default=os.path.join(ROOT, "config", "sim", "course_loop.yaml"))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--world", help="a world set of config/sim/worlds.yaml instead of --course")
    ap.add_argument("--preset", choices=["failure-modes"])
    ap.add_argument("--plot-csv", help="only plot an existing run CSV (e.g. hunter-sim hil --csv)")
    ap.add_argument("extra", nargs="*", help="more hunter-sim options after --")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.plot_csv:
        plot_run(load_csv(a.plot_csv), a.course, a.out, "hunter-sim " + os.path.basename(a.plot_csv))
        return
    sim = find_sim(a.sim)
    if a.preset == "failure-modes":
        failure_modes(sim, a.out, a.seed)
        return
    path = os.path.join(a.out, "run.csv")
    run_sim(sim, path, a.driver, a.duration, a.course, a.seed, a.extra, a.world)
    layout = a.course
    if a.world:  # the generated layout, as hunter-sim world writes it
        layout = os.path.join(a.out, "world")
        subprocess.run([sim, "world", "--world", a.world, "--seed", str(a.seed), "--out", layout,
                        "--grid", "1000", "--views", "0"], check=True)
    plot_run(load_csv(path), layout, a.out, "hunter-sim " + a.driver.split(":")[0])


if __name__ == "__main__":
    main()
