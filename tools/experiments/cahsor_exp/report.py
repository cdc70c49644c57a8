"""tools/experiments/RESULTS.md from the runs' results: every table, the plots, the paper's
summary figure computed the paper's way, the commit and the weight file."""
import datetime
import hashlib
import json
import os
import subprocess

import numpy as np

from . import lcmlog, methods, metrics, plots

ROOT = lcmlog.ROOT
PAPER = {"instability_reduction": 0.62, "avg_bumpiness": 0.51, "max_sliding": 0.44,
         "max_roll": 0.91, "speed_cahsor": 3.92, "speed_vanilla": 4.29, "speed_loss": 0.086}
GOAL = "instability reduction >= 70 % at <= 5 % average-speed loss against vanilla 4.8 m/s MPPI"


def load_results(out):
    """Every run's result.json; a finished run analysed by an older version of the metrics is
    analysed again from its recordings (and its result.json rewritten)."""
    from . import recording, runner
    res = []
    base = os.path.join(out, "runs")
    for dirpath, _dirs, files in os.walk(base):
        if "result.json" in files:
            path = os.path.join(dirpath, "result.json")
            with open(path) as f:
                r = json.load(f)
            if r["status"] == "done" and r.get("analysis_version") != recording.ANALYSIS_VERSION:
                print("report: analysing %s again (metrics version %s -> %d)" % (
                    r["key"], r.get("analysis_version"), recording.ANALYSIS_VERSION))
                r.update(runner.analyse_dir(dirpath, r["spec"]))
                runner._write_json(path, r)
            r["_dir"] = dirpath
            res.append(r)
    return sorted(res, key=lambda r: r["key"])


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for b in iter(lambda: f.read(1 << 20), b""):
            h.update(b)
    return h.hexdigest()


def git(*args):
    p = subprocess.run(["git"] + list(args), capture_output=True, text=True, cwd=ROOT)
    return p.stdout.strip()


