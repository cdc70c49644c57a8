#!/usr/bin/python3
"""Summary and plots of one tools/run-demo session (cahsord in shared control on hunter-sim).

  tools/demo/summary.py --run out/demo/envelope/run --decoder build/demo/daemon/cahsor-lcm-decode \
      --out out/demo/envelope [--label envelope] [--course config/sim/course_loop.yaml]
      [--no-plots] [--wall-s S]

Reads what tools/demo/session.sh left in --run:
  telemetry.lcmlog   lcm-logger recording of every CAHSOR_ channel, read with cahsor-lcm-decode
                     (Debian has no python3-lcm): CAHSOR_CMD (human -> envelope -> 0x111 with
                     clamp reasons), CAHSOR_SUPERVISOR, CAHSOR_HEALTH, CAHSOR_CAN_TX
  sim.csv            hunter-sim's ground truth every 20 ms with the paper's metrics per terrain
  hunter-sim.log     the simulator's closing line (real-time factor, CAN frames received)
The two time bases meet at the RC channel: hunter-sim sends 0x241 every 20 ms from its t = 0 and
the daemon, started first, numbers each one (CAHSOR_HUMAN_CMD seq), so the simulator's t = 0 on
lcm-logger's wall clock is the first such event's time minus seq x 20 ms.
Writes into --out: summary.txt, summary.json and (unless --no-plots) path.png, speed.png and
metrics.png (tools/sim/run_course.py's plots, reused as they are), commands.png (human vs
commanded speed and steering, supervisor state) and summary.csv (run_course.py's per-terrain
table). Prints summary.txt.
"""
import argparse
import contextlib
import importlib.util
import io
import json
import os
import re
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
STATE_NAMES = {0: "boot", 1: "waiting_for_sensors", 2: "ready", 3: "active", 4: "degraded",
               5: "controlled_stop", 6: "fault"}
CLAMP_NAMES = {1: "speed", 2: "speed_cap", 3: "accel", 4: "jerk", 5: "steer", 6: "steer_rate",
               7: "not_finite"}
# The simulator drops the vehicle onto the ground at t = 0; the first samples carry that landing
# (hundreds of m/s^3 of jerk), which is the spawn, not the drive.
SETTLE_S = 1.0
RC_PERIOD_S = 0.02  # hunter-sim's 0x241 period


