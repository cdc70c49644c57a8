#!/usr/bin/python3
"""The demo's arms side by side: the same scripted aggressive human on the same world, envelope
only and CAHSOR (or the autonomous arm), from each arm's recordings (tools/experiments'
metrics: the paper's sliding, roll and bumpiness from the simulator's truth channel, per
terrain under the vehicle; interventions and |u - u_H| from the daemon's CAHSOR_CMD; the
filter's binding constraint from CAHSOR_FILTER where the daemon publishes it).

  tools/demo/side_by_side.py --out out/demo --arms envelope,cahsor [--not-run ARM=WHY]...
      [--world SET --seed N --sim hunter-sim] [--no-plots] [--wall-s S]
Reads OUT/ARM/run/{sim,telemetry}.lcmlog; writes OUT/summary.txt, OUT/summary.json and
OUT/side_by_side_terrain.png, side_by_side_speed.png, side_by_side_binding.png; prints
summary.txt.
"""
import argparse
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools", "experiments"))
from cahsor_exp import metrics, recording, worlds  # noqa: E402


def course_file_waypoints(path):
    import yaml
    with open(path) as f:
        c = yaml.safe_load(f)["course"]
    return {"waypoints": [list(map(float, p)) for p in c["waypoints"]]}


def f(x, fmt="%.2f"):
    return "n/a" if x is None else fmt % x


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--arms", required=True)
    ap.add_argument("--not-run", action="append", default=[])
    ap.add_argument("--world")
    ap.add_argument("--seed", type=int)
    ap.add_argument("--sim")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--wall-s", type=float)
    a = ap.parse_args()
    not_run = dict(x.split("=", 1) for x in a.not_run)
    world = None
    if a.world:
        world = worlds.load_world(a.sim, a.world, a.seed, os.path.join(a.out, "worlds"))
        course = worlds.course(world, "world")
    else:
        course = course_file_waypoints(os.path.join(ROOT, "config", "sim", "course_loop.yaml"))
    arms, series = [], []
    for arm in a.arms.split(","):
        run = os.path.join(a.out, arm, "run")
        if arm in not_run or not os.path.isfile(os.path.join(run, "sim.lcmlog")):
            continue
        res, s = recording.analyse(recording.load_truth(os.path.join(run, "sim.lcmlog")),
                                   recording.load_daemon(os.path.join(run, "telemetry.lcmlog")),
                                   course)
        arms.append((arm, res))
        series.append((arm, s))
    if not arms:
        sys.exit("side_by_side: no arm ran (%s)" % "; ".join("%s: %s" % kv for kv in not_run.items()))

    names = [n for n, _ in arms]
    L = ["cahsord demo side by side: the scripted aggressive human on %s, %s" % (
        ("world %s %d" % (a.world, a.seed)) if a.world else "the demo course (course_loop.yaml)",
        " vs ".join(names))]
    for arm, why in not_run.items():
        L.append("%s: NOT RUN: %s" % (arm, why))
    L.append("metrics: the paper's (sliding |v_y| rear axle [m/s], roll |d omega_x/dt| avg 0.1 s "
             "[rad/s^2], bumpiness |d a_z/dt| avg 0.1 s [m/s^3]) from the simulator's truth, "
             "simulated t >= %.1f s" % recording.SETTLE_S)
    L.append("")
    rows = [
        ("filter (CAHSOR_CMD)", lambda r: ",".join(r["daemon"]["filter_name"])),
        ("top speed [m/s]", lambda r: f(r["table1"]["top_speed_mps"])),
        ("mean speed [m/s]", lambda r: f(r["table1"]["speed"]["mean"])),
        ("max sliding [m/s]", lambda r: f(r["table1"]["max_sliding_mps"])),
        ("p95 sliding [m/s]", lambda r: f(r["table1"]["sliding"]["p95"])),
        ("max roll [rad/s^2]", lambda r: f(r["table1"]["max_roll"])),
        ("p95 roll [rad/s^2]", lambda r: f(r["table1"]["roll"]["p95"])),
        ("avg bumpiness [m/s^3]", lambda r: f(r["table1"]["avg_bumpiness"])),
        ("p95 bumpiness [m/s^3]", lambda r: f(r["table1"]["bumpiness"]["p95"])),
        ("rollovers / resets", lambda r: "%d / %d" % (r["rollovers"], r["resets"])),
        ("loops completed", lambda r: str(r["loops_completed"])),
        ("engaged [s]", lambda r: f(r["daemon"]["engaged_s"], "%.1f")),
        ("interventions", lambda r: str(r["daemon"]["interventions"]["count"])),
        ("mean |v - v_H| [m/s]", lambda r: f(r["daemon"]["interventions"]["mean_abs_du_speed_mps"])),
        ("mean |d - d_H| [rad]", lambda r: f(r["daemon"]["interventions"]["mean_abs_du_steer_rad"], "%.3f")),
        ("binding constraint", lambda r: ", ".join("%s %.0f%%" % (k, 100 * v) for k, v in
                                                    r["daemon"]["binding_share"].items())
         if r["daemon"]["binding_share"] else "n/a (no CAHSOR_FILTER)"),
        ("filter outcome", lambda r: ", ".join("%s %.0f%%" % (k, 100 * v) for k, v in
                                                (r["daemon"].get("filter_outcome_share") or {}).items())
         or "n/a"),
        ("envelope clamps (share)", lambda r: ", ".join(
            "%s %.0f%%" % (k, 100 * v) for k, v in r["daemon"]["envelope_clamp_share"].items()
            if v)),
    ]
    w0 = max(len(r[0]) for r in rows)
    L.append(" " * w0 + "  " + "  ".join("%-22s" % n for n in names))
    for lab, fn in rows:
        L.append(lab.ljust(w0) + "  " + "  ".join("%-22s" % fn(r) for _, r in arms))
    L.append("")
    L.append("per terrain: seconds, mean speed, sliding max/p95, roll max/p95, bumpiness mean/p95")
    for t in metrics.TERRAINS:
        cells = []
        for n, r in arms:
            e = r["per_terrain"].get(t)
            cells.append("-" if e is None else "%s: %.0f s %.2f m/s sl %.2f/%.2f ro %.1f/%.1f bu %.1f/%.1f" % (
                n, e["seconds"], e["mean_speed_mps"], e["sliding"]["max"], e["sliding"]["p95"],
                e["roll"]["max"], e["roll"]["p95"], e["bumpiness"]["mean"], e["bumpiness"]["p95"]))
        if any(c != "-" for c in cells):
            L.append("  %-8s " % t + " | ".join(cells))
    plots = []
    if not a.no_plots:
        from cahsor_exp import plots as P
        p = os.path.join(a.out, "side_by_side_terrain.png")
        P.per_terrain_bars(p, arms, "per terrain: " + " vs ".join(names))
        plots.append(p)
        p = os.path.join(a.out, "side_by_side_speed.png")
        P.speed_profiles(p, series, "speed: human, sent, vehicle")
        plots.append(p)
        p = os.path.join(a.out, "side_by_side_binding.png")
        P.binding_over_time(p, series, "what bound the command")
        plots.append(p)
        if world is not None:
            p = os.path.join(a.out, "side_by_side_path.png")
            P.paths_figure(p, [(n, s, course["waypoints"], world) for n, s in series], None)
            plots.append(p)
        rel = [os.path.relpath(x) for x in plots]
        L.append("plots: " + " ".join(r if not r.startswith("..") else x for r, x in zip(rel, plots)))
    if a.wall_s is not None:
        L.append("demo wall time: %.1f s" % a.wall_s)
    text = "\n".join(L) + "\n"
    with open(os.path.join(a.out, "summary.txt"), "w") as fh:
        fh.write(text)
    with open(os.path.join(a.out, "summary.json"), "w") as fh:
        json.dump({"arms": {n: r for n, r in arms}, "not_run": not_run,
                   "world": [a.world, a.seed] if a.world else "course_loop.yaml",
                   "plots": [os.path.basename(x) for x in plots], "wall_s": a.wall_s},
                  fh, indent=1)
    print(text, end="")


if __name__ == "__main__":
    main()