def pooled(rs):
    """One method's runs pooled: Table 1's columns over every loop of every run, percentiles
    over every sample, the spread of the maxima over the runs (seeds)."""
    ser = [plots.load_series(os.path.join(r["_dir"], "series.npz")) for r in rs]
    win = [s["window"].astype(bool) for s in ser]
    cat = {k: np.concatenate([s[k][w] for s, w in zip(ser, win)])
           for k in ("speed", "sliding", "roll", "bumpiness")}
    loops_v = sum((r["table1"]["loop_avg_speed_mps"] for r in rs), [])
    loops_b = sum((r["table1"]["loop_avg_bumpiness"] for r in rs), [])
    if not loops_v:  # quick runs: no complete loop, one value per run
        loops_v = [r["table1"]["avg_speed_mps"] for r in rs]
        loops_b = [r["table1"]["avg_bumpiness"] for r in rs]
    v, vs = metrics.mean_std(loops_v)
    b, bs = metrics.mean_std(loops_b)
    per_run = lambda k: [r["table1"][k] for r in rs]  # noqa: E731
    out = {"runs": len(rs), "loops": sum(r["loops_completed"] for r in rs),
           "top_speed_mps": float(cat["speed"].max()), "avg_speed_mps": v, "avg_speed_std_mps": vs,
           "avg_bumpiness": b, "avg_bumpiness_std": bs,
           "max_sliding_mps": float(cat["sliding"].max()), "max_roll": float(cat["roll"].max()),
           "max_sliding_seeds": [min(per_run("max_sliding_mps")), max(per_run("max_sliding_mps"))],
           "max_roll_seeds": [min(per_run("max_roll")), max(per_run("max_roll"))],
           "max_sliding_seed_std": float(np.std(per_run("max_sliding_mps"))),
           "max_roll_seed_std": float(np.std(per_run("max_roll"))),
           "rollovers": sum(r["rollovers"] for r in rs), "resets": sum(r["resets"] for r in rs),
           "lap_times_s": sum((r["lap_times_s"] for r in rs), []),
           "wall_s": sum(r.get("wall_s", 0) for r in rs)}
    for k in ("speed", "sliding", "roll", "bumpiness"):
        out[k] = metrics.stats(cat[k])
    terr = {}
    for s, w in zip(ser, win):
        for t in metrics.TERRAINS:
            m = w & (s["terrain"] == t)
            if m.any():
                e = terr.setdefault(t, {k: [] for k in ("speed", "sliding", "roll", "bumpiness")})
                for k in e:
                    e[k].append(s[k][m])
    out["per_terrain"] = {t: {"seconds": float(sum(len(x) for x in e["speed"]) * 0.005),
                              "mean_speed_mps": float(np.concatenate(e["speed"]).mean()),
                              **{k: metrics.stats(np.concatenate(e[k]))
                                 for k in ("sliding", "roll", "bumpiness")}}
                          for t, e in terr.items()}
    if all("daemon" in r for r in rs):
        iv = [r["daemon"]["interventions"] for r in rs]
        ticks = sum(x["engaged_ticks"] for x in iv)
        wavg = lambda k: (sum(x[k] * x["engaged_ticks"] for x in iv if x[k] is not None) / ticks  # noqa: E731
                          if ticks else None)
        out["interventions"] = {
            "count": sum(x["count"] for x in iv),
            "per_minute": sum(x["count"] for x in iv) / (ticks * 0.02 / 60) if ticks else None,
            "time_share": wavg("time_share"), "mean_abs_du_speed_mps": wavg("mean_abs_du_speed_mps"),
            "mean_abs_du_steer_rad": wavg("mean_abs_du_steer_rad"),
            "mean_abs_du_normalised": wavg("mean_abs_du_normalised")}
        shares = [r["daemon"]["binding_share"] for r in rs]
        if all(s is not None for s in shares):
            keys = sorted({k for s in shares for k in s})
            out["binding_share"] = {k: float(np.mean([s.get(k, 0.0) for s in shares])) for k in keys}
        else:
            out["binding_share"] = None
        outs = [r["daemon"].get("filter_outcome_share") for r in rs]
        if all(o is not None for o in outs):
            keys = sorted({k for o in outs for k in o})
            out["filter_outcome_share"] = {k: float(np.mean([o.get(k, 0.0) for o in outs]))
                                           for k in keys}
        else:
            out["filter_outcome_share"] = None
        out["engaged_share"] = (sum(r["daemon"]["engaged_s"] for r in rs) /
                                sum(r["duration_s"] for r in rs))
        out["supervisor_changes"] = sum(r["daemon"]["supervisor_changes"] for r in rs)
        out["envelope_clamp_share"] = {
            k: float(np.mean([r["daemon"]["envelope_clamp_share"][k] or 0 for r in rs]))
            for k in rs[0]["daemon"]["envelope_clamp_share"]}
    return out, ser


def short_why(why):
    """The first line of a reason, without the daemon's list of known keys and with paths
    relative to the repository."""
    w = why.split("\n")[0].split(" (known here:")[0].replace(ROOT + "/", "")
    return w[:400]


def f(x, fmt="%.2f"):
    return "n/a" if x is None else fmt % x


def pm(v, s, fmt="%.2f"):
    if v is None:
        return "n/a"
    return (fmt % v) + ("" if s is None else (" ± " + fmt % s))


def pct(x):
    return "n/a" if x is None else "%.0f %%" % (100 * x)


