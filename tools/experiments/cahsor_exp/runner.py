"""Runs: planning, the daemon's preflight check, the HIL session, the analysis, resumption.

Each run has its own directory OUT/runs/METHOD/SET-SEED-COURSE with spec.json (what was asked),
the session's files (tools/demo/session.sh), result.json (status done | not run | failed, the
metrics) and series.npz (the time series of the plots). A run whose result.json is `done` for the
same spec is kept and skipped; `not run` and `failed` are tried again.
"""
import concurrent.futures
import json
import os
import shlex
import subprocess
import sys
import threading
import time

import numpy as np

from . import lcmlog, methods, recording, worlds

ROOT = lcmlog.ROOT
# The time cap of a run: its loops at this mean speed, plus a margin. The scripted human through
# the envelope alone can spin on grass for minutes (world 902: one loop in 273 s).
NOMINAL_SPEED_MPS = {"autonomous": 2.0, "shared": 1.2}
HUMAN_SPEED_MPS = 3.0     # about the scripted human's mean speed: when to inject a mid-run fault
START_S = 1.5             # deadman pressed at 1.3 s (hunter-sim's human), loops from there


# Daemon, simulator and logger of a run: SCHED_FIFO as root (the machine is shared; a late
# feedback frame would make the supervisor stop the vehicle, which is the machine's load, not
# the method), else a raised niceness. set_priority() changes it (--no-rt).
SESSION_PRIO = "chrt -f 10" if os.geteuid() == 0 else "nice -n -5"


def set_priority(rt):
    global SESSION_PRIO
    SESSION_PRIO = ("chrt -f 10" if rt and os.geteuid() == 0 else "nice -n -5")


class Run:
    def __init__(self, method, world_set, seed, course_name, laps, quick=False, tuning=False,
                 extra_sets=()):
        self.method = methods.BY_NAME[method]
        self.world_set, self.seed, self.course_name = world_set, seed, course_name
        self.laps, self.quick, self.tuning = laps, quick, tuning
        # A tuning run's settings on top of the method's (cahsord --set KEY=VALUE).
        self.extra_sets = list(extra_sets)

    @property
    def key(self):
        return "%s/%s-%d-%s%s" % (self.method.name, self.world_set, self.seed, self.course_name,
                                  "-quick" if self.quick else "")


def quick_duration_s():
    return 40.0


def plan(method_names, world_set, seeds, laps, quick, heldout_terrain_seed=None, tuning=False,
         extra_sets=()):
    """Runs of the methods on the worlds: Table 1's on the loop6 course (and, on one world, on
    the world's own loop, which crosses gravel and mud), the shared-control ones on the world's
    loop the scripted human drives. tuning: on the validation worlds (worlds.TUNING_SET), with
    extra_sets (cahsord --set) on top of each method's settings; only a tuning run takes them."""
    if extra_sets and not tuning:
        raise ValueError("extra settings are for tuning runs only: the held-out runs use the "
                         "methods' own configuration")
    runs = []
    for name in method_names:
        m = methods.BY_NAME[name]
        for s in seeds:
            course = "loop6" if m.kind == "autonomous" else "world"
            runs.append(Run(name, world_set, s, course, laps, quick, tuning, extra_sets))
        if m.kind == "autonomous" and heldout_terrain_seed is not None and not quick:
            runs.append(Run(name, world_set, heldout_terrain_seed, "world", laps, quick, tuning,
                            extra_sets))
    return runs


def daemon_check(build, sets):
    """cahsord --check with the overrides: (ok, message)."""
    cmd = [os.path.join(build, "daemon", "cahsord"), "--config",
           os.path.join(ROOT, "config", "sim.yaml"), "--check"]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    return p.returncode == 0, (p.stderr or p.stdout).strip()


def preflight(run, build, course):
    """(daemon --set list, notes) or raises NotRun with the reason."""
    m = run.method
    if m.weights and not os.path.isfile(os.path.join(ROOT, m.weights)):
        raise NotRun("no weight file %s%s" % (m.weights, ": needs " + m.needs if m.needs else ""))
    sets = m.daemon_sets(course)
    notes = []
    for opt in m.optional_sets:
        ok, msg = daemon_check(build, [opt])
        if ok:
            sets.append(opt)
        elif "unknown key" in msg:
            notes.append("%s not applied: this cahsord has no such key (%s), so it runs the "
                         "envelope only by construction" % (opt, msg.split(": ", 2)[-1]))
        else:
            raise NotRun("cahsord --check refused %s: %s" % (opt, msg))
    sets += run.extra_sets  # last: a later --set wins
    ok, msg = daemon_check(build, sets)
    if not ok:
        raise NotRun("cahsord --check refused the method's configuration: %s" % msg)
    return sets, notes


