"""Reading the simulator's ground truth out of an lcm-logger file, numpy and the standard library
only (Debian's Python has no `lcm` module).

The training pipeline never makes a label or an input from the truth: the dataset builder
(tools/dataset) reads the sensor channels only. The truth is used for what a real drive gets from
an operator's map and notes: which terrain type a sample was on (to keep the held-out types out of
training, to report results per terrain, and for the terrain-ID oracle baseline) and the ground's
continuous properties (to colour the embedding by friction).

Event log format (LCM's `eventlog.c`): each event is a big-endian header
    u32 sync 0xEDA1DA01, i64 event number, i64 timestamp (µs), i32 channel length, i32 data length
followed by the channel name and the message. A message starts with its type's 8-byte
fingerprint; nested structs carry none.
"""

from __future__ import annotations

import mmap
import os
import struct

import numpy as np

SYNC = 0xEDA1DA01
TRUTH_CHANNEL = "CAHSOR_SIM_TRUTH"
# cahsor.sim_truth_t (tools/sim/lcmtypes/sim_truth_t.lcm) as lcm-gen 1.4 hashes it; the test
# checks this against lcm-gen's own Python output, so a change of the type is caught there.
SIM_TRUTH_FINGERPRINT = bytes.fromhex("8cb3b312027c2829")
SURFACE_FIELDS = ("friction", "rolling_resistance", "roughness_rms_m", "roughness_wavelength_m",
                  "contact_timeconst_s", "contact_dampratio", "stone_height_m", "stone_spacing_m",
                  "wetness", "density", "dust")
TERRAINS = ("pavement", "grass", "rocks", "gravel", "mud")  # sim_surface_t.TERRAIN_* order
_HEADER = struct.Struct(">IqqII")
_SURFACE = struct.Struct(">bb11f")
_FIXED_HEAD = struct.Struct(">q3d4d3d3d3d3dddd")  # t_ns .. bumpiness


class LogError(ValueError):
    """A log that cannot be read; the message names the file and the byte offset."""


def iter_events(path: str, channels: set[str] | None = None):
    """Yields (offset, timestamp_us, channel, payload bytes) for every event of the log (or
    only those on `channels`). A truncated last event (a recording cut short) ends the iteration;
    a bad sync word anywhere else raises LogError."""
    size = os.path.getsize(path)
    if size == 0:
        return
    with open(path, "rb") as f, mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
        off = 0
        while off + _HEADER.size <= size:
            sync, _, ts, clen, dlen = _HEADER.unpack_from(mm, off)
            if sync != SYNC:
                raise LogError(f"{path}: byte offset {off}: no LCM event sync word "
                               f"(0x{sync:08x})")
            start = off + _HEADER.size
            end = start + clen + dlen
            if end > size:
                return  # truncated tail
            channel = mm[start:start + clen].decode("utf-8", "replace")
            if channels is None or channel in channels:
                yield off, ts, channel, mm[start + clen:end]
            off = end


def _string(buf, off: int) -> tuple[str, int]:
    (n,) = struct.unpack_from(">I", buf, off)
    off += 4
    s = bytes(buf[off:off + n - 1]).decode("utf-8", "replace")
    return s, off + n


class TruthRecord:
    """One decoded sim_truth_t (only the fields the pipeline uses)."""

    __slots__ = ("t_ns", "terrain_id", "training", "world_set", "world_seed", "reset",
                 "wheels_on_ground", "centre", "sliding", "roll", "bumpiness")

    def __repr__(self) -> str:
        return (f"TruthRecord(t_ns={self.t_ns}, terrain_id={self.terrain_id}, "
                f"world={self.world_set}:{self.world_seed})")


