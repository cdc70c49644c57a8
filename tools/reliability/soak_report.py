#!/usr/bin/python3
"""Figures, pass/fail and plots of one tools/soak run.

    soak_report.py --run out/soak/run --decoder build/release/daemon/cahsor-lcm-decode \
        --out out/soak [--warmup-s 120] [--no-plots]

Reads what tools/reliability/soak_session.sh left in --run: proc.csv (the daemon's VmRSS, fds,
threads, CPU time every few seconds), soak.lcmlog (CAHSOR_HEALTH at 1 Hz and CAHSOR_SUPERVISOR,
read with cahsor-lcm-decode: Debian has no python3-lcm), notify.csv (every sd_notify message with
its arrival time), cahsord.log, hunter-sim.log, exit_status.json. Writes into --out: proc.csv and
health.csv (one row per health report and thread), summary.txt, summary.json and the plots
rss.png, fds.png, rates.png, allocations.png, watchdog.png, lateness.png. Prints summary.txt;
exit status 1 when a criterion fails.

Criteria, on the steady part (after --warmup-s from the first sample), and why these thresholds:
  RSS flat: least-squares slope of VmRSS below 1 MiB/h. One leaked allocation per control tick
    (50 Hz, >= 32 B with malloc's header) grows 5.5 MiB/h, one 1 KiB message leaked per health
    report 3.5 MiB/h; both fail with margin, while a process that allocates nothing steady moves
    by whole pages only when an allocator arena grows or trims.
  fds flat: the descriptor count never changes: no reconnection happens in a clean run, so any
    change is a leak or a reopen that should not be there.
  no allocations in hot threads: 0 in every report for the critical threads (control, can_rx,
    imu, gps: they gate the watchdog) and perception (the per-frame path).
  no rate drift: the fitted change of a loop's rate over the steady part, relative to its mean,
    within 1 % for the control loop (absolute deadlines: it loses ticks only by overrunning) and
    5 % for supervisor and telemetry (a fixed sleep after each iteration's work: their rate falls
    if the work per iteration grows, but the machine's other load moves it too). The other threads
    loop per input (CAN frames, serial chunks, camera frames): their rates follow the simulator's
    streams and are reported, not judged.
  no watchdog miss: every health report after the first (and before STOPPING=1) says WATCHDOG=1
    was sent in its period, the ping count rises in each, and no gap between two WATCHDOG=1 messages at the notify socket
    reaches the unit's WatchdogSec (2 s), after which systemd would have killed the daemon.
"""
import argparse
import csv
import json
import os
import re
import subprocess
import sys

import numpy as np

HOT_THREADS = ("control", "can_rx", "imu", "gps", "perception")
RSS_SLOPE_LIMIT_KIB_H = 1024.0
RATE_DRIFT_LIMITS = {"control": 0.01, "supervisor": 0.05, "telemetry": 0.05}
WATCHDOG_SEC = 2.0
STATE_NAMES = {0: "boot", 1: "waiting_for_sensors", 2: "ready", 3: "active", 4: "degraded",
               5: "controlled_stop", 6: "fault"}


def read_proc(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]} if rows else {}


THREAD_RE = re.compile(r"(\w+)(\*?) rate=([\d.]+) loops=(-?\d+) overruns=(-?\d+) "
                       r"late_max=(-?\d+)us allocs=(-?\d+) started=(\d)")


