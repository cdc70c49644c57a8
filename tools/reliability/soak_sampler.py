#!/usr/bin/python3
"""Samples a process's memory, descriptors, threads and CPU time from /proc until it exits.

    soak_sampler.py --pid PID [--sim-pid PID] --period S --out proc.csv

One CSV row per period: t_s (wall-clock seconds, the time base of lcm-logger's event times),
rss_kib and hwm_kib (VmRSS, VmHWM), fds (entries of /proc/PID/fd), threads, cpu_s (utime +
stime), and the simulator's memory and CPU time (sim_rss_kib, sim_cpu_s) when --sim-pid is given
(0 once it is gone).
"""
import argparse
import os
import time

TICK = os.sysconf("SC_CLK_TCK")


def status(pid):
    out = {}
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            key, _, value = line.partition(":")
            out[key] = value.split()
    return out


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime, stime (fields 14, 15)


def sample(pid, sim_pid):
    st = status(pid)
    row = {
        "t_s": time.time(),
        "rss_kib": int(st["VmRSS"][0]),
        "hwm_kib": int(st["VmHWM"][0]),
        "fds": len(os.listdir(f"/proc/{pid}/fd")),
        "threads": int(st["Threads"][0]),
        "cpu_s": cpu_s(pid),
        "sim_rss_kib": 0,
        "sim_cpu_s": 0.0,
    }
    if sim_pid:
        try:
            row["sim_rss_kib"] = int(status(sim_pid)["VmRSS"][0])
            row["sim_cpu_s"] = cpu_s(sim_pid)
        except (FileNotFoundError, ProcessLookupError, KeyError):
            pass
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pid", type=int, required=True)
    ap.add_argument("--sim-pid", type=int, default=0)
    ap.add_argument("--period", type=float, default=5.0)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    cols = ["t_s", "rss_kib", "hwm_kib", "fds", "threads", "cpu_s", "sim_rss_kib", "sim_cpu_s"]
    with open(a.out, "w") as f:
        f.write(",".join(cols) + "\n")
        next_t = time.monotonic()
        while True:
            try:
                row = sample(a.pid, a.sim_pid)
            except (FileNotFoundError, ProcessLookupError, KeyError):
                break  # the daemon is gone (or a zombie without a status)
            f.write(",".join(f"{row[c]:.3f}" if isinstance(row[c], float) else str(row[c])
                             for c in cols) + "\n")
            f.flush()
            next_t += a.period
            time.sleep(max(0.0, next_t - time.monotonic()))


if __name__ == "__main__":
    main()