def run_health(rs):
    """The page's list of runs that stopped mid-run (recording.stops): the scripted operator's
    re-engagements after a standstill, and the stops a late frame or a stalled thread on a loaded
    machine causes (such a run measured the machine too)."""
    L = ["## Runs that stopped mid-run", ""]
    hit = [r for r in rs if r["status"] == "done" and (r.get("daemon") or {}).get("stops")]
    if not hit:
        L += ["None: no run entered a controlled stop or a fault before its end.", ""]
        return L
    L.append("Each entry into a controlled stop or a fault before the run's end, with the "
             "supervisor's reason. `engage released` is hunter-sim's scripted operator: when the "
             "vehicle has stood still for 1.5 s while the operator wants it to move, they flip "
             "the deadman up and down again, as a person would; the method had stopped the "
             "vehicle (a planner or filter that found nothing feasible, or a vehicle stuck). "
             "Any other reason (a late 0x221, a stalled thread) is the machine, not the method.")
    L.append("")
    L.append("| run | stops | first reasons |")
    L.append("|---|---|---|")
    for r in hit:
        st = r["daemon"]["stops"]
        whys = sorted({"%s: %s" % (x["state"], short_why(x["why"])) for x in st})
        L.append("| %s | %d | %s |" % (r["key"], len(st), "; ".join(whys[:3]).replace("|", "\\|")))
    L.append("")
    return L


