#!/usr/bin/python3
"""The systemd side of sd_notify for a soak: binds a datagram socket and writes every message
the daemon sends (READY=1, STATUS=..., WATCHDOG=1, STOPPING=1) with its arrival time.

    soak_notify.py --socket PATH --out notify.csv

CSV rows: t_s (wall-clock seconds, as lcm-logger's event times), mono_s (CLOCK_MONOTONIC
seconds: systemd times WatchdogSec on that clock, while the wall clock steps when the host
pauses this machine, e.g. a VM snapshot, which no watchdog sees as a gap), message. Runs until
SIGTERM.
"""
import argparse
import os
import signal
import socket
import sys
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--socket", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    if os.path.exists(a.socket):
        os.unlink(a.socket)
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(a.socket)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    with open(a.out, "w") as f:
        f.write("t_s,mono_s,message\n")
        while True:
            data = s.recv(4096)
            t, mono = time.time(), time.monotonic()
            for msg in data.decode("utf-8", "replace").split("\n"):
                if msg:
                    f.write(f"{t:.6f},{mono:.6f},{msg.replace(',', ';')}\n")
            f.flush()


if __name__ == "__main__":
    main()
