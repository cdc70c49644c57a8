#!/usr/bin/env python3
"""Decode a gpsd regression capture with cahsor-gps and compare with gpsd's expected output.

usage: check_decode.py CAHSOR_GPS CAPTURE.log [--verbose]

For every TPV record in CAPTURE.log.chk that has lat/lon, the fix of cahsor-gps with the same
UTC time (to the millisecond) must exist and agree: lat/lon within 1e-7 deg (gpsd prints 9
decimals; the high-precision NAV-HPPOSLLH that gpsd merges in adds < 1e-7 deg), fix mode
(2D/3D), status (gpsd: 1 normal, 2 DGPS, 3 RTK fixed, 4 RTK float, 5 DR, 6 GNSS+DR, 7 time)
and speed within 0.0015 m/s (gpsd prints 3 decimals) where gpsd reports them. The number of
NAV-PVT frames is checked against the table in test/data/gpsd-captures/README.md.
"""
import json
import subprocess
import sys

NAV_PVT = {  # test/data/gpsd-captures/README.md, "NAV-PVT" column
    "ublox-neo-m8p.log": 59, "ublox-zed-f9p-rtk.log": 10, "ublox-zed-f9p-hp.log": 29,
    "ublox-neo-m8n.log": 24, "ublox-lea-m8f.log": 28, "ublox-neo-f9v.log": 4,
    "ublox-zed-f9t-ubx_nmea_l5.log": 9, "nmea-rtk.log": 0, "ublox-zed-f9p-nmea.log": 0,
}
GGA = {"ublox-zed-f9t-ubx_nmea_l5.log": 9, "nmea-rtk.log": 122, "ublox-zed-f9p-nmea.log": 29}
STATUS = {1: {"autonomous"}, 2: {"dgnss"}, 3: {"rtk_fixed"}, 4: {"rtk_float"},
          5: {"dead_reckoning"}, 6: {"autonomous", "dgnss", "rtk_float", "rtk_fixed"},
          7: {"time_only"}}


def main():
    exe, log = sys.argv[1], sys.argv[2]
    verbose = "--verbose" in sys.argv
    name = log.rsplit("/", 1)[-1]
    mixed = name == "ublox-zed-f9t-ubx_nmea_l5.log"
    args = [exe, "decode", "--gpsd-log"] + (["--all"] if mixed else []) + [log]
    run = subprocess.run(args, capture_output=True, text=True, check=False)
    if run.returncode != 0:
        sys.exit(f"check_decode: {' '.join(args)} exited with {run.returncode}:\n{run.stderr}")
    summary = json.loads(run.stderr.strip().splitlines()[-1])
    fixes = [json.loads(l) for l in run.stdout.splitlines()]
    fixes = [f for f in fixes if f["type"] == "fix"]
    errors = []
    if summary["nav_pvt"] != NAV_PVT[name]:
        errors.append(f"NAV-PVT frames: {summary['nav_pvt']}, README says {NAV_PVT[name]}")
    if name in GGA and summary["gga"] != GGA[name]:
        errors.append(f"GGA sentences: {summary['gga']}, README says {GGA[name]}")
    def tod(iso):  # seconds of day from "yyyy-mm-ddThh:mm:ss.sssZ"
        h, m, s = iso[11:23].split(":")
        return int(h) * 3600 + int(m) * 60 + float(s)
    tpvs = []
    with open(log + ".chk", encoding="utf-8", errors="replace") as chk:
        for line in chk:
            if line.startswith("{") and '"class":"TPV"' in line:
                t = json.loads(line)
                if "lat" in t and "lon" in t:
                    tpvs.append(t)
    matched = 0
    compared = {"status": 0, "mode": 0, "speed": 0}
    for t in tpvs:
        # TPVs without a time (NMEA before the first RMC date) match any fix by position.
        cands = [f for f in fixes if "time" not in t or
                 ("utc" in f and abs(tod(f["utc"]) - tod(t["time"])) < 0.0015)]
        ok = [f for f in cands
              if abs(f["lat_deg"] - t["lat"]) <= 1.0e-7 + 1e-10
              and abs(f["lon_deg"] - t["lon"]) <= 1.0e-7 + 1e-10]
        if not ok:
            errors.append(f"TPV {t.get('time')} lat {t['lat']} lon {t['lon']}: no fix agrees "
                          f"({[(f['lat_deg'], f['lon_deg']) for f in cands]})")
            continue
        problems = []
        for f in ok:
            p = []
            if "status" in t and t["status"] in STATUS:
                compared["status"] += 1
                if f["status"] not in STATUS[t["status"]]:
                    p.append(f"status {f['status']} vs gpsd {t['status']}")
            mode = t.get("mode")
            fmode = {"2d": 2, "3d": 3, "gnss_dead_reckoning": 3}.get(f["fix_type"])
            if mode in (2, 3) and fmode is not None and f["source"] != "nmea":
                compared["mode"] += 1
                if fmode != mode:
                    p.append(f"mode {f['fix_type']} vs gpsd {mode}")
            if "speed" in t and "ground_speed_mps" in f:
                compared["speed"] += 1
                if abs(f["ground_speed_mps"] - t["speed"]) > 0.0015:
                    p.append(f"speed {f['ground_speed_mps']} vs gpsd {t['speed']}")
            problems.append(p)
        if all(problems):
            errors.append(f"TPV {t.get('time')}: {problems[0]}")
        else:
            matched += 1
    print(f"{name}: {summary['nav_pvt']} NAV-PVT, {summary['gga']} GGA, {len(fixes)} fixes, "
          f"{matched}/{len(tpvs)} gpsd TPVs with lat/lon matched, "
          f"{summary['bad_bytes']} bad bytes skipped; compared (fix candidates): "
          f"status {compared['status']}, mode {compared['mode']}, speed {compared['speed']}")
    for e in errors[: (None if verbose else 20)]:
        print("  MISMATCH", e)
    return 1 if errors or matched == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
