"""Scale-out check: the same training (TRON pretraining, then the VSI heads) on one process and
under torchrun on two (DDP, gloo on CPU; NCCL where CUDA is), same data, seed and global batch.
Each run is the study itself (`cahsor_train.study --variants tron-vsi --profile ddp`), so what is
checked is the code every training runs.

    PYTHONPATH=tools/train /usr/bin/python3 -m cahsor_train.ddp_check --data WORK/data \
        --logs WORK/logs --work WORK/ddp --out WORK/ddp.json [--nproc 2]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

from .dist import torchrun
from .study import PROFILES

PY = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else sys.executable
TRAIN = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _one(name: str, nproc: int, data: str, logs: str, out: str, profiles: str, keep: bool = False) -> dict:
    args = ["--data", data, "--logs", logs, "--out", out, "--profile", "ddp", "--profiles", profiles,
            "--variants", "tron-vsi", "--no-progress"]
    if nproc == 1:
        cmd = [PY, "-m", "cahsor_train.study", *args, "--threads", "2"]
    else:
        cmd = torchrun(PY, nproc, "cahsor_train.study", args + ["--threads", str(max(1, 2 // nproc))],
                       os.path.join(out, "torchrun"))
    env = dict(os.environ, PYTHONPATH=TRAIN, PYTHONDONTWRITEBYTECODE="1", OMP_NUM_THREADS="1")
    done = os.path.join(out, "study.json")
    if not (keep and os.path.exists(done)):
        r = subprocess.run(cmd, env=env)
        if r.returncode != 0:
            raise SystemExit(f"ddp_check: {name} failed ({r.returncode}): {' '.join(cmd)}")
    with open(done) as f:
        info = json.load(f)
    secs = info["timings"]["total_s"]  # the study's own time, without interpreter start-up
    h = info["history"]
    return {"name": name, "processes": nproc, "seconds": secs,
            "ssl_val": h["tron-ssl"]["val_loss"], "ssl_train": h["tron-ssl"]["train_loss"],
            "heads_val": min(h["tron-vsi"]["val_loss"]), "command": " ".join(cmd[1:])}


def run_check(data: str, logs: str, work: str, out: str, profiles: str = PROFILES, nproc: int = 2,
              keep: bool = False) -> dict:
    os.makedirs(work, exist_ok=True)
    runs = [_one("one process", 1, data, logs, os.path.join(work, "p1"), profiles, keep),
            _one(f"{nproc} processes", nproc, data, logs, os.path.join(work, f"p{nproc}"), profiles, keep)]
    res = {"command": f"torchrun --nproc_per_node={nproc} -m cahsor_train.study --variants tron-vsi "
                      "--profile ddp ...", "runs": runs}
    with open(out, "w") as f:
        json.dump(res, f, indent=1)
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--logs", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--profiles", default=PROFILES)
    ap.add_argument("--nproc", type=int, default=2)
    ap.add_argument("--keep", action="store_true", help="reuse a run whose study.json is there")
    a = ap.parse_args(argv)
    res = run_check(a.data, a.logs, a.work, a.out, a.profiles, a.nproc, a.keep)
    for r in res["runs"]:
        print(f"{r['name']}: TRON val {['%.2f' % v for v in r['ssl_val']]}, VSI heads val "
              f"{r['heads_val']:.4f}, {r['seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