def read_log(decoder, path):
    """Health reports and supervisor transitions from the lcm-logger recording."""
    out = subprocess.run([decoder, path], capture_output=True, text=True, check=False).stdout
    health, transitions = [], []
    for line in out.splitlines():
        parts = line.split(" ", 2)
        if len(parts) < 3:
            continue
        t = int(parts[0]) / 1e6  # lcm-logger's wall-clock microseconds
        if parts[1] == "CAHSOR_HEALTH":
            ok = re.search(r"watchdog_ok=(\d+) pings=(\d+)", parts[2])
            threads = {}
            for m in THREAD_RE.finditer(parts[2]):
                threads[m.group(1)] = {
                    "critical": m.group(2) == "*", "rate": float(m.group(3)),
                    "loops": int(m.group(4)), "overruns": int(m.group(5)),
                    "late_max_us": int(m.group(6)), "allocs": int(m.group(7)),
                    "started": m.group(8) == "1"}
            drops = sum(int(d) for d in re.findall(r"drop=(\d+)", parts[2]))
            health.append({"t": t, "watchdog_ok": ok.group(1) == "1", "pings": int(ok.group(2)),
                           "threads": threads, "queue_drops": drops})
        elif parts[1] == "CAHSOR_SUPERVISOR":
            st = re.search(r"state=(\d+) prev=(\d+)", parts[2])
            rs = re.search(r"reason=\[(\d+) ([^\]]*)\]", parts[2])
            if st and rs and rs.group(1) != "0":
                transitions.append({"t": t, "state": int(st.group(1)), "code": int(rs.group(1)),
                                    "text": rs.group(2)})
    return health, transitions


def read_notify(path):
    """WATCHDOG=1 arrivals as (wall-clock s, monotonic s), and the other messages. A recording
    without the monotonic column (before it was written) gives the wall clock for both."""
    pings, other = [], []
    if not os.path.exists(path):
        return pings, other
    with open(path) as f:
        for r in csv.DictReader(f):
            t = float(r["t_s"])
            if r["message"] == "WATCHDOG=1":
                pings.append((t, float(r.get("mono_s") or t)))
            else:
                other.append((t, r["message"]))
    return pings, other


def slope_per_h(t, y):
    if len(t) < 3 or np.ptp(t) <= 0:
        return float("nan")
    return float(np.polyfit(t, y, 1)[0] * 3600.0)


