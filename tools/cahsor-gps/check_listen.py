#!/usr/bin/env python3
"""`cahsor-gps listen` / `cahsor-imu listen` on a pseudo-terminal: write a receiver stream into
the master side and check that the tool prints the link state and the decoded records.

usage: check_listen.py gps|imu TOOL
"""
import json
import os
import subprocess
import sys
import tempfile
import time
import tty


def gps_stream(i):
    # NMEA GGA with a valid checksum; latitude moves with i.
    body = f"GNGGA,1430{i:02d}.00,3849.{80000 + i:05d},N,07718.44400,W,4,12,0.58,125.3,M,-33.1,M,1.0,0000"
    ck = 0
    for c in body.encode():
        ck ^= c
    return f"${body}*{ck:02X}\r\n".encode()


def imu_stream(_i):
    return bytes.fromhex("55 51 00 00 00 00 00 08 C4 09 7B 55 52 00 00 00 00 A4 00 C4 09 18"
                         "55 53 00 00 00 00 00 40 00 00 E8")


def main():
    kind, exe = sys.argv[1], sys.argv[2]
    master, slave = os.openpty()
    tty.setraw(master)
    tty.setraw(slave)
    link = os.path.join(tempfile.mkdtemp(prefix="cahsor_listen_"), "tty")
    os.symlink(os.ttyname(slave), link)
    os.close(slave)
    count = 5
    proc = subprocess.Popen([exe, "listen", "--count", str(count), "--seconds", "20", link],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    # Wait for the tool to open the port (it prints the state change), then stream.
    first = json.loads(proc.stdout.readline())
    errors = []
    if first.get("type") != "link" or first.get("state") != "open":
        errors.append(f"first line {first}")
    make = gps_stream if kind == "gps" else imu_stream
    for i in range(count + 3):
        os.write(master, make(i))
        time.sleep(0.05)
    out, err = proc.communicate(timeout=30)
    records = [json.loads(l) for l in out.decode().splitlines()]
    want = "fix" if kind == "gps" else "sample"
    got = [r for r in records if r["type"] == want]
    if len(got) < count:
        errors.append(f"{len(got)} {want} records, expected {count}: {records}")
    if kind == "gps" and got and abs(got[0]["lat_deg"] - (38 + 49.8 / 60)) > 1e-7:
        errors.append(f"lat {got[0]['lat_deg']}")
    if kind == "gps" and got and got[0]["status"] != "rtk_fixed":
        errors.append(f"status {got[0]['status']}")
    if kind == "imu" and got and abs(got[0]["accel_mps2"][2] - 9.80665) > 1e-4:
        errors.append(f"accel {got[0]['accel_mps2']}")
    if proc.returncode != 0:
        errors.append(f"exit status {proc.returncode}: {err.decode()}")
    summary = json.loads(err.decode().strip().splitlines()[-1])
    print(f"cahsor-{kind} listen: {len(got)} {want} records, link {summary}")
    for e in errors:
        print("  MISMATCH", e)
    os.close(master)
    os.unlink(link)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