def load_run_course():
    """tools/sim/run_course.py (the simulation engineer's plots and CSV reader), as a module."""
    path = os.path.join(ROOT, "tools", "sim", "run_course.py")
    spec = importlib.util.spec_from_file_location("run_course", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def kv(line):
    """key=value pairs of one cahsor-lcm-decode line (values up to the next space)."""
    return dict(re.findall(r"(\w+)=([^\s\[]+)", line))


def bracket(line, key):
    m = re.search(key + r"=\[(.*?)\](?= \w+=|$)", line)
    return m.group(1) if m else ""


def decode_log(decoder, log):
    """Every event of the channels the summary needs: {channel: [(wall_s, rest_of_line)]}."""
    want = {"CAHSOR_CMD", "CAHSOR_SUPERVISOR", "CAHSOR_HEALTH", "CAHSOR_CAN_TX",
            "CAHSOR_HUMAN_CMD", "CAHSOR_VEHICLE_STATE"}
    out = {c: [] for c in want}
    p = subprocess.run([decoder, log], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit("summary: %s %s failed (%d): %s" % (decoder, log, p.returncode, p.stderr.strip()))
    for line in p.stdout.splitlines():
        parts = line.split(" ", 2)
        if len(parts) == 3 and parts[1] in want:
            out[parts[1]].append((int(parts[0]) * 1e-6, parts[2]))
    return out


def parse_cmd(events):
    rows = []
    for t, s in events:
        d = kv(s)
        hs, hst = d["human"].split("/")
        os_, ost = d["out"].split("/")
        codes = [int(r.split(" ", 1)[0]) for r in bracket(s, "clamps").split("; ") if r]
        rows.append((t, int(d["tick"]), int(d["state"]), float(hs), float(hst), float(os_),
                     float(ost), int(d["sent"]), float(d["cap"]), codes))
    return rows


def parse_supervisor(events):
    changes, states_seen = [], set()
    last = None
    for t, s in events:
        d = kv(s)
        st = int(d["state"])
        states_seen.add(st)
        if last is not None and st != last:
            why = bracket(s, "reason")
            why = why.split(" ", 1)[1] if " " in why else why
            changes.append({"wall_s": t, "from": STATE_NAMES.get(last, str(last)),
                            "to": STATE_NAMES.get(st, str(st)), "reason": why})
        last = st
    return changes, states_seen


def parse_health(events):
    reports = []
    for t, s in events:
        head, *threads = s.split(" | ")
        d = kv(head)
        th = {}
        for part in threads:
            if part.startswith("q:"):
                continue
            name = part.split(" ", 1)[0].rstrip("*")
            th[name] = {k: float(v.rstrip("us")) for k, v in kv(part).items()}
        reports.append({"wall_s": t, "watchdog_ok": int(d["watchdog_ok"]),
                        "pings": int(d["pings"]), "threads": th})
    return reports


def filter_names(log):
    """The CommandFilter names of the run's control ticks (filtered_command_t.filter_name, which
    cahsor-lcm-decode does not print), read with tools/experiments' LCM reader."""
    sys.path.insert(0, os.path.join(ROOT, "tools", "experiments"))
    from cahsor_exp import lcmlog
    return sorted({m.filter_name for _, m in lcmlog.read(log, ["CAHSOR_CMD"])["CAHSOR_CMD"]})


def distance(d):
    dx, dy = np.diff(d["x"]), np.diff(d["y"])
    step = np.hypot(dx, dy)
    return float(step[(d["reset"][1:] < 0.5) & (step < 1.0)].sum())  # resets teleport the vehicle


def fmt_table(rows, header):
    widths = [max(len(str(r[i])) for r in rows + [header]) for i in range(len(header))]
    line = lambda r: "  ".join(str(v).rjust(w) for v, w in zip(r, widths))  # noqa: E731
    return "\n".join([line(header)] + [line(r) for r in rows])


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True)
    ap.add_argument("--decoder", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--course", default=os.path.join(ROOT, "config", "sim", "course_loop.yaml"),
                    help="the course file whose map the path plot shows")
    ap.add_argument("--label", default="envelope", help="which arm of the demo (titles)")
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--wall-s", type=float, help="wall time of the whole demo so far (printed)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rc = load_run_course()

    d = rc.load_csv(os.path.join(a.run, "sim.csv"))
    ev = decode_log(a.decoder, os.path.join(a.run, "telemetry.lcmlog"))
    human = [(w, kv(x)) for w, x in ev["CAHSOR_HUMAN_CMD"]]
    if not human:
        sys.exit("summary: no CAHSOR_HUMAN_CMD in the log: the daemon never heard the RC (0x241)")
    t0_wall = human[0][0] - int(human[0][1]["seq"]) * RC_PERIOD_S  # the simulator's t = 0
    cmd = parse_cmd(ev["CAHSOR_CMD"])
    filters = filter_names(os.path.join(a.run, "telemetry.lcmlog"))
    changes, states_seen = parse_supervisor(ev["CAHSOR_SUPERVISOR"])
    health = parse_health(ev["CAHSOR_HEALTH"])
    sim_line = open(os.path.join(a.run, "hunter-sim.log")).read().strip().splitlines()
    sim_line = sim_line[-1] if sim_line else ""

    # ---- driving, from the simulator's ground truth
    t = d["t"]
    end_s = float(t[-1])
    # Control ticks of the run (after it the daemon is stopped under control while the simulator
    # keeps the vehicle answering, unrecorded: hunter-sim --linger).
    cmd = [r for r in cmd if r[0] - t0_wall <= end_s]
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.02
    speed = np.abs(d["speed"])
    settled = t >= SETTLE_S
    per_terrain = {}
    for typ in rc.TERRAIN_COLORS:
        m = (d["terrain"] == typ) & settled
        if not m.any():
            continue
        e = {"seconds": round(float(m.sum() * dt), 2),
             "mean_speed_mps": round(float(speed[m].mean()), 3),
             "top_speed_mps": round(float(speed[m].max()), 3)}
        for k, name in (("sliding", "sliding_mps"), ("roll_metric", "roll_radps2"),
                        ("bumpiness", "bumpiness_mps3")):
            e[name] = {"max": round(float(d[k][m].max()), 3), "mean": round(float(d[k][m].mean()), 3)}
        per_terrain[typ] = e

    # ---- the daemon: commands, clamps, states, CAN rate, health
    cmd_t = np.array([r[0] - t0_wall for r in cmd])
    sent = np.array([r[7] for r in cmd], dtype=bool)
    states = np.array([r[2] for r in cmd])
    clamp_counts = {}
    for r in cmd:
        for c in r[9]:
            n = CLAMP_NAMES.get(c, str(c))
            clamp_counts[n] = clamp_counts.get(n, 0) + 1
    engaged = np.isin(states, (3, 4))
    # 0x111 while the simulator ran.
    tx_111 = [w for w, x in ev["CAHSOR_CAN_TX"] for _ in range(x.count(" 111#"))
              if w - t0_wall <= end_s]
    span_111 = (tx_111[-1] - tx_111[0]) if len(tx_111) > 1 else 0.0
    gaps = np.diff(np.array(tx_111)) * 1e3 if len(tx_111) > 1 else np.zeros(1)
    m_rx = re.search(r"can rx (\d+)", sim_line)
    sim_can_rx = int(m_rx.group(1)) if m_rx else -1
    # The operator's deadman (SWA), as the daemon received it: each run of engage = 0 is a release.
    eng = np.array([int(h["engage"]) for _, h in human])
    eng_t = np.array([w - t0_wall for w, _ in human])
    releases = eng_t[np.flatnonzero((eng[1:] == 0) & (eng[:-1] == 1)) + 1].tolist()
    if len(eng) and eng[0] == 0:
        releases.insert(0, float(eng_t[0]))
    threads = {}
    # Reports of the drive only: the daemon starts before the simulator (its sensor threads
    # retry the absent ptys then) and outlives it.
    drive_health = [h for h in health if SETTLE_S <= h["wall_s"] - t0_wall <= end_s]
    for h in drive_health:
        for name, st in h["threads"].items():
            e = threads.setdefault(name, {"min_rate_hz": 1e9, "max_rate_hz": 0.0, "overruns": 0,
                                          "max_late_ms": 0.0, "allocations": 0})
            e["min_rate_hz"] = round(min(e["min_rate_hz"], st["rate"]), 1)
            e["max_rate_hz"] = round(max(e["max_rate_hz"], st["rate"]), 1)
            # overruns is a counter since start: the drive's are the last minus the first
            e.setdefault("_overruns0", st["overruns"])
            e["overruns"] = int(st["overruns"] - e["_overruns0"])
            e["max_late_ms"] = round(max(e["max_late_ms"], st["late_max"] / 1000.0), 2)
            e["allocations"] = int(max(e["allocations"], st["allocs"]))
            e["started"] = bool(st.get("started", 1))  # a slot the profile leaves off
    wd = [h["watchdog_ok"] for h in drive_health]
    for e in threads.values():
        del e["_overruns0"]
    changes_rel = [dict(c, t_s=round(c["wall_s"] - t0_wall, 3)) for c in changes]
    for c in changes_rel:
        del c["wall_s"]
    # After the run the daemon is told to stop (the simulator keeps the vehicle answering until
    # it has): those changes are the session ending, not the drive.
    teardown = [c for c in changes_rel if c["t_s"] > end_s]
    changes_rel = [c for c in changes_rel if c["t_s"] <= end_s]
    transitions = {}
    for c in changes_rel:
        k = c["from"] + " -> " + c["to"]
        transitions[k] = transitions.get(k, 0) + 1
    hum = np.array([r[3] for r in cmd])
    out = np.array([r[5] for r in cmd])

    s = {
        "what": "cahsord in shared control on hunter-sim (MuJoCo HIL, real time): the scripted "
                "aggressive human drives through the RC channel (CAN 0x241); the daemon arbitrates "
                "it through its CommandFilter and the supervisor envelope and writes 0x111 over "
                "the UDP CAN backend.",
        "note": ("The daemon's CommandFilter in this run: %s (CAHSOR_CMD filter_name); the "
                 "supervisor's envelope (speed/steer/accel/jerk/steer-rate limits) follows it."
                 % (", ".join(filters) or "none logged")),
        "filter": ", ".join(filters),
        "label": a.label,
        "simulator": sim_line,
        "duration_s": round(float(t[-1]), 2),
        "distance_m": round(distance(d), 1),
        "top_speed_mps": round(float(speed[settled].max()), 3),
        "mean_speed_mps": round(float(speed[settled].mean()), 3),
        "resets": int(d["reset"].sum()),
        "time_per_terrain_s": {k: v["seconds"] for k, v in per_terrain.items()},
        "metrics_per_terrain": per_terrain,
        "metrics_window": "simulated t >= %.1f s, the spawn landing excluded" % SETTLE_S,
        "control_ticks": len(cmd),
        "engaged_s": round(float(engaged.sum()) * 0.02, 2),
        "human_mean_speed_engaged_mps": round(float(hum[engaged].mean()), 3) if engaged.any() else 0,
        "out_mean_speed_engaged_mps": round(float(out[engaged].mean()), 3) if engaged.any() else 0,
        "clamps_by_reason": dict(sorted(clamp_counts.items(), key=lambda kvp: -kvp[1])),
        "ticks_with_a_clamp": int(sum(1 for r in cmd if r[9])),
        "supervisor": {"reached_active": 3 in states_seen,
                       "states_seen": sorted(STATE_NAMES[x] for x in states_seen),
                       "changes": len(changes_rel), "by_transition": transitions,
                       "timeline": changes_rel, "after_the_run": teardown},
        "can_0x111": {"frames_logged": len(tx_111),
                      "rate_hz_logged": round((len(tx_111) - 1) / span_111, 2) if span_111 else 0,
                      "gap_ms_logged": {"p50": round(float(np.percentile(gaps, 50)), 1),
                                        "p99": round(float(np.percentile(gaps, 99)), 1),
                                        "max": round(float(gaps.max()), 1)},
                      "ticks_with_frame": int(sent.sum()),
                      "frames_received_by_simulator": sim_can_rx},
        "watchdog": {"health_reports": len(wd), "ok_reports": int(sum(wd)),
                     "threads": threads},
        "deadman_releases_s": [round(x, 2) for x in releases],
        "engagements": sum(1 for c in changes_rel if c["reason"].startswith("engaged")),
    }
    if a.wall_s is not None:
        s["demo_wall_s"] = round(a.wall_s, 1)

    # ---- text
    L = []
    L.append("cahsord demo (%s): shared control on the simulated Hunter SE (hunter-sim, real "
             "time)" % a.label)
    L.append("NOTE: " + s["note"])
    L.append("")
    L.append("simulator: " + sim_line)
    L.append("duration %.1f s simulated, distance %.1f m, speed top %.2f / mean %.2f m/s, "
             "rollover resets %d" % (s["duration_s"], s["distance_m"], s["top_speed_mps"],
                                     s["mean_speed_mps"], s["resets"]))
    L.append("engaged (active/degraded) %.1f s; while engaged the human asked %.2f m/s on average, "
             "the envelope let out %.2f m/s" % (s["engaged_s"], s["human_mean_speed_engaged_mps"],
                                               s["out_mean_speed_engaged_mps"]))
    L.append("")
    L.append("per terrain (%s): sliding = |lateral ground velocity| [m/s], roll = |d omega_x/dt| "
             "avg 0.1 s [rad/s^2], bumpiness = |d a_z/dt| avg 0.1 s [m/s^3]" % s["metrics_window"])
    rows = [[k, v["seconds"], v["mean_speed_mps"], v["top_speed_mps"],
             "%.3f/%.3f" % (v["sliding_mps"]["max"], v["sliding_mps"]["mean"]),
             "%.2f/%.2f" % (v["roll_radps2"]["max"], v["roll_radps2"]["mean"]),
             "%.1f/%.1f" % (v["bumpiness_mps3"]["max"], v["bumpiness_mps3"]["mean"])]
            for k, v in per_terrain.items()]
    L.append(fmt_table(rows, ["terrain", "s", "mean v", "top v", "sliding max/mean",
                              "roll max/mean", "bumpiness max/mean"]))
    L.append("")
    L.append("clamps (%d of %d ticks had one): " % (s["ticks_with_a_clamp"], len(cmd)) +
             (", ".join("%s %d" % kvp for kvp in s["clamps_by_reason"].items()) or "none"))
    sup = s["supervisor"]
    L.append("supervisor: reached active: %s; %d state changes: %s" % (
        "yes" if sup["reached_active"] else "NO", sup["changes"],
        ", ".join("%s x%d" % kvp for kvp in sup["by_transition"].items())))
    reasons = {}
    for c in changes_rel:
        key = re.sub(r"(?<![\w.])-?\d+(?:\.\d+)?(?![\w.])", "N", c["reason"])  # group "stale: 51.5 ms > 50.0 ms" alike
        reasons[key] = reasons.get(key, 0) + 1
    L.append("  after the run (the session stops the daemon): " +
             ("; ".join("%s -> %s (%s)" % (c["from"], c["to"], c["reason"]) for c in teardown)
              or "nothing"))
    L.append("  reasons: " + "; ".join("%s x%d" % kvp for kvp in
                                       sorted(reasons.items(), key=lambda kvp: -kvp[1])))
    c = s["can_0x111"]
    g = c["gap_ms_logged"]
    L.append("0x111 during the run: %d frames in CAHSOR_CAN_TX at %.2f Hz (gaps as lcm-logger saw them: p50 %.1f "
             "ms, p99 %.1f ms, max %.1f ms); the simulator received %d frames from the daemon "
             "(0x111 + 0x421)" % (c["frames_logged"], c["rate_hz_logged"], g["p50"], g["p99"],
                                  g["max"], c["frames_received_by_simulator"]))
    w = s["watchdog"]
    L.append("watchdog: %d of %d health reports during the drive ok (WATCHDOG=1 sent for the "
             "period)" % (w["ok_reports"], w["health_reports"]))
    for name, e in w["threads"].items():
        if not e.get("started", True):
            L.append("  %-10s not started (its input is off in this profile)" % name)
            continue
        L.append("  %-10s rate %.1f..%.1f Hz, overruns %d, worst lateness %.2f ms, allocations "
                 "after start %s" % (name, e["min_rate_hz"], e["max_rate_hz"], e["overruns"],
                                     e["max_late_ms"],
                                     "not counted" if e["allocations"] < 0 else e["allocations"]))
    L.append("deadman (SWA) released by the scripted human at t = %s s; engagements %d" % (
        ", ".join("%.1f" % x for x in s["deadman_releases_s"]) or "never", s["engagements"]))
    if a.wall_s is not None:
        L.append("demo wall time so far: %.1f s" % a.wall_s)

    # ---- plots
    plots = []
    if not a.no_plots:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        with contextlib.redirect_stdout(io.StringIO()):
            rc.plot_run(d, a.course, a.out, "cahsord shared control (%s)" % a.label)
        plots += [os.path.join(a.out, p) for p in ("path.png", "speed.png", "metrics.png")]
        fig, axs = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
        for ax in axs:
            rc.shade_terrain(ax, d)
        axs[0].plot(cmd_t, hum, lw=0.8, label="human (RC 0x241)")
        axs[0].plot(cmd_t, out, lw=0.9, label="commanded (0x111)")
        axs[0].plot(t, d["speed"], "k", lw=0.5, alpha=0.6, label="vehicle (truth)")
        axs[0].set_ylabel("speed [m/s]")
        axs[0].legend(fontsize=7, loc="upper right")
        axs[1].plot(cmd_t, [r[4] for r in cmd], lw=0.8, label="human")
        axs[1].plot(cmd_t, [r[6] for r in cmd], lw=0.9, label="commanded")
        axs[1].set_ylabel("inner-wheel steer [rad]")
        axs[1].legend(fontsize=7, loc="upper right")
        axs[2].step(cmd_t, states, where="post", lw=0.9)
        axs[2].set_yticks(list(STATE_NAMES))
        axs[2].set_yticklabels(list(STATE_NAMES.values()), fontsize=7)
        for x in releases:
            axs[2].axvline(x, color="r", lw=0.6, ls=":")
        axs[2].set_ylabel("supervisor")
        axs[2].set_xlabel("simulated time [s] (dotted: the human releases the deadman SWA)")
        axs[0].set_title("cahsord shared control (%s): human vs commanded (background: terrain)"
                         % a.label)
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, "commands.png"), dpi=120)
        plt.close(fig)
        plots.append(os.path.join(a.out, "commands.png"))
        rel = [os.path.relpath(p) for p in plots]
        L.append("plots: " + " ".join(r if not r.startswith("..") else p for r, p in zip(rel, plots)))
    s["plots"] = [os.path.basename(p) for p in plots]

    text = "\n".join(L) + "\n"
    with open(os.path.join(a.out, "summary.txt"), "w") as f:
        f.write(text)
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(s, f, indent=1)
    print(text, end="")


if __name__ == "__main__":
    main()
