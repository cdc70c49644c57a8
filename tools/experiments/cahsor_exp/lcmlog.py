"""Reading lcm-logger recordings in pure Python (Debian has no python3-lcm).

The event format is lcm-logger's (LCM's eventlog.c): per event, big-endian, the sync word
0xEDA1DA01, the event number (int64), the receive time in microseconds (int64), the channel's
length (int32), the data's length (int32), the channel, the data. Messages are decoded with the
classes `lcm-gen -p` makes from the repository's own .lcm files (generated into a temporary
folder on first use), each chosen by the 8-byte fingerprint that starts every message, so a type
that a branch adds (filter_decision_t, plan_t, ...) decodes as soon as its .lcm file exists.
"""
import glob
import importlib
import os
import struct
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
SYNC = 0xEDA1DA01
_HEADER = struct.Struct(">IqqII")


class LogError(Exception):
    """A recording that cannot be read; the message names the file and the byte offset."""


def events(path, channels=None):
    """Yields (timestamp_us, channel, data) of every event of `path` whose channel is in
    `channels` (every event when None). A log cut inside an event (a logger stopped mid-write)
    ends at the last whole event; a bad sync word is an error naming its offset."""
    want = set(channels) if channels is not None else None
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        off = 0
        while off + _HEADER.size <= size:
            f.seek(off)
            sync, _num, ts, clen, dlen = _HEADER.unpack(f.read(_HEADER.size))
            if sync != SYNC:
                raise LogError("%s: byte %d: not an LCM log event (sync word 0x%08x)" % (path, off, sync))
            end = off + _HEADER.size + clen + dlen
            if end > size:
                return  # truncated last event
            channel = f.read(clen).decode("utf-8", "replace")
            if want is None or channel in want:
                yield ts, channel, f.read(dlen)
            off = end


def write_event(f, num, ts_us, channel, data):
    """Appends one event in lcm-logger's format (for tests that make synthetic recordings)."""
    ch = channel.encode()
    f.write(_HEADER.pack(SYNC, num, ts_us, len(ch), len(data)) + ch + data)


class Types:
    """The repository's LCM types, generated with lcm-gen -p, by fingerprint."""

    def __init__(self, lcm_files=None):
        files = lcm_files or sorted(
            p for p in glob.glob(os.path.join(ROOT, "**", "lcmtypes", "*.lcm"), recursive=True)
            if os.sep + "build" + os.sep not in os.path.relpath(p, ROOT) and
            not os.path.relpath(p, ROOT).startswith("build" + os.sep))
        self._dir = tempfile.TemporaryDirectory(prefix="cahsor-lcmpy-")
        p = subprocess.run(["lcm-gen", "-p", "--ppath", self._dir.name] + files,
                           capture_output=True, text=True)
        if p.returncode != 0:
            raise LogError("lcm-gen -p failed (%d): %s" % (p.returncode, p.stderr.strip()))
        sys.path.insert(0, self._dir.name)
        importlib.invalidate_caches()
        self.by_name = {}
        self.by_fingerprint = {}
        for pkg in sorted(os.listdir(self._dir.name)):
            pdir = os.path.join(self._dir.name, pkg)
            if not os.path.isdir(pdir):
                continue
            for fn in sorted(os.listdir(pdir)):
                if not fn.endswith(".py") or fn == "__init__.py":
                    continue
                name = fn[:-3]
                cls = getattr(importlib.import_module(pkg + "." + name), name)
                self.by_name[name] = cls
                self.by_fingerprint[cls._get_packed_fingerprint()] = cls

    def decode(self, data):
        """The message in `data`, or None when no type of the repository has its fingerprint."""
        cls = self.by_fingerprint.get(bytes(data[:8]))
        return cls.decode(data) if cls is not None else None


_TYPES = None


def types():
    """One Types per process (generation takes a few hundred ms)."""
    global _TYPES
    if _TYPES is None:
        _TYPES = Types()
    return _TYPES


def read(path, channels):
    """{channel: [(timestamp_us, message)]} for `channels` (messages of unknown types dropped)."""
    t = types()
    out = {c: [] for c in channels}
    for ts, ch, data in events(path, channels):
        m = t.decode(data)
        if m is not None:
            out[ch].append((ts, m))
    return out