class NotRun(Exception):
    pass


_WORLD_LOCK = threading.Lock()


def expected_s(run, course):
    if run.quick:
        return quick_duration_s()
    speed = NOMINAL_SPEED_MPS[run.method.kind]
    return START_S + run.laps * course["length_m"] / speed + 30.0


def spec_of(run, course, sets, duration):
    m = run.method
    sim = ["--world", run.world_set, "--seed", str(run.seed),
           "--start", "%.3f,%.3f,%.4f" % tuple(course["start"])]
    if m.kind == "shared":
        # The scripted human stops after --laps loops (quick: the time cap ends it first).
        sim += ["--driver", "human", "--laps", str(1000 if run.quick else run.laps)]
    else:
        # Sticks centred, the deadman pressed after power-on, then the autonomy switch: the
        # planner drives.
        sim += ["--driver", "maneuver:%.0f:0:0" % duration, "--rc-autonomy", "%.1f" % START_S]
    drive = duration - START_S if run.quick else run.laps * course["length_m"] / HUMAN_SPEED_MPS
    for f in m.sim_faults(START_S, drive, duration):
        sim += ["--fault", f]
    return {"method": m.name, "title": m.title, "kind": m.kind, "world_set": run.world_set,
            "seed": run.seed, "course": course, "laps": run.laps, "quick": run.quick,
            "duration_cap_s": round(duration, 1), "daemon_sets": sets, "sim_args": sim}


def source_commit():
    """The commit the binaries were built from, as far as the tree says: HEAD, and '-dirty'
    with uncommitted changes to tracked files."""
    def git(*a):
        return subprocess.run(["git"] + list(a), capture_output=True, text=True, cwd=ROOT).stdout.strip()
    head = git("rev-parse", "--short=12", "HEAD")
    return head + ("-dirty" if git("status", "--porcelain", "--untracked-files=no") else "")


def same_run(old, spec):
    """A finished run stands for `spec`: the same spec, or one that differs only in the time cap
    when the run completed its loops under the old one."""
    new = json.loads(json.dumps(spec))
    if old.get("spec") == new:
        return True
    a = dict(old.get("spec", {}), duration_cap_s=None)
    b = dict(new, duration_cap_s=None)
    return a == b and old.get("loops_completed", 0) >= spec["laps"]


def _session_cmd(build, rdir, spec):
    cmd = [os.path.join(ROOT, "tools", "netns-run"), os.path.join(ROOT, "tools", "demo", "session.sh"),
           build, rdir, "%.1f" % spec["duration_cap_s"]]
    for s in spec["daemon_sets"]:
        cmd += ["--daemon", "--set", "--daemon", s]
    for a in spec["sim_args"]:
        cmd += ["--sim", a]
    return cmd


def _write_json(path, obj):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1, default=_json_default)
    os.replace(tmp, path)


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))


def analyse_dir(rdir, spec):
    truth = recording.load_truth(os.path.join(rdir, "sim.lcmlog"))
    tel = os.path.join(rdir, "telemetry.lcmlog")
    daemon = recording.load_daemon(tel) if os.path.isfile(tel) else None
    res, series = recording.analyse(truth, daemon, spec["course"], spec["laps"])
    np.savez_compressed(os.path.join(rdir, "series.npz"),
                        **{k: (np.array(v, dtype=object) if k == "filter" else v)
                           for k, v in series.items()})
    return res


class Progress:
    """One line per event, and the state of the runs in flight."""

    def __init__(self, total):
        self.total, self.done, self.t0 = total, 0, time.time()
        self.lock = threading.Lock()
        self.active = {}

    def log(self, msg):
        with self.lock:
            el = time.time() - self.t0
            running = ", ".join("%s %.0f/%.0f s" % (k, time.time() - a, e)
                                for k, (a, e) in self.active.items())
            print("[%6.0f s] [%d/%d] %s%s" % (el, self.done, self.total, msg,
                                             ("   (running: %s)" % running) if running else ""),
                  flush=True)

    def start(self, key, expected):
        with self.lock:
            self.active[key] = (time.time(), expected)

    def finish(self, key):
        with self.lock:
            self.active.pop(key, None)
            self.done += 1