def decode_truth(payload, where: str = "") -> TruthRecord:
    """sim_truth_t from a message payload (fingerprint first). `where` names it in errors."""
    if bytes(payload[:8]) != SIM_TRUTH_FINGERPRINT:
        raise LogError(f"{where}: {TRUTH_CHANNEL} message is not the sim_truth_t this reader "
                       f"knows (fingerprint {bytes(payload[:8]).hex()}, expected "
                       f"{SIM_TRUTH_FINGERPRINT.hex()}): tools/sim/lcmtypes changed, update "
                       "cahsor_train/lcmlog.py")
    try:
        off = 8
        fixed = _FIXED_HEAD.unpack_from(payload, off)
        off += _FIXED_HEAD.size
        r = TruthRecord()
        r.t_ns = fixed[0]
        r.sliding, r.roll, r.bumpiness = fixed[-3:]
        _, off = _string(payload, off)  # terrain name (terrain_id below says the same)
        training, wheels, reset = struct.unpack_from(">bbb", payload, off)
        off += 3
        r.world_set, off = _string(payload, off)
        r.world_seed, r.terrain_id = struct.unpack_from(">qb", payload, off)
        off += 9
        c = _SURFACE.unpack_from(payload, off)
        r.training, r.wheels_on_ground, r.reset = bool(training), wheels, bool(reset)
        r.centre = c[2:]
        return r
    except struct.error as e:
        raise LogError(f"{where}: truncated sim_truth_t ({e})") from None


def read_truth(path: str) -> dict[str, np.ndarray]:
    """Every CAHSOR_SIM_TRUTH message of a log as arrays sorted by time: t_s (seconds of the
    sensors' clock), terrain_id, training, reset, wheels_on_ground, sliding/roll/bumpiness (the
    simulator's own metrics), one array per SURFACE_FIELDS entry (ground under the chassis origin),
    and the world (world_set, world_seed) as scalars. Raises LogError when the log holds none."""
    t, tid, trn, rst, wheels, metr, props = [], [], [], [], [], [], []
    world = None
    for off, _, _, payload in iter_events(path, {TRUTH_CHANNEL}):
        r = decode_truth(payload, f"{path}: byte offset {off}")
        t.append(r.t_ns)
        tid.append(r.terrain_id)
        trn.append(r.training)
        rst.append(r.reset)
        wheels.append(r.wheels_on_ground)
        metr.append((r.sliding, r.roll, r.bumpiness))
        props.append(r.centre)
        if world is None:
            world = (r.world_set, r.world_seed)
    if not t:
        raise LogError(f"{path}: no {TRUTH_CHANNEL} messages (not a hunter-sim recording?)")
    order = np.argsort(np.asarray(t, np.int64), kind="stable")
    out = {
        "t_s": np.asarray(t, np.int64)[order] * 1e-9,
        "terrain_id": np.asarray(tid, np.int8)[order],
        "training": np.asarray(trn, bool)[order],
        "reset": np.asarray(rst, bool)[order],
        "wheels_on_ground": np.asarray(wheels, np.int8)[order],
        "metrics": np.asarray(metr, np.float64)[order],
    }
    p = np.asarray(props, np.float32)[order]
    for i, name in enumerate(SURFACE_FIELDS):
        out[name] = p[:, i]
    out["world_set"] = np.asarray(world[0])
    out["world_seed"] = np.asarray(world[1], np.int64)
    return out


# ---------------------------------------------------------------- writing (test fixtures)
def encode_truth(t_ns: int, terrain_id: int, training: bool, world_set: str, world_seed: int,
                 centre: tuple | None = None, metrics=(0.0, 0.0, 0.0), reset: bool = False,
                 wheels_on_ground: int = 4) -> bytes:
    """A sim_truth_t message (fingerprint first); fields the reader skips are zero."""
    centre = tuple(centre) if centre is not None else (0.0,) * len(SURFACE_FIELDS)
    name = TERRAINS[terrain_id].encode() + b"\0"
    ws = world_set.encode() + b"\0"
    surface = _SURFACE.pack(terrain_id, int(training), *centre)
    b = [SIM_TRUTH_FINGERPRINT,
         _FIXED_HEAD.pack(t_ns, *([0.0] * 3), 1.0, 0.0, 0.0, 0.0, *([0.0] * 12), *metrics),
         struct.pack(">I", len(name)), name,
         struct.pack(">bbb", int(training), wheels_on_ground, int(reset)),
         struct.pack(">I", len(ws)), ws, struct.pack(">qb", world_seed, terrain_id),
         surface, surface * 4, struct.pack(">4d", 0.0, 0.0, 0.0, 0.0)]
    return b"".join(b)


def write_log(path: str, events) -> None:
    """An lcm-logger file of (timestamp_us, channel, payload bytes) events."""
    with open(path, "wb") as f:
        for i, (ts, channel, payload) in enumerate(events):
            c = channel.encode()
            f.write(_HEADER.pack(SYNC, i, ts, len(c), len(payload)))
            f.write(c)
            f.write(payload)