def write(out, results_md, build, wall_s):
    rs = load_results(out)
    if not rs:
        raise SystemExit("report: no results under %s/runs (run tools/experiments/experiments run "
                         "first)" % out)
    fig_dir = os.path.join(os.path.dirname(results_md), "results")
    os.makedirs(fig_dir, exist_ok=True)
    by = {}
    for r in rs:
        by.setdefault(r["method"], []).append(r)
    quick = any(r.get("spec", {}).get("quick") for r in rs if r["status"] == "done")
    agg, ser = {}, {}
    for name, lst in by.items():
        done = [r for r in lst if r["status"] == "done"]
        t1 = [r for r in done if r["spec"]["course"]["name"] == "loop6" or
              methods.BY_NAME[name].kind == "shared"]
        ht = [r for r in done if methods.BY_NAME[name].kind == "autonomous" and
              r["spec"]["course"]["name"] == "world"]
        if t1:
            agg[name], ser[name] = pooled(t1)
        if ht:
            agg[name + "@heldout-terrain"], ser[name + "@heldout-terrain"] = pooled(ht)

    def status(name):
        lst = by.get(name, [])
        if not lst:
            return "not planned in this run"
        done = [r for r in lst if r["status"] == "done"]
        bad = [r for r in lst if r["status"] != "done"]
        s = "%d run(s) done" % len(done) if done else ""
        whys = sorted({"%s: %s" % (r["status"], short_why(r["why"])) for r in bad})
        return "; ".join(([s] if s else []) + whys)

    weights = os.path.join(ROOT, methods.TRON)
    commit = git("rev-parse", "HEAD")
    dirty = git("status", "--porcelain", "--untracked-files=no")
    L = ["# Closed-loop results: Table 1 and shared control in hunter-sim (issue 15)", ""]
    L.append("Generated by `tools/experiments/run-all%s` (this page: `tools/experiments/"
             "experiments report`); every number below comes from the runs under `%s`. "
             "Regenerate from nothing with `tools/experiments/run-all`." %
             (" --quick" if quick else "", os.path.relpath(out, ROOT)))
    L.append("")
    L.append("- Commit `%s`%s; generated %s UTC." % (
        commit, " (with uncommitted changes)" if dirty else "",
        datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M")))
    if os.path.isfile(weights):
        L.append("- Weight file `%s`: %d bytes, SHA-256 `%s`." % (
            methods.TRON, os.path.getsize(weights), sha256(weights)[:16]))
    run_commits = sorted({r.get("commit", "not recorded") for r in rs if r["status"] == "done"})
    if run_commits:
        L.append("- The runs were made at commit(s): %s." % ", ".join(run_commits))
    L.append("- Machine: %d cores, load %.1f at the report; daemon, simulator and logger of "
             "each run at `%s`." % (os.cpu_count(), os.getloadavg()[0],
                                    sorted({r.get("priority", "?") for r in rs if "priority" in r} or {"?"})[0]))
    tot = sum(r.get("wall_s", 0) for r in rs)
    L.append("- Wall time: the runs %.1f min together%s." % (
        tot / 60, ("; the whole run-all %.1f min" % (wall_s / 60)) if wall_s else ""))
    if quick:
        L.append("- **--quick**: one short (40 s) partial loop per method, a check of the pipeline; "
                 "no figure on this page is a result.")
    L.append("")
    L.append("Worlds: hunter-sim's `heldout_location` set (\"new location\": another layout "
             "generator, autumn palette, low sun), never used for training or model selection "
             "(tools/train/RESULTS.md: train 1-4, val 101-102). Metrics (tools/experiments/"
             "cahsor_exp/metrics.py, pinned by tools/experiments/tests): sliding = |lateral "
             "velocity of the rear axle| [m/s]; roll = |d omega_x/dt| averaged over 0.1 s "
             "[rad/s²]; bumpiness = |d a_z/dt| averaged over 0.1 s [m/s³], from the simulator's "
             "truth (CAHSOR_SIM_TRUTH, 200 Hz); loops from the waypoint arrivals (3 m). The "
             "paper's values are from the real robot and its own units of roll and bumpiness: "
             "compare relative reductions, not values.")
    L.append("")
    L.append("## Methods and what ran")
    L.append("")
    L.append("| method | kind | what | status |")
    L.append("|---|---|---|---|")
    for m in methods.METHODS:
        L.append("| `%s` | %s | %s | %s |" % (m.name, m.kind, m.title,
                                             status(m.name).replace("|", "\\|")))
    L.append("")

    # ---- Table 1
    L.append("## Table 1: autonomous MPPI, six-waypoint loop (course `loop6`)")
    L.append("")
    L.append("| method | runs | loops | top speed | average speed | average bumpiness | max sliding | max roll | max sliding over seeds | max roll over seeds | rollovers | resets | paper (top / avg / bump / slide / roll) |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in methods.TABLE1:
        a = agg.get(name)
        pr = metrics.paper_row(name)
        paper = "%.2f / %.2f ± %.2f / %.3f / %.2f / %.2f" % (
            pr["top_speed_mps"], pr["avg_speed_mps"], pr["avg_speed_std_mps"], pr["avg_bumpiness"],
            pr["max_sliding_mps"], pr["max_roll"])
        if a is None:
            L.append("| %s | 0 | | not run | | | | | | | | | %s |" % (name, paper))
            continue
        L.append("| %s | %d | %d | %.2f | %s | %s | %.2f | %.1f | %.2f–%.2f | %.1f–%.1f | %d | %d | %s |" % (
            name, a["runs"], a["loops"], a["top_speed_mps"], pm(a["avg_speed_mps"], a["avg_speed_std_mps"]),
            pm(a["avg_bumpiness"], a["avg_bumpiness_std"], "%.1f"), a["max_sliding_mps"], a["max_roll"],
            a["max_sliding_seeds"][0], a["max_sliding_seeds"][1], a["max_roll_seeds"][0],
            a["max_roll_seeds"][1], a["rollovers"], a["resets"], paper))
    L.append("")
    L.append("### The paper's summary figure (against vanilla 4.8 m/s MPPI)")
    L.append("")
    L.append("| method | instability reduction | avg bumpiness | max sliding | max roll | average speed | speed loss |")
    L.append("|---|---|---|---|---|---|---|")
    L.append("| paper: 4.8 m/s MPPI + CAHSOR | %s | %s | %s | %s | %.2f vs %.2f m/s | %.1f %% |" % (
        pct(PAPER["instability_reduction"]), pct(PAPER["avg_bumpiness"]), pct(PAPER["max_sliding"]),
        pct(PAPER["max_roll"]), PAPER["speed_cahsor"], PAPER["speed_vanilla"], 100 * PAPER["speed_loss"]))
    van = agg.get(methods.VANILLA)
    summary = {}
    for name in methods.TABLE1:
        if name == methods.VANILLA:
            continue
        a = agg.get(name)
        if a is None or van is None:
            L.append("| %s | n/a (%s) | | | | | |" % (name, "not run" if a is None else
                                                      "vanilla 4.8 m/s MPPI not run"))
            continue
        s = metrics.paper_summary(a, van)
        summary[name] = s
        L.append("| %s | %s | %s | %s | %s | %.2f vs %.2f m/s | %s |" % (
            name, pct(s["instability_reduction"]), pct(s["parts"]["avg_bumpiness"]),
            pct(s["parts"]["max_sliding"]), pct(s["parts"]["max_roll"]), a["avg_speed_mps"],
            van["avg_speed_mps"], pct(s["speed_loss"])))
    L.append("")
    s = summary.get("mppi-4.8-cahsor")
    if s and s["instability_reduction"] is not None:
        met = s["instability_reduction"] >= 0.70 and s["speed_loss"] <= 0.05
        L.append("Goal (%s): **%s** (%s at %s)." % (GOAL, "met" if met else "not met",
                                                    pct(s["instability_reduction"]), pct(s["speed_loss"])))
    else:
        L.append("Goal (%s): **n/a**: 4.8 m/s MPPI + CAHSOR and vanilla 4.8 m/s MPPI have not both "
                 "run (see the methods table for why)." % GOAL)
    L.append("")
    L.append("Percentiles (every sample of every loop):")
    L.append("")
    L.append("| method | speed p95 | sliding p95 / p99 | roll p95 / p99 | bumpiness p95 / p99 | lap times [s] |")
    L.append("|---|---|---|---|---|---|")
    for name in methods.TABLE1 + [n + "@heldout-terrain" for n in methods.TABLE1]:
        a = agg.get(name)
        if a is None:
            continue
        L.append("| %s | %.2f | %.2f / %.2f | %.1f / %.1f | %.1f / %.1f | %s |" % (
            name, a["speed"]["p95"], a["sliding"]["p95"], a["sliding"]["p99"], a["roll"]["p95"],
            a["roll"]["p99"], a["bumpiness"]["p95"], a["bumpiness"]["p99"],
            ", ".join("%.1f" % x for x in a["lap_times_s"]) or "-"))
    L.append("")
    L.append("Held-out terrain types (each method on one world's own loop, which has a waypoint "
             "on gravel and one on mud): see the per-terrain table, rows `@heldout-terrain`.")
    L.append("")

    # ---- shared control
    L.append("## Shared control: the scripted aggressive human (full throttle, sharp turns)")
    L.append("")
    L.append("The human drives each world's own waypoint loop at full stick (4.8 m/s asked, "
             "twice the pursuit gain); the daemon arbitrates it. |u − u_H| is over the engaged "
             "control ticks, between the command sent in 0x111 and the human's; an intervention "
             "is a change of more than %.2f m/s or %.2f rad lasting %.1f s or more. Engaged: the share of the "
             "run the supervisor was active or degraded; supervisor changes count every state "
             "change (the deadman re-presses after a stop, and the stops a late frame on the "
             "loaded machine causes)." % (
                 metrics.INTERVENE_SPEED_MPS, metrics.INTERVENE_STEER_RAD, metrics.INTERVENE_MIN_S))
    L.append("")
    L.append("| method | runs | loops | top speed | average speed | average bumpiness | max sliding | max roll | sliding p95 | roll p95 | rollovers | interventions (/min) | mean \\|v − v_H\\| | mean \\|δ − δ_H\\| | binding constraint (share) | filter outcome (share) | envelope clamps (share of ticks) | engaged / supervisor changes |")
    L.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name in methods.SHARED:
        a = agg.get(name)
        if a is None:
            L.append("| %s | 0 | | not run | | | | | | | | | | | | | | |" % name)
            continue
        iv = a.get("interventions", {})
        bs = a.get("binding_share")
        fo = a.get("filter_outcome_share")
        L.append("| %s | %d | %d | %.2f | %s | %s | %.2f | %.1f | %.2f | %.1f | %d | %d (%s) | %s m/s | %s rad | %s | %s | %s | %s / %d |" % (
            name, a["runs"], a["loops"], a["top_speed_mps"], pm(a["avg_speed_mps"], a["avg_speed_std_mps"]),
            pm(a["avg_bumpiness"], a["avg_bumpiness_std"], "%.1f"), a["max_sliding_mps"], a["max_roll"],
            a["sliding"]["p95"], a["roll"]["p95"], a["rollovers"], iv.get("count", 0),
            f(iv.get("per_minute"), "%.1f"), f(iv.get("mean_abs_du_speed_mps")),
            f(iv.get("mean_abs_du_steer_rad"), "%.3f"),
            ", ".join("%s %.0f %%" % (k, 100 * v) for k, v in bs.items()) if bs else "n/a (no CAHSOR_FILTER)",
            ", ".join("%s %.0f %%" % (k, 100 * v) for k, v in fo.items()) if fo else "n/a",
            ", ".join("%s %.0f %%" % (k, 100 * v) for k, v in a.get("envelope_clamp_share", {}).items() if v),
            pct(a.get("engaged_share")), a.get("supervisor_changes", 0)))
    L.append("")

    # ---- per terrain
    L.append("## Per terrain (under the vehicle, from the truth channel)")
    L.append("")
    L.append("| method | terrain | seconds | mean speed | sliding max / p95 | roll max / p95 | bumpiness mean / p95 |")
    L.append("|---|---|---|---|---|---|---|")
    for name in methods.TABLE1 + [n + "@heldout-terrain" for n in methods.TABLE1] + methods.SHARED:
        a = agg.get(name)
        if a is None:
            continue
        for t, e in a["per_terrain"].items():
            L.append("| %s | %s | %.0f | %.2f | %.2f / %.2f | %.1f / %.1f | %.1f / %.1f |" % (
                name, t, e["seconds"], e["mean_speed_mps"], e["sliding"]["max"], e["sliding"]["p95"],
                e["roll"]["max"], e["roll"]["p95"], e["bumpiness"]["mean"], e["bumpiness"]["p95"]))
    L.append("")

    # ---- plots
    L.append("## Plots")
    L.append("")
    from .worlds import load_world
    sim = os.path.join(build, "tools", "sim", "hunter-sim")
    for kind, names in (("table1", methods.TABLE1), ("shared", methods.SHARED)):
        have = [n for n in names if n in agg]
        if not have:
            L.append("- %s: no method ran." % kind)
            continue
        panels, runs = [], []
        for n in have:
            r0 = [r for r in by[n] if r["status"] == "done"][0]
            sp = r0["spec"]
            w = None
            try:
                w = load_world(sim, sp["world_set"], sp["seed"], os.path.join(out, "worlds"))
            except (ValueError, OSError):
                pass
            s0 = plots.load_series(os.path.join(r0["_dir"], "series.npz"))
            panels.append(("%s (%s %d)" % (n, sp["world_set"], sp["seed"]), s0,
                           sp["course"]["waypoints"], w))
            runs.append(("%s (%s %d)" % (n, sp["world_set"], sp["seed"]), s0))
        p = os.path.join(fig_dir, "paths_%s.png" % kind)
        plots.paths_figure(p, panels, None)
        rows = {
            "top speed [m/s]": [(agg[n]["top_speed_mps"], None) for n in have],
            "average speed [m/s]": [(agg[n]["avg_speed_mps"], agg[n]["avg_speed_std_mps"]) for n in have],
            "average bumpiness [m/s³]": [(agg[n]["avg_bumpiness"], agg[n]["avg_bumpiness_std"]) for n in have],
            "max sliding [m/s]": [(agg[n]["max_sliding_mps"], agg[n]["max_sliding_seed_std"]) for n in have],
            "max roll [rad/s²]": [(agg[n]["max_roll"], agg[n]["max_roll_seed_std"]) for n in have],
        }
        pb = os.path.join(fig_dir, "metrics_%s.png" % kind)
        plots.bars(pb, ["%s (%d run%s)" % (n, agg[n]["runs"], "" if agg[n]["runs"] == 1 else "s")
                        for n in have], rows,
                   "error bars: std over loops (averages), over worlds (maxima); compare methods "
                   "on the same worlds only")
        ps = os.path.join(fig_dir, "speed_%s.png" % kind)
        plots.speed_profiles(ps, runs, "speed profiles (first world of each method)")
        pbind = os.path.join(fig_dir, "binding_%s.png" % kind)
        plots.binding_over_time(pbind, runs, "the binding constraint over time")
        for title, path in (("paths coloured by speed over the terrain map", p),
                            ("metrics", pb), ("speed profiles", ps),
                            ("binding constraint over time", pbind)):
            L.append("%s, %s:" % ("Table 1" if kind == "table1" else "shared control", title))
            L.append("")
            L.append("![%s](%s)" % (title, os.path.relpath(path, os.path.dirname(results_md))))
            L.append("")
    L += run_health(rs)
    disc = os.path.join(os.path.dirname(results_md), "RESULTS.discussion.md")
    L.append("## Discussion")
    L.append("")
    L.append("See [RESULTS.discussion.md](RESULTS.discussion.md) (written by hand for the run it "
             "names; the tables above are regenerated)." if os.path.isfile(disc) else
             "No discussion written for this run.")
    L.append("")
    with open(results_md, "w") as fh:
        fh.write("\n".join(L))
    with open(os.path.join(fig_dir, "results.json"), "w") as fh:
        json.dump({"aggregate": agg, "summary": summary,
                   "runs": [{k: v for k, v in r.items() if k != "_dir"} for r in rs]},
                  fh, indent=1, default=float)
    import csv
    with open(os.path.join(fig_dir, "results.csv"), "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["key", "method", "status", "world_set", "seed", "course", "loops",
                    "top_speed_mps", "avg_speed_mps", "avg_speed_std_mps", "avg_bumpiness",
                    "max_sliding_mps", "max_roll", "sliding_p95", "sliding_p99", "roll_p95",
                    "roll_p99", "bumpiness_p95", "bumpiness_p99", "rollovers", "resets",
                    "interventions", "mean_abs_du_speed_mps", "mean_abs_du_steer_rad", "wall_s", "why"])
        for r in rs:
            if r["status"] != "done":
                w.writerow([r["key"], r["method"], r["status"]] + [""] * 22 + [r.get("why", "")[:300]])
                continue
            t1, sp, iv = r["table1"], r["spec"], r.get("daemon", {}).get("interventions", {})
            w.writerow([r["key"], r["method"], r["status"], sp["world_set"], sp["seed"],
                        sp["course"]["name"], r["loops_completed"], t1["top_speed_mps"],
                        t1["avg_speed_mps"], t1["avg_speed_std_mps"], t1["avg_bumpiness"],
                        t1["max_sliding_mps"], t1["max_roll"], t1["sliding"]["p95"],
                        t1["sliding"]["p99"], t1["roll"]["p95"], t1["roll"]["p99"],
                        t1["bumpiness"]["p95"], t1["bumpiness"]["p99"], r["rollovers"],
                        r["resets"], iv.get("count"), iv.get("mean_abs_du_speed_mps"),
                        iv.get("mean_abs_du_steer_rad"), r.get("wall_s"), ""])
    print("report: %s (%d runs; plots, results.json, results.csv in %s)" % (
        results_md, len(rs), os.path.relpath(fig_dir, ROOT)))