def check(results, name, ok, figure):
    results.append({"criterion": name, "pass": bool(ok), "figure": figure})


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--run", required=True)
    ap.add_argument("--decoder", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--warmup-s", type=float, default=120.0)
    ap.add_argument("--no-plots", action="store_true")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    proc = read_proc(os.path.join(a.run, "proc.csv"))
    health, transitions = read_log(a.decoder, os.path.join(a.run, "soak.lcmlog"))
    ping_t, notify_other = read_notify(os.path.join(a.run, "notify.csv"))
    with open(os.path.join(a.run, "exit_status.json")) as f:
        exits = json.load(f)
    if not proc or not health:
        print("soak: no samples or no health reports in", a.run)
        return 1
    t0 = proc["t_s"][0]
    steady_from = t0 + a.warmup_s
    results, figures = [], {}

    # Memory and descriptors.
    s = proc["t_s"] >= steady_from
    ts, rss, fds = proc["t_s"][s], proc["rss_kib"][s], proc["fds"][s]
    rss_slope = slope_per_h(ts, rss)
    figures["duration_min"] = float((proc["t_s"][-1] - t0) / 60.0)
    figures["samples"] = int(len(proc["t_s"]))
    figures["rss_kib"] = {"first_steady": float(rss[0]), "last": float(rss[-1]),
                          "min": float(rss.min()), "max": float(rss.max()),
                          "hwm_end": float(proc["hwm_kib"][-1]), "slope_kib_per_h": rss_slope}
    figures["fds"] = {"min": int(fds.min()), "max": int(fds.max())}
    figures["threads"] = {"min": int(proc["threads"].min()), "max": int(proc["threads"].max())}
    cpu = np.diff(proc["cpu_s"]) / np.maximum(np.diff(proc["t_s"]), 1e-9)
    figures["cpu_percent_mean"] = float(100.0 * cpu.mean()) if len(cpu) else 0.0
    sim_cpu = np.diff(proc["sim_cpu_s"]) / np.maximum(np.diff(proc["t_s"]), 1e-9)
    figures["sim_cpu_percent_mean"] = float(100.0 * np.clip(sim_cpu, 0, None).mean()) if len(
        sim_cpu) else 0.0
    check(results, f"RSS flat (slope < {RSS_SLOPE_LIMIT_KIB_H:.0f} KiB/h)",
          abs(rss_slope) < RSS_SLOPE_LIMIT_KIB_H, f"{rss_slope:+.1f} KiB/h")
    check(results, "fds flat (no change after the warm-up)", fds.min() == fds.max(),
          f"{int(fds.min())}..{int(fds.max())}")

    # Health reports: allocations, rates, lateness, watchdog.
    names = sorted({n for h in health for n in h["threads"]})
    steady = [h for h in health if h["t"] >= steady_from]
    allocs = {n: max((h["threads"][n]["allocs"] for h in health if n in h["threads"]),
                     default=-1) for n in names}
    figures["allocations_max"] = allocs
    hot = [n for n in HOT_THREADS if n in names]
    bad = {n: allocs[n] for n in hot if allocs[n] != 0}
    check(results, "0 allocations in hot threads (" + " ".join(hot) + ")", not bad,
          "all 0" if not bad else json.dumps(bad))

    rate_fig, drifting = {}, {}
    for n in names:
        pts = [(h["t"], h["threads"][n]["rate"]) for h in steady
               if n in h["threads"] and h["threads"][n]["started"]]
        if len(pts) < 3:
            continue
        t = np.array([p[0] for p in pts])
        r = np.array([p[1] for p in pts])
        mean = float(r.mean())
        change = slope_per_h(t, r) * (t[-1] - t[0]) / 3600.0
        late = [h["threads"][n]["late_max_us"] for h in steady if n in h["threads"]]
        over = [h["threads"][n]["overruns"] for h in steady if n in h["threads"]]
        rate_fig[n] = {"mean_hz": mean, "min_hz": float(r.min()), "max_hz": float(r.max()),
                       "fitted_change_hz": float(change),
                       "late_max_us_p50": float(np.percentile(late, 50)),
                       "late_max_us_p99": float(np.percentile(late, 99)),
                       "late_max_us_max": int(max(late)), "overruns_end": int(over[-1])}
        limit = RATE_DRIFT_LIMITS.get(n)
        if limit is not None and abs(change) > limit * mean:
            drifting[n] = f"{change:+.3f} Hz of {mean:.2f}"
    figures["rates"] = rate_fig
    judged = ", ".join(f"{n} {100 * v:.0f} %" for n, v in RATE_DRIFT_LIMITS.items())
    check(results, f"no rate drift (fitted change within {judged} of the mean)", not drifting,
          "none" if not drifting else json.dumps(drifting))

    # From the second report (the first may come before the first ping) until the daemon says
    # STOPPING=1 (it stops pinging on purpose then).
    stopping = min([t for t, m in notify_other if m == "STOPPING=1"], default=float("inf"))
    judged = [h for h in health[1:] if h["t"] < stopping]
    not_ok = [h["t"] - t0 for h in judged if not h["watchdog_ok"]]
    not_rising = [judged[i]["t"] - t0 for i in range(1, len(judged))
                  if judged[i]["pings"] <= judged[i - 1]["pings"]]
    ping_t = [p for p in ping_t if p[0] < stopping]
    # On CLOCK_MONOTONIC, as systemd's watchdog measures them (soak_notify.py).
    mono = np.array([m for _, m in ping_t])
    gaps = np.diff(mono) if len(ping_t) > 1 else np.array([0.0])
    figures["watchdog"] = {"reports": len(health), "reports_judged": len(judged),
                           "reports_not_ok": len(not_ok),
                           "reports_pings_not_rising": len(not_rising),
                           "pings_at_socket": len(ping_t), "max_gap_s": float(gaps.max()),
                           "mean_gap_s": float(gaps.mean())}
    check(results, f"no watchdog miss (every report ok, pings rising, gaps < {WATCHDOG_SEC:.0f} s)",
          not not_ok and not not_rising and len(ping_t) > 1 and gaps.max() < WATCHDOG_SEC,
          f"{len(not_ok)} reports not ok, {len(not_rising)} not rising, max gap {gaps.max():.3f} s")
    figures["queue_drops_end"] = health[-1]["queue_drops"]
    figures["transitions"] = {}
    for tr in transitions:
        key = f"-> {STATE_NAMES.get(tr['state'], tr['state'])} ({tr['code']} {tr['text'][:40]})"
        figures["transitions"][key] = figures["transitions"].get(key, 0) + 1
    figures["exit"] = exits
    check(results, "daemon and simulator exit 0", exits.get("daemon_rc") == 0 and
          exits.get("sim_rc") == 0, json.dumps(exits))

    write_csvs(a, proc, health, names)
    if not a.no_plots:
        plot(a, proc, health, names, ping_t, t0, steady_from, rss_slope)
    text = summary_text(figures, results, a)
    with open(os.path.join(a.out, "summary.txt"), "w") as f:
        f.write(text)
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump({"figures": figures, "criteria": results}, f, indent=1)
    print(text, end="")
    return 0 if all(r["pass"] for r in results) else 1


def write_csvs(a, proc, health, names):
    with open(os.path.join(a.out, "proc.csv"), "w") as f:
        keys = list(proc)
        f.write(",".join(keys) + "\n")
        for i in range(len(proc["t_s"])):
            f.write(",".join(f"{proc[k][i]:.3f}" for k in keys) + "\n")
    with open(os.path.join(a.out, "health.csv"), "w") as f:
        f.write("t_s,watchdog_ok,pings,thread,rate_hz,loops,overruns,late_max_us,allocations\n")
        for h in health:
            for n in names:
                if n not in h["threads"]:
                    continue
                x = h["threads"][n]
                f.write(f"{h['t']:.3f},{int(h['watchdog_ok'])},{h['pings']},{n},{x['rate']},"
                        f"{x['loops']},{x['overruns']},{x['late_max_us']},{x['allocs']}\n")


def plot(a, proc, health, names, ping_t, t0, steady_from, rss_slope):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mins = (proc["t_s"] - t0) / 60.0
    hm = np.array([(h["t"] - t0) / 60.0 for h in health])

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(os.path.join(a.out, name), dpi=110)
        plt.close(fig)

    def warmup(ax):
        ax.axvspan(0, (steady_from - t0) / 60.0, color="0.9", label="warm-up")

    fig, ax = plt.subplots(figsize=(9, 4))
    warmup(ax)
    ax.plot(mins, proc["rss_kib"] / 1024.0, label="VmRSS")
    ax.plot(mins, proc["hwm_kib"] / 1024.0, "--", label="VmHWM")
    ax.set(xlabel="minutes", ylabel="MiB", title=f"cahsord memory (steady slope {rss_slope:+.1f} KiB/h)")
    ax.legend()
    save(fig, "rss.png")

    fig, ax = plt.subplots(figsize=(9, 3.5))
    warmup(ax)
    ax.plot(mins, proc["fds"], label="open fds")
    ax.plot(mins, proc["threads"], label="threads")
    ax.set(xlabel="minutes", ylabel="count", title="cahsord descriptors and threads")
    ax.legend()
    save(fig, "fds.png")

    fig, axes = plt.subplots(len(names), 1, figsize=(9, 1.6 * len(names)), sharex=True)
    for ax, n in zip(np.atleast_1d(axes), names):
        r = [h["threads"][n]["rate"] if n in h["threads"] else np.nan for h in health]
        ax.plot(hm, r, lw=0.8)
        ax.set_ylabel(f"{n}\nHz", fontsize=8)
    np.atleast_1d(axes)[0].set_title("loop rate per thread (health reports, 1 Hz)")
    np.atleast_1d(axes)[-1].set_xlabel("minutes")
    save(fig, "rates.png")

    fig, ax = plt.subplots(figsize=(9, 3.5))
    for n in names:
        ax.plot(hm, [h["threads"][n]["allocs"] if n in h["threads"] else np.nan for h in health],
                label=n)
    ax.set(xlabel="minutes", ylabel="allocations since start",
           title="heap allocations per thread after start-up (-1: not counted)")
    ax.legend(fontsize=7, ncol=3)
    save(fig, "allocations.png")

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    pings = np.array([h["pings"] for h in health])
    ax1.plot(hm[1:], np.diff(pings), label="WATCHDOG=1 per report")
    ax1.plot(hm, [0 if h["watchdog_ok"] else 1 for h in health], "r", label="report not ok")
    ax1.legend(fontsize=8)
    ax1.set_title("watchdog (health reports and the notify socket)")
    if len(ping_t) > 1:
        wall = np.array([t for t, _ in ping_t])
        ax2.plot((wall[1:] - t0) / 60.0, np.diff([m for _, m in ping_t]), ".", ms=2)
    ax2.axhline(WATCHDOG_SEC, color="r", label="WatchdogSec")
    ax2.set(xlabel="minutes", ylabel="gap between pings, s")
    ax2.legend(fontsize=8)
    save(fig, "watchdog.png")

    fig, ax = plt.subplots(figsize=(9, 3.5))
    for n in names:
        ax.plot(hm, [max(h["threads"][n]["late_max_us"], 1) if n in h["threads"] else np.nan
                     for h in health], lw=0.8, label=n)
    ax.set_yscale("log")
    ax.set(xlabel="minutes", ylabel="µs", title="worst wake-up lateness per report")
    ax.legend(fontsize=7, ncol=3)
    save(fig, "lateness.png")


def summary_text(f, results, a):
    lines = [f"soak: {f['duration_min']:.1f} min, {f['samples']} /proc samples, "
             f"{f['watchdog']['reports']} health reports (steady part after {a.warmup_s:.0f} s)"]
    r = f["rss_kib"]
    lines.append(f"  RSS  {r['first_steady'] / 1024:.2f} -> {r['last'] / 1024:.2f} MiB "
                 f"(min {r['min'] / 1024:.2f}, max {r['max'] / 1024:.2f}, HWM {r['hwm_end'] / 1024:.2f}),"
                 f" slope {r['slope_kib_per_h']:+.1f} KiB/h")
    lines.append(f"  fds  {f['fds']['min']}..{f['fds']['max']}, threads "
                 f"{f['threads']['min']}..{f['threads']['max']}, CPU daemon "
                 f"{f['cpu_percent_mean']:.1f} %, simulator {f['sim_cpu_percent_mean']:.1f} %")
    lines.append("  thread        mean Hz   min..max Hz   fitted change   late p50/p99/max us"
                 "   overruns   allocs")
    for n, x in f["rates"].items():
        lines.append(f"  {n:<12} {x['mean_hz']:8.2f}  {x['min_hz']:6.1f}..{x['max_hz']:<6.1f} "
                     f"{x['fitted_change_hz']:+10.3f} Hz   {x['late_max_us_p50']:7.0f}/"
                     f"{x['late_max_us_p99']:.0f}/{x['late_max_us_max']}   {x['overruns_end']:8d}"
                     f"   {f['allocations_max'].get(n, -1):6d}")
    w = f["watchdog"]
    lines.append(f"  watchdog: {w['pings_at_socket']} WATCHDOG=1 at the socket, gap mean "
                 f"{w['mean_gap_s']:.3f} s max {w['max_gap_s']:.3f} s; {w['reports_not_ok']} reports"
                 f" not ok; queue drops {f['queue_drops_end']}")
    for k, v in sorted(f["transitions"].items(), key=lambda kv: -kv[1])[:12]:
        lines.append(f"  transitions {v:5d} x {k}")
    for c in results:
        lines.append(f"  {'PASS' if c['pass'] else 'FAIL'}  {c['criterion']}: {c['figure']}")
    lines.append("  soak: " + ("PASSED" if all(c["pass"] for c in results) else "FAILED"))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
