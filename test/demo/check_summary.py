#!/usr/bin/python3
"""Checks what tools/run-demo wrote: per arm that ran (OUT/envelope, OUT/cahsor) summary.json
with 0x111 frames at about 50 Hz (logged by the daemon, received by the simulator), a supervisor
that reached ACTIVE, and non-empty PNG plots; an arm that did not run says why; the side by
side (OUT/summary.json) holds every arm that ran, with the paper's metrics per terrain, and its
plots. Exit status 1 names every check that failed.
  check_summary.py OUT_DIR
"""
import json
import os
import sys

out = sys.argv[1]
failed = []


def check(ok, what):
    print(("ok      " if ok else "FAILED  ") + what)
    if not ok:
        failed.append(what)


def check_arm(out):
    """The checks of one arm's summary (tools/demo/summary.py)."""
    path = os.path.join(out, "summary.json")
    if not os.path.isfile(path):
        return check(False, "%s was written" % path)
    with open(path) as f:
        s = json.load(f)
    can = s["can_0x111"]
    check(can["frames_logged"] > 0, "0x111 frames in CAHSOR_CAN_TX (%d)" % can["frames_logged"])
    # 50 Hz control tick (config/sim.yaml control.rate_hz), within 20 %.
    check(40.0 <= can["rate_hz_logged"] <= 60.0,
          "0x111 at ~50 Hz (%.2f Hz)" % can["rate_hz_logged"])
    # Loopback UDP loses nothing; the margin covers frames in flight when the simulator stopped.
    check(can["frames_received_by_simulator"] >= 0.95 * can["frames_logged"],
          "the simulator received them (%d frames)" % can["frames_received_by_simulator"])
    check(s["supervisor"]["reached_active"],
          "the supervisor reached active (states seen: %s)" % ", ".join(s["supervisor"]["states_seen"]))
    check(s["control_ticks"] > 0 and s["engaged_s"] > 0,
          "control ticks logged (%d), engaged %.1f s" % (s["control_ticks"], s["engaged_s"]))
    check(bool(s["metrics_per_terrain"]), "metrics per terrain: %s" % ", ".join(s["metrics_per_terrain"]))
    check(os.path.getsize(os.path.join(out, "summary.txt")) > 0, "summary.txt written")
    for p in ("path.png", "speed.png", "metrics.png", "commands.png"):
        check(is_png(os.path.join(out, p)), "plot %s is a PNG" % p)


def is_png(f):
    if not (os.path.isfile(f) and os.path.getsize(f) > 1000):
        return False
    with open(f, "rb") as fh:
        return fh.read(8) == b"\x89PNG\r\n\x1a\n"


side = os.path.join(out, "summary.json")
if not os.path.isfile(side):
    sys.exit("check_summary: %s (the side by side) was not written" % side)
with open(side) as f:
    sbs = json.load(f)
check("envelope" in sbs["arms"], "the envelope arm ran (arms: %s)" % ", ".join(sbs["arms"]))
for arm in ("envelope", "cahsor"):
    if arm in sbs["arms"]:
        print("-- arm %s" % arm)
        check_arm(os.path.join(out, arm))
        r = sbs["arms"][arm]
        check(bool(r["per_terrain"]) and all(k in e for e in r["per_terrain"].values()
                                             for k in ("sliding", "roll", "bumpiness")),
              "%s: sliding, roll, bumpiness per terrain (%s)" % (arm, ", ".join(r["per_terrain"])))
        check(r["daemon"]["engaged_s"] > 0, "%s: engaged %.1f s" % (arm, r["daemon"]["engaged_s"]))
    else:
        why = sbs["not_run"].get(arm, "")
        check(bool(why.strip()), "%s: not run, and says why (%s)" % (arm, why[:200]))
for p in sbs["plots"]:
    check(is_png(os.path.join(out, p)), "side-by-side plot %s is a PNG" % p)
check(len(sbs["plots"]) >= 3, "side-by-side plots written (%d)" % len(sbs["plots"]))
if failed:
    sys.exit("check_summary: %d checks failed" % len(failed))
