#!/usr/bin/python3
"""Finds where a process's threads stop running: samples /proc/PID/task/*/{stat,schedstat,wchan}
every --period-ms and reports each gap of at least --gap-ms in which a thread got no CPU time, with
what kept it: the scheduler states and kernel wait channels seen during the gap, and the time it
spent runnable but waiting for a CPU (schedstat's run-queue wait).

    thread_stalls.py (--pid PID | --comm NAME) [--threads a,b] [--seconds S] [--gap-ms G]
                     [--period-ms P] [--out FILE]

Made for cahsord's serial readers (cahsor-imu, cahsor-gps): on a loaded machine the kernel can
hold a reader in poll()/read() on a tty (state D, wchan __flush_work: the tty layer waits for its
flip-buffer work) long enough for the daemon's stall watchdog (watchdog.stall_timeout_ms) to stop
the vehicle. Run it beside the daemon on the vehicle computer under its real load:

    sudo tools/reliability/thread_stalls.py --comm cahsord --threads cahsor-imu,cahsor-gps \\
        --seconds 600 --gap-ms 100

A thread that sleeps by design (a 100 ms timer) shows gaps too: choose --gap-ms above its period.
Each gap is one line; the summary per thread gives the count, the longest, and how many were
mostly waiting for a CPU (run-queue wait over half the gap) or seen in uninterruptible sleep (D).
"""
import argparse
import os
import sys
import time


def find_pid(comm):
    for p in os.listdir("/proc"):
        if not p.isdigit():
            continue
        try:
            with open(f"/proc/{p}/comm") as f:
                if f.read().strip() == comm:
                    return int(p)
        except OSError:
            pass
    return None


def read_task(pid, tid):
    """(comm, cpu_ns, runqueue_wait_ns, state, wchan) of one thread, None when it is gone."""
    base = f"/proc/{pid}/task/{tid}"
    try:
        with open(base + "/comm") as f:
            comm = f.read().strip()
        with open(base + "/schedstat") as f:
            cpu, wait, _ = (int(x) for x in f.read().split())
        with open(base + "/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
        try:
            with open(base + "/wchan") as f:
                wchan = f.read().strip() or "0"
        except OSError:
            wchan = "?"
    except (OSError, ValueError):
        return None
    return comm, cpu, wait, state, wchan


class Monitor:
    """Per thread: the last time its CPU time grew, and what was seen since."""

    def __init__(self, gap_s, names=None):
        self.gap_s = gap_s
        self.names = set(names) if names else None
        self.last = {}  # tid -> [cpu_ns, t_progress, wait_ns at t_progress, states seen]
        self.gaps = []  # (t_end, comm, gap_s, runqueue_wait_s, states)

    def sample(self, now, tasks):
        """tasks: {tid: (comm, cpu_ns, wait_ns, state, wchan)} read at monotonic time `now`.
        Returns the gaps that ended in this sample."""
        ended = []
        for tid, (comm, cpu, wait, state, wchan) in tasks.items():
            if self.names is not None and comm not in self.names:
                continue
            rec = self.last.get(tid)
            if rec is None or cpu != rec[0]:
                if rec is not None and now - rec[1] >= self.gap_s:
                    g = (now, comm, now - rec[1], (wait - rec[2]) / 1e9, sorted(rec[3]))
                    self.gaps.append(g)
                    ended.append(g)
                self.last[tid] = [cpu, now, wait, set()]
            else:
                rec[3].add(f"{state}:{wchan}")
        return ended

    def summary(self):
        by = {}
        for _, comm, gap, rq, states in self.gaps:
            s = by.setdefault(comm, {"n": 0, "max": 0.0, "cpu_wait": 0, "d_state": 0})
            s["n"] += 1
            s["max"] = max(s["max"], gap)
            s["cpu_wait"] += rq > gap / 2
            s["d_state"] += any(x.startswith("D:") for x in states)
        return by


def fmt_gap(g):
    t, comm, gap, rq, states = g
    return (f"{time.strftime('%H:%M:%S')} {comm:16s} no CPU for {1000 * gap:6.0f} ms, "
            f"waiting for a CPU {1000 * rq:6.0f} ms, seen {' '.join(states) or '-'}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    who = ap.add_mutually_exclusive_group(required=True)
    who.add_argument("--pid", type=int)
    who.add_argument("--comm")
    ap.add_argument("--threads", help="comma-separated thread names (default: all)")
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--gap-ms", type=float, default=150.0)
    ap.add_argument("--period-ms", type=float, default=10.0)
    ap.add_argument("--out", help="also write the gap lines here")
    a = ap.parse_args(argv)
    pid = a.pid if a.pid is not None else find_pid(a.comm)
    if pid is None or not os.path.isdir(f"/proc/{pid}"):
        sys.exit(f"thread_stalls: no process {a.pid if a.pid is not None else a.comm!r}")
    mon = Monitor(a.gap_ms / 1000.0, a.threads.split(",") if a.threads else None)
    out = open(a.out, "w") if a.out else None
    end = time.monotonic() + a.seconds
    while time.monotonic() < end and os.path.isdir(f"/proc/{pid}"):
        now = time.monotonic()
        try:
            tids = os.listdir(f"/proc/{pid}/task")
        except OSError:
            break
        tasks = {t: r for t in tids if (r := read_task(pid, t)) is not None}
        for g in mon.sample(now, tasks):
            line = fmt_gap(g)
            print(line, flush=True)
            if out:
                out.write(line + "\n")
                out.flush()
        time.sleep(a.period_ms / 1000.0)
    print(f"thread_stalls: pid {pid}, gaps of {a.gap_ms:.0f} ms or more without CPU time:")
    summ = mon.summary()
    if not summ:
        print("  none")
    for comm, s in sorted(summ.items()):
        print(f"  {comm:16s} {s['n']:4d} gaps, longest {1000 * s['max']:.0f} ms; "
              f"{s['cpu_wait']} mostly waiting for a CPU, {s['d_state']} seen in D state")
    return 0


if __name__ == "__main__":
    sys.exit(main())