def execute(run, build, out, cache, progress, force=False, preflight_only=False):
    rdir = os.path.join(out, "runs", run.key)
    os.makedirs(rdir, exist_ok=True)
    sim = os.path.join(build, "tools", "sim", "hunter-sim")
    with _WORLD_LOCK:  # parallel runs on one world: generate it once
        world = worlds.load_world(sim, run.world_set, run.seed, cache, run.tuning)
    course = worlds.course(world, run.course_name)
    rpath = os.path.join(rdir, "result.json")
    try:
        sets, notes = preflight(run, build, course)
    except NotRun as e:
        res = {"status": "not run", "why": str(e), "method": run.method.name, "key": run.key}
        _write_json(rpath, res)
        progress.finish(run.key)
        progress.log("%s: not run: %s" % (run.key, e))
        return res
    duration = expected_s(run, course)
    spec = spec_of(run, course, sets, duration)
    if preflight_only:
        old = None
        if os.path.isfile(rpath):
            with open(rpath) as f:
                old = json.load(f)
        if old is None or old.get("status") != "done":
            _write_json(rpath, {"status": "not run", "key": run.key, "method": run.method.name,
                                "why": "ready (its configuration passes cahsord --check), not "
                                       "run yet: tools/experiments/experiments run"})
        progress.finish(run.key)
        progress.log("%s: would run (cap %.0f s; --preflight-only)" % (run.key, duration))
        return {"status": "preflight ok", "key": run.key, "method": run.method.name}
    if not force and os.path.isfile(rpath):
        with open(rpath) as f:
            old = json.load(f)
        if old.get("status") == "done" and same_run(old, spec):
            progress.finish(run.key)
            progress.log("%s: kept (finished before)" % run.key)
            return old
    _write_json(os.path.join(rdir, "spec.json"), spec)
    cmd = _session_cmd(build, rdir, spec)
    with open(os.path.join(rdir, "command.txt"), "w") as f:
        f.write(" ".join(shlex.quote(c) for c in cmd) + "\n")
    progress.start(run.key, duration)
    progress.log("%s: started (cap %.0f s)" % (run.key, duration))
    t0 = time.time()
    env = dict(os.environ, CAHSOR_SESSION_PRIO=SESSION_PRIO)
    with open(os.path.join(rdir, "session.log"), "w") as lf:
        p = subprocess.run(cmd, stdout=lf, stderr=subprocess.STDOUT, cwd=ROOT, env=env,
                           timeout=duration + 180)
    wall = time.time() - t0
    res = {"method": run.method.name, "key": run.key, "spec": spec, "wall_s": round(wall, 1),
           "notes": notes, "priority": SESSION_PRIO, "commit": source_commit(),
           "finished_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime())}
    if p.returncode != 0:
        with open(os.path.join(rdir, "session.log")) as f:
            tail = f.read()[-1500:]
        res.update(status="failed", why="session exit status %d: %s" % (p.returncode, tail.strip()))
    else:
        try:
            res.update(status="done", **analyse_dir(rdir, spec))
            with open(os.path.join(rdir, "hunter-sim.log")) as f:
                lines = f.read().strip().splitlines()
            res["simulator"] = lines[-1] if lines else ""
        except Exception as e:  # a recording that does not analyse is a failed run, with why
            res.update(status="failed", why="analysis: %s: %s" % (type(e).__name__, e))
    _write_json(rpath, res)
    progress.finish(run.key)
    progress.log("%s: %s in %.0f s%s" % (run.key, res["status"], wall,
                                        (": " + res["why"][:300]) if res["status"] != "done" else ""))
    return res


def run_all(runs, build, out, jobs=1, force=False, tick_s=30.0, preflight_only=False):
    cache = os.path.join(out, "worlds")
    progress = Progress(len(runs))
    progress.log("%d runs, %d at a time" % (len(runs), jobs))
    results = []
    stop = threading.Event()

    def ticker():  # the runs in flight, every tick_s
        while not stop.wait(tick_s):
            if progress.active:
                progress.log("...")
    threading.Thread(target=ticker, daemon=True).start()
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, jobs)) as ex:
        futs = [ex.submit(execute, r, build, out, cache, progress, force, preflight_only)
                for r in runs]
        for f in futs:
            try:
                results.append(f.result())
            except Exception as e:
                print("experiments: a run raised %s: %s" % (type(e).__name__, e), file=sys.stderr)
                stop.set()
                raise
    stop.set()
    return results
