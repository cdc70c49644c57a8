#!/usr/bin/python3
"""Writes the seed corpora of fuzz_teleop_lcm, fuzz_fault_clear and fuzz_course_request
(test/fuzz/auth_fuzz.hpp).

Each seed is a sequence of records [flags:1][length:2 LE][message], the messages encoded by the
LCM types' own Python encoders (lcm-gen --python, run here into a temporary directory) and signed
as message_auth.hpp says: HMAC-SHA256 under the harness key (bytes 0xA0, 0xA1, ... 0xBF) over
"cahsor-auth-v1", NUL, the channel, NUL and the encoding without its last 32 bytes (the MAC).
The seeds cover acceptance, a rising counter, a replay, a retired session, a wrong epoch, a bad
MAC, a MAC left for the harness to fill in, out-of-range and non-finite values, truncation and
trailing bytes.

    /usr/bin/python3 test/fuzz/make_auth_corpus.py [ROOT]   (ROOT: the repository, default ..)
"""
import hashlib
import hmac
import importlib
import math
import os
import struct
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                       os.path.join(os.path.dirname(__file__), "..", ".."))
KEY = bytes(0xA0 + i for i in range(32))
EPOCH = 0x0123456789ABCDEF


def lcm_types(tmp):
    subprocess.run(["lcm-gen", "--python", "--ppath", tmp,
                    os.path.join(ROOT, "firmware_bridge/lcmtypes/teleop_cmd_t.lcm"),
                    os.path.join(ROOT, "daemon/lcmtypes/fault_clear_request_t.lcm"),
                    os.path.join(ROOT, "daemon/lcmtypes/course_waypoint_t.lcm"),
                    os.path.join(ROOT, "daemon/lcmtypes/course_request_t.lcm")], check=True)
    sys.path.insert(0, tmp)
    return importlib.import_module("cahsor")


def sign(encoded, channel):
    body = encoded[:-32]
    mac = hmac.new(KEY, b"cahsor-auth-v1\0" + channel.encode() + b"\0" + body,
                   hashlib.sha256).digest()
    return body + mac


def record(msg_bytes, resign=False):
    return bytes([1 if resign else 0]) + struct.pack("<H", len(msg_bytes)) + msg_bytes


def write(directory, name, records):
    os.makedirs(directory, exist_ok=True)
    with open(os.path.join(directory, name), "wb") as f:
        f.write(b"".join(records))


def teleop_seeds(cahsor, out):
    ch = "CAHSOR_TELEOP"

    def msg(session=11, counter=1, speed=0.5, steer=0.1, enabled=True, epoch=EPOCH, signed=True,
            sender="station-1"):
        m = cahsor.teleop_cmd_t()
        m.t_ns, m.sender, m.speed_mps, m.steering_rad, m.enabled = 5, sender, speed, steer, enabled
        m.epoch, m.session, m.counter, m.mac = epoch, session, counter, bytes(32)
        e = m.encode()
        return sign(e, ch) if signed else e

    write(out, "accept", [record(msg())])
    write(out, "rising", [record(msg(counter=c, speed=0.1 * c)) for c in (1, 2, 5)])
    write(out, "replay", [record(msg(counter=3)), record(msg(counter=3)), record(msg(counter=2))])
    write(out, "retired", [record(msg(session=11)), record(msg(session=12)),
                           record(msg(session=11, counter=9))])
    write(out, "wrong_epoch", [record(msg(epoch=EPOCH + 1))])
    write(out, "bad_mac", [record(msg(signed=False))])
    write(out, "resign", [record(msg(signed=False), resign=True),
                          record(msg(signed=False, counter=2), resign=True)])
    write(out, "limits", [record(msg(counter=1, speed=9.0, steer=-2.0)),
                          record(msg(counter=2, speed=math.nan, steer=math.inf)),
                          record(msg(counter=3, speed=-1.5, steer=0.0, enabled=False))])
    write(out, "session_zero", [record(msg(session=0))])
    whole = msg()
    write(out, "truncated", [record(whole[:len(whole) // 2], resign=True)])
    write(out, "trailing", [record(sign(msg(signed=False) + b"\0" * 8, ch))])
    write(out, "long_sender", [record(msg(sender="x" * 300))])


def fault_clear_seeds(cahsor, out):
    ch = "CAHSOR_FAULT_CLEAR"

    def msg(session=21, counter=1, epoch=EPOCH, signed=True, requester="operator"):
        m = cahsor.fault_clear_request_t()
        m.t_ns, m.requester = 7, requester
        m.epoch, m.session, m.counter, m.mac = epoch, session, counter, bytes(32)
        e = m.encode()
        return sign(e, ch) if signed else e

    write(out, "accept", [record(msg())])
    write(out, "rising", [record(msg(counter=c)) for c in (1, 2, 7)])
    write(out, "replay", [record(msg(counter=4)), record(msg(counter=4))])
    write(out, "retired", [record(msg(session=21)), record(msg(session=22)),
                           record(msg(session=21, counter=5))])
    write(out, "wrong_epoch", [record(msg(epoch=-EPOCH))])
    write(out, "bad_mac", [record(msg(signed=False))])
    write(out, "resign", [record(msg(signed=False), resign=True)])
    write(out, "session_zero", [record(msg(session=0))])
    whole = msg()
    write(out, "truncated", [record(whole[:20], resign=True)])
    write(out, "empty_requester", [record(msg(requester=""))])


def course_seeds(cahsor, out):
    ch = "CAHSOR_COURSE"

    def wp(x=10.0, y=0.0, geodetic=False, lat=30.0, lon=-97.0):
        w = cahsor.course_waypoint_t()
        w.geodetic, w.x_m, w.y_m, w.lat_deg, w.lon_deg = geodetic, x, y, lat, lon
        return w

    def msg(points=None, session=31, counter=1, epoch=EPOCH, signed=True, loop=False):
        m = cahsor.course_request_t()
        m.t_ns, m.requester, m.loop = 9, "operator", loop
        m.waypoints = [wp()] if points is None else points
        m.num_waypoints = len(m.waypoints)
        m.epoch, m.session, m.counter, m.mac = epoch, session, counter, bytes(32)
        e = m.encode()
        return sign(e, ch) if signed else e

    write(out, "accept", [record(msg())])
    write(out, "loop", [record(msg([wp(5, 0), wp(5, 5), wp(0, 5)], loop=True))])
    write(out, "geodetic", [record(msg([wp(geodetic=True), wp(3, 4)]))])
    write(out, "limits", [record(msg([wp(math.nan, 0)], counter=1)),
                          record(msg([wp(2e6, 0)], counter=2)),
                          record(msg([wp(geodetic=True, lat=91.0)], counter=3)),
                          record(msg([], counter=4)),
                          record(msg([wp(i, 0) for i in range(65)], counter=5))])
    write(out, "replay", [record(msg(counter=4)), record(msg(counter=4))])
    write(out, "bad_mac", [record(msg(signed=False))])
    write(out, "resign", [record(msg(signed=False), resign=True)])
    whole = msg([wp(1, 2), wp(3, 4)])
    write(out, "truncated", [record(whole[:40], resign=True)])


def main():
    with tempfile.TemporaryDirectory() as tmp:
        cahsor = lcm_types(tmp)
        corpus = os.path.join(ROOT, "test/fuzz/corpus")
        teleop_seeds(cahsor, os.path.join(corpus, "teleop_lcm"))
        fault_clear_seeds(cahsor, os.path.join(corpus, "fault_clear"))
        course_seeds(cahsor, os.path.join(corpus, "course_request"))


if __name__ == "__main__":
    main()
