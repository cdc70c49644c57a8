#!/usr/bin/env python3
"""Feed a WitMotion byte stream (the packets of test/sensors/unit/test_witmotion.cpp, constructed
from the WT901 protocol document, repeated as 200 Hz periods, with garbage and a corrupted packet
inserted) to `cahsor-imu decode -` and check the JSON: one sample per period with the documented
values, bad bytes reported at their offsets.

usage: check_decode.py CAHSOR_IMU
"""
import json
import subprocess
import sys

PERIOD = bytes.fromhex(
    "55 51 00 00 00 00 00 08 C4 09 7B"   # accel (0, 0, +1 g), 25.00 C
    "55 52 00 00 00 00 A4 00 C4 09 18"   # gyro z = 164 LSB
    "55 53 00 00 00 00 00 40 00 00 E8"   # yaw +90 deg
    "55 54 64 00 38 FF 2C 01 C4 09 3E")  # mag (100, -200, 300)
GARBAGE = bytes.fromhex("00 FF 55 12 34")


def main():
    exe = sys.argv[1]
    data = bytearray()
    garbage_at = []
    corrupt_at = None
    for i in range(20):
        if i == 7:
            garbage_at.append(len(data))
            data += GARBAGE
        p = bytearray(PERIOD)
        if i == 12:
            p[11 + 10] ^= 0xFF  # the gyro packet's checksum
            corrupt_at = len(data) + 11
        data += p
    run = subprocess.run([exe, "decode", "-"], input=bytes(data), capture_output=True, check=True)
    lines = [json.loads(l) for l in run.stdout.decode().splitlines()]
    samples = [l for l in lines if l["type"] == "sample"]
    bad = [l for l in lines if l["type"] == "bad_bytes"]
    summary = json.loads(run.stderr.decode().strip().splitlines()[-1])
    errors = []
    if len(samples) != 20:
        errors.append(f"{len(samples)} samples, expected 20")
    for s in samples:
        if abs(s["accel_mps2"][2] - 9.80665) > 1e-4 or abs(s["yaw_rad"] - 1.570796) > 1e-5:
            errors.append(f"sample {s['seq']}: {s}")
        if s["mag_raw"] != [100, -200, 300] or abs(s["temperature_c"] - 25.0) > 1e-9:
            errors.append(f"sample {s['seq']}: {s}")
    with_gyro = [s for s in samples if "gyro_rads" in s]
    if len(with_gyro) != 19:
        errors.append(f"{len(with_gyro)} samples with gyro, expected 19 (one checksum broken)")
    if abs(with_gyro[0]["gyro_rads"][2] - 164 / 32768 * 2000 * 3.141592653589793 / 180) > 1e-6:
        errors.append(f"gyro {with_gyro[0]['gyro_rads']}")
    covered = set()
    for b in bad:
        covered.update(range(b["offset"], b["offset"] + b["length"]))
    expect = set(range(garbage_at[0], garbage_at[0] + len(GARBAGE))) | set(range(corrupt_at, corrupt_at + 11))
    if covered != expect:
        errors.append(f"bad bytes at {sorted(covered)}, expected {sorted(expect)}")
    if samples[8]["offset"] != 8 * 44 + len(GARBAGE):
        errors.append(f"sample 9 offset {samples[8]['offset']}")
    print(f"cahsor-imu: {len(samples)} samples, {summary['packets']} packets, "
          f"{summary['bad_bytes']} bad bytes in {len(bad)} runs")
    for e in errors:
        print("  MISMATCH", e)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
