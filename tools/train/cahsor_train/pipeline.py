"""tools/train-all: collect -> dataset -> every variant -> results page, from nothing.

    tools/train-all [--profile full] [--build build/train-all] [--work build/train-all/work]
                    [--resume] [--jobs 2] [--nproc 1] [--ddp-check] [--quick]

Stages (each with a progress bar, each timed):
  build    configure (Release) and build hunter-sim, cahsor-dataset and, for --quick,
           test_models_golden, in --build (an existing tree, e.g. build/asan, is used as it is)
  collect  hunter-sim collect: the train, val and held-out-location worlds of the profile
           (profiles.yaml), --jobs at a time; the held-out worlds are also driven over every
           terrain type (the explore driver: gravel and mud)
  dataset  cahsor-dataset build: one dataset per set (train, val, eval = held-out location +
           explore), 5 Hz samples
  study    cahsor_train.study: every variant and baseline, the shipped model (torchrun when
           --nproc > 1)
  ddp      with --ddp-check: the profile ddp's own small data, then cahsor_train.ddp_check (the
           same training on 1 and on 2 processes) for the results page
  results  cahsor_train.results: tools/train/RESULTS.md + tools/train/results/*.png, the
           weight file to models/weights/cahsor_tron.cahw (and E2E VS's, for Table 1, to
           models/weights/cahsor_e2e_vs.cahw) and models/MODEL_CARD.md
With --quick (profile quick) everything stays in the work directory and the last stage instead
checks the weight file with the C++ path: golden vectors for it from PyTorch, then
test_models_golden on the pair (the loader accepts it; every network agrees within 1e-4).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import os
import shutil
import subprocess
import sys
import time

import yaml

from .dist import torchrun
from .progress import Bar
from .study import PROFILES, load_profile

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
SHIPPED = os.path.join(REPO, "models", "weights", "cahsor_tron.cahw")
# Table 1's end-to-end planner model (study.ship_e2e_vs), shipped beside it.
SHIPPED_E2E_VS = os.path.join(REPO, "models", "weights", "cahsor_e2e_vs.cahw")


def log(msg: str) -> None:
    print(f"train-all: {msg}", file=sys.stderr, flush=True)


def run(cmd: list[str], logfile: str | None = None, env: dict | None = None, cwd: str = REPO) -> None:
    """Runs cmd; on failure prints the tail of its output and raises SystemExit."""
    e = dict(os.environ)
    e.update(env or {})
    out = open(logfile, "w") if logfile else subprocess.DEVNULL
    try:
        r = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT, env=e, cwd=cwd)
    finally:
        if logfile:
            out.close()
    if r.returncode != 0:
        tail = ""
        if logfile and os.path.exists(logfile):
            with open(logfile, errors="replace") as f:
                tail = "".join(f.readlines()[-30:])
        raise SystemExit(f"train-all: failed ({r.returncode}): {' '.join(cmd)}\n{tail}")


def machine() -> str:
    cpu = "?"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return f"{os.cpu_count()} cores, {cpu}, load {load:.1f} at the start"


class Pipeline:
    def __init__(self, args):
        self.a = args
        self.prof = load_profile(args.profile, args.profiles)
        self.work = os.path.abspath(args.work)
        self.build = os.path.abspath(args.build)
        self.record = {"profile": args.profile, "stages": {}, "machine": machine()}
        self.t0 = time.monotonic()

    def path(self, *p) -> str:
        return os.path.join(self.work, *p)

    def stage(self, name, fn):
        t = time.monotonic()
        log(f"---- {name}")
        fn()
        self.record["stages"][name] = time.monotonic() - t
        log(f"---- {name} done in {self.record['stages'][name]:.0f} s")

    # ---------------------------------------------------------------- build
    def tool(self, rel: str) -> str:
        return os.path.join(self.build, rel)

    def dataset_tool(self) -> str:
        return self.a.dataset_tool or self.tool("tools/dataset/cahsor-dataset")

    def do_build(self):
        if not os.path.exists(os.path.join(REPO, "tools", "dataset", "CMakeLists.txt")) and not self.a.dataset_tool:
            raise SystemExit("train-all: this checkout has no dataset builder (tools/dataset); "
                             "give one with --dataset-tool")
        targets = ["hunter-sim"] + ([] if self.a.dataset_tool else ["cahsor-dataset"]) + \
            (["test_models_golden"] if self.a.quick else [])
        if not os.path.exists(os.path.join(self.build, "CMakeCache.txt")):
            os.makedirs(self.build, exist_ok=True)
            run(["cmake", "-S", REPO, "-B", self.build, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release"],
                os.path.join(self.build, "configure.log"))
        run(["cmake", "--build", self.build, "-j", str(self.a.jobs), "--target", *targets],
            os.path.join(self.build, "train-all-build.log"))

    # ---------------------------------------------------------------- collect
    def runs(self):
        out = []
        for key, world, driver in (("train", "train", "collect"), ("val", "val", "collect"),
                                   ("heldout", "heldout_location", "collect"),
                                   ("explore", "heldout_location", "explore")):
            c = self.prof["collect"].get(key)
            if not c:
                continue
            for s in c["seeds"]:
                out.append((key, world, driver, int(s), float(c["seconds"]),
                            self.path("logs", f"{key}_{s}.lcmlog")))
        return out

    def do_collect(self):
        os.makedirs(self.path("logs"), exist_ok=True)
        self.record["collect"] = {k: {"seeds": v["seeds"], "seconds": v["seconds"],
                                      "driver": "explore" if k == "explore" else "collect"}
                                  for k, v in self.prof["collect"].items()}
        todo = [r for r in self.runs() if not (self.a.resume and os.path.exists(r[5] + ".done"))]
        total = sum(r[4] for r in todo)
        bar = Bar("collect (sim s)", int(total))
        sim = self.a.sim_tool or self.tool("tools/sim/hunter-sim")

        def one(r):
            key, world, driver, seed, secs, logf = r
            if os.path.exists(logf):
                os.remove(logf)
            run([sim, "collect", "--world", world, "--seed", str(seed), "--driver", driver,
                 "--duration", str(secs), "--log", logf, "--quiet"], logf + ".out")
            open(logf + ".done", "w").close()
            return secs

        with cf.ThreadPoolExecutor(self.a.jobs) as ex:
            for secs in ex.map(one, todo):
                bar.update(int(secs))
        bar.close()

    # ---------------------------------------------------------------- dataset
    def do_dataset(self):
        cfg = self.path("dataset.yaml")
        with open(cfg, "w") as f:
            yaml.safe_dump(self.prof.get("dataset", {}), f)
        runs = self.runs()
        sets = {"train": [r[5] for r in runs if r[0] == "train"],
                "val": [r[5] for r in runs if r[0] == "val"],
                "eval": [r[5] for r in runs if r[0] in ("heldout", "explore")]}
        bar = Bar("dataset (logs)", sum(len(v) for v in sets.values()))
        tool = self.dataset_tool()

        def one(item):
            name, logs = item
            out = self.path("data", name)
            if self.a.resume and os.path.exists(os.path.join(out, "manifest.json")):
                return len(logs)
            shutil.rmtree(out, ignore_errors=True)
            os.makedirs(os.path.dirname(out), exist_ok=True)
            run([tool, "build", "--vehicle", os.path.join(REPO, "config", "sim.yaml"), "--config", cfg,
                 "--out", out, "--no-progress", *logs], self.path(f"dataset_{name}.log"))
            return len(logs)

        with cf.ThreadPoolExecutor(self.a.jobs) as ex:
            for n in ex.map(one, sorted(sets.items(), key=lambda kv: -len(kv[1]))):
                bar.update(n)
        bar.close()

    # ---------------------------------------------------------------- study
    def do_study(self):
        out = self.path("study")
        if self.a.resume and os.path.exists(os.path.join(out, "study.json")):
            return
        args = ["--data", self.path("data"), "--logs", self.path("logs"), "--out", out,
                "--profile", self.a.profile, "--profiles", self.a.profiles, "--variants", self.a.variants]
        env = {"PYTHONPATH": os.path.join(REPO, "tools", "train"), "PYTHONDONTWRITEBYTECODE": "1"}
        if self.a.nproc > 1:
            cmd = torchrun(PY, self.a.nproc, "cahsor_train.study", args, self.path("torchrun"))
        else:
            cmd = [PY, "-m", "cahsor_train.study", *args]
        e = dict(os.environ)
        e.update(env)
        r = subprocess.run(cmd, env=e, cwd=REPO)  # its own progress bars go to the terminal
        if r.returncode != 0:
            raise SystemExit(f"train-all: the study failed ({r.returncode})")

    def do_ddp_check(self):
        """The scale-out check on data of its own (profile ddp, small enough to train twice)."""
        from . import ddp_check
        sub = self.path("ddp")
        cmd = [PY, "-m", "cahsor_train.pipeline", "--profile", "ddp", "--profiles", self.a.profiles,
               "--until", "dataset", "--no-build", "--build", self.build, "--work", sub,
               "--jobs", str(self.a.jobs)]
        for opt, v in (("--sim-tool", self.a.sim_tool), ("--dataset-tool", self.a.dataset_tool)):
            if v:
                cmd += [opt, v]
        run(cmd, self.path("ddp-data.log"), {"PYTHONPATH": os.path.join(REPO, "tools", "train")})
        ddp_check.run_check(os.path.join(sub, "data"), os.path.join(sub, "logs"), os.path.join(sub, "runs"),
                            self.path("ddp.json"), self.a.profiles)

    # ---------------------------------------------------------------- results
    def results_md(self) -> str:
        return self.path("RESULTS.md") if self.a.quick else os.path.join(REPO, "tools", "train", "RESULTS.md")

    def do_results(self):
        self.record["total_s"] = time.monotonic() - self.t0
        with open(self.path("pipeline.json"), "w") as f:
            json.dump(self.record, f, indent=1)
        env = {"PYTHONPATH": os.path.join(REPO, "tools", "train")}
        cmd = [PY, "-m", "cahsor_train.results", "--study", self.path("study"), "--out", self.results_md(),
               "--pipeline", self.path("pipeline.json")]
        if os.path.exists(self.path("ddp.json")):
            cmd += ["--ddp", self.path("ddp.json")]
        run(cmd, self.path("results.log"), env)
        weights = self.path("study", "tron.cahw")
        card = self.path("MODEL_CARD.md")
        if not self.a.quick:
            os.makedirs(os.path.dirname(SHIPPED), exist_ok=True)
            shutil.copyfile(weights, SHIPPED)
            if os.path.exists(self.path("study", "e2e_vs.cahw")):
                shutil.copyfile(self.path("study", "e2e_vs.cahw"), SHIPPED_E2E_VS)
            weights, card = SHIPPED, os.path.join(REPO, "models", "MODEL_CARD.md")
        run([PY, "-m", "cahsor_train.card", "--study", self.path("study"), "--weights", weights,
             "--out", card, "--pipeline", self.path("pipeline.json")], self.path("card.log"), env)
        log(f"wrote {self.results_md()}, {card}" + ("" if self.a.quick else f", {SHIPPED}"))

    def do_check(self):
        """The C++ path on the fresh weight file: golden vectors for it from PyTorch, then the
        [golden] C++ tests (every network, the factorised MPPI and shared-control queries, the
        novelty scores against PyTorch) and the shipped-file record on that pair. The [factorised]
        self-consistency checks on a trained file are models_golden_<name>'s, on the shipped one."""
        w = self.path("study", "tron.cahw")
        vec = self.path("vectors_tron.cahw")
        env = {"PYTHONPATH": os.path.join(REPO, "tools", "train"), "PYTHONDONTWRITEBYTECODE": "1"}
        run([PY, "-m", "cahsor_nets.golden", "--weights", w, "--out", vec], self.path("golden.log"), env)
        test = self.a.golden_test or self.tool("test/models/test_models_golden")
        golden_dir = os.path.join(self.build, "models_golden")
        if not os.path.exists(os.path.join(golden_dir, "weights_seed7.cahw")):
            # The golden tests also read the random-weight pair of their fixture.
            run([PY, "-m", "cahsor_nets.golden", "--out-dir", golden_dir, "--seed", "7"],
                self.path("golden_fixture.log"), env)
        run([test, "[golden],[.shipped]"], self.path("check_cpp.log"),
            {"CAHSOR_GOLDEN_WEIGHTS": w, "CAHSOR_GOLDEN_VECTORS": vec})
        log(f"C++ loader accepts {w}; C++ and PyTorch agree (test_models_golden, {self.path('check_cpp.log')})")

    def main(self):
        os.makedirs(self.work, exist_ok=True)
        if not self.a.resume:
            for sub in ("logs", "data", "study", "ddp"):
                shutil.rmtree(self.path(sub), ignore_errors=True)
        if not self.a.no_build:
            self.stage("build", self.do_build)
        self.t0 = time.monotonic()  # the budget counts from here (a built tree)
        self.stage("collect", self.do_collect)
        self.stage("dataset", self.do_dataset)
        if self.a.until == "dataset":
            return
        self.stage("study", self.do_study)
        if self.a.ddp_check:
            self.stage("ddp-check", self.do_ddp_check)
        self.stage("results", self.do_results)
        if self.a.quick:
            self.stage("check", self.do_check)
        total = time.monotonic() - self.t0
        self.record["total_s"] = total
        with open(self.path("pipeline.json"), "w") as f:
            json.dump(self.record, f, indent=1)
        log(f"done in {total / 60:.1f} min (from a built tree); stages: "
            + ", ".join(f"{k} {v:.0f} s" for k, v in self.record["stages"].items()))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tools/train-all", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--profile", default=None, help="profiles.yaml entry (default full; quick with --quick)")
    ap.add_argument("--profiles", default=PROFILES)
    ap.add_argument("--quick", action="store_true", help="the whole chain tiny, checked against the C++ path")
    ap.add_argument("--build", default=None, help="build tree (default build/train-all)")
    ap.add_argument("--no-build", action="store_true", help="use --build as it is")
    ap.add_argument("--work", default=None, help="work directory (default <build>/work or <build>/quick)")
    ap.add_argument("--resume", action="store_true", help="keep the stages already done in --work")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2, help="parallel collect/dataset runs")
    ap.add_argument("--nproc", type=int, default=1, help="training processes (torchrun, DDP)")
    ap.add_argument("--variants", default="all")
    ap.add_argument("--dataset-tool", default=None, help="a cahsor-dataset binary (default: the build's)")
    ap.add_argument("--sim-tool", default=None, help="a hunter-sim binary (default: the build's)")
    ap.add_argument("--golden-test", default=None,
                    help="the test_models_golden binary for --quick's check (default: the build's)")
    ap.add_argument("--until", choices=["dataset"], help="stop after this stage")
    ap.add_argument("--ddp-check", action="store_true", help="also train TRON on 1 and on 2 processes")
    a = ap.parse_args(argv)
    a.profile = a.profile or ("quick" if a.quick else "full")
    a.build = a.build or os.path.join(REPO, "build", "train-all")
    a.work = a.work or os.path.join(a.build, "quick" if a.quick else "work")
    Pipeline(a).main()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
