"""Reader and writer of the cahsor weight-file container, format version 2 (models/FORMAT.md §1).

numpy only (no torch), so tests and tools that only inspect files stay fast.
"""

from __future__ import annotations

import json
import os
import re
import struct
import zlib
from dataclasses import dataclass

import numpy as np

MAGIC = b"CAHSORWT"
END_MAGIC = b"CEND"
FORMAT_VERSION = 2
HEADER_SIZE = 64
ENTRY_SIZE = 128
TRAILER_SIZE = 8
ALIGN = 64
NAME_BYTES = 80
MAX_NDIM = 4
DTYPE_FLOAT32 = 1
_NAME_RE = re.compile(rb"^[A-Za-z0-9_.]{1,79}$")
_HEADER = struct.Struct("<8sIIQQQQQQ")  # magic, version, count, table off/size, prov off/size, data, file size
_ENTRY = struct.Struct("<80sII4IQQII")
assert _HEADER.size == HEADER_SIZE and _ENTRY.size == ENTRY_SIZE


class WeightFileError(ValueError):
    """A malformed weight file; the message names the file, the byte offset and the tensor."""


@dataclass
class WeightFile:
    tensors: dict[str, np.ndarray]  # in file order, float32, read-only views are not kept
    provenance: dict

    @property
    def kind(self) -> str:
        return str(self.provenance.get("kind", ""))


def crc32(data: bytes | memoryview) -> int:
    """CRC-32/ISO-HDLC (zlib): reflected poly 0xEDB88320, init and final XOR 0xFFFFFFFF."""
    return zlib.crc32(data) & 0xFFFFFFFF


def _align(n: int) -> int:
    return (n + ALIGN - 1) // ALIGN * ALIGN


def _json_default(value):
    """numpy scalars and arrays in a provenance (e.g. training metrics) as JSON numbers/lists."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"provenance value {value!r} ({type(value).__name__}) is not JSON-serialisable")


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def _unique_keys(pairs: list) -> dict:
    """Duplicate keys are refused (the C++ reader does too): which one counts would be ambiguous."""
    out = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"duplicate key {k!r}")
        out[k] = v
    return out


JSON_MAX_DEPTH = 64


def _depth(value) -> int:
    if isinstance(value, dict):
        return 1 + max((_depth(v) for v in value.values()), default=0)
    if isinstance(value, list):
        return 1 + max((_depth(v) for v in value), default=0)
    return 0


def check_provenance(provenance, where: str = "provenance") -> None:
    """The container's rules for the provenance object (FORMAT.md §1.5): a JSON object with a
    string "kind", nested at most JSON_MAX_DEPTH deep; "format_version", where present, is this
    format's version."""
    if not isinstance(provenance, dict):
        raise WeightFileError(f"{where} is not a JSON object")
    if _depth(provenance) > JSON_MAX_DEPTH:
        raise WeightFileError(f"{where} is nested deeper than {JSON_MAX_DEPTH} levels")
    if not isinstance(provenance.get("kind"), str):
        raise WeightFileError(f"{where}: key 'kind' missing or not a string")
    if "format_version" in provenance and provenance["format_version"] != FORMAT_VERSION:
        raise WeightFileError(f"{where}: format_version {provenance['format_version']!r} differs from "
                              f"the header's {FORMAT_VERSION}")


def encode(tensors: dict[str, np.ndarray], provenance: dict) -> bytes:
    """Serialise tensors (any float array, stored as float32) and a provenance JSON object."""
    if not tensors:
        raise ValueError("a weight file needs at least one tensor")
    check_provenance(provenance)
    # allow_nan=False: NaN and Infinity are not JSON; the C++ reader would refuse them.
    prov = json.dumps(provenance, sort_keys=True, ensure_ascii=False, allow_nan=False,
                      default=_json_default).encode("utf-8")
    n = len(tensors)
    prov_off = HEADER_SIZE + ENTRY_SIZE * n
    data_off = _align(prov_off + len(prov))
    entries = []
    blobs = []
    off = data_off
    for name, value in tensors.items():
        raw = name.encode("ascii")
        if not _NAME_RE.match(raw):
            raise ValueError(f"tensor name {name!r} is not 1..79 characters of [A-Za-z0-9_.]")
        arr = np.ascontiguousarray(np.asarray(value, dtype="<f4"))
        if arr.ndim == 0:
            arr = arr.reshape(1)
        if arr.ndim > MAX_NDIM or arr.size == 0:
            raise ValueError(f"tensor {name}: shape {arr.shape} needs 1..4 non-empty dims")
        blob = arr.tobytes()
        shape = list(arr.shape) + [0] * (MAX_NDIM - arr.ndim)
        entries.append(_ENTRY.pack(raw, DTYPE_FLOAT32, arr.ndim, *shape, off, len(blob),
                                   crc32(blob), 0))
        blobs.append((off, blob))
        off = _align(off + len(blob))
    file_size = blobs[-1][0] + len(blobs[-1][1]) + TRAILER_SIZE
    out = bytearray(file_size)
    out[0:HEADER_SIZE] = _HEADER.pack(MAGIC, FORMAT_VERSION, n, HEADER_SIZE, ENTRY_SIZE * n,
                                      prov_off, len(prov), data_off, file_size)
    for i, e in enumerate(entries):
        out[HEADER_SIZE + i * ENTRY_SIZE:HEADER_SIZE + (i + 1) * ENTRY_SIZE] = e
    out[prov_off:prov_off + len(prov)] = prov
    for o, blob in blobs:
        out[o:o + len(blob)] = blob
    body = file_size - TRAILER_SIZE
    out[body:body + 4] = struct.pack("<I", crc32(memoryview(out)[:body]))
    out[body + 4:] = END_MAGIC
    return bytes(out)


def write(path: str, tensors: dict[str, np.ndarray], provenance: dict) -> None:
    data = encode(tensors, provenance)
    tmp = f"{path}.tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def decode(data: bytes, where: str = "<bytes>") -> WeightFile:
    """Parse and verify a whole file; raises WeightFileError naming what is wrong and where."""
    def fail(msg: str) -> WeightFileError:
        return WeightFileError(f"{where}: {msg}")

    size = len(data)
    if size < HEADER_SIZE + TRAILER_SIZE:
        raise fail(f"truncated: {size} bytes, a header and trailer need {HEADER_SIZE + TRAILER_SIZE}")
    (magic, version, count, table_off, table_size, prov_off, prov_size, data_off,
     file_size) = _HEADER.unpack_from(data, 0)
    if magic != MAGIC:
        raise fail(f"bad magic at byte 0: {magic!r}, expected {MAGIC!r}")
    if version != FORMAT_VERSION:
        raise fail(f"unsupported format version {version} at byte 8, this reader knows {FORMAT_VERSION}")
    if file_size != size:
        raise fail(f"header file_size (byte 56) says {file_size} bytes, file has {size} "
                   f"({'truncated' if size < file_size else 'trailing bytes'})")
    if count < 1 or table_off != HEADER_SIZE or table_size != count * ENTRY_SIZE:
        raise fail(f"bad tensor table: count {count} at byte 12, offset {table_off} at byte 16, "
                   f"size {table_size} at byte 24")
    if prov_off != table_off + table_size or prov_off + prov_size > size - TRAILER_SIZE:
        raise fail(f"bad provenance block: offset {prov_off} (byte 32), size {prov_size} (byte 40)")
    if data_off != _align(prov_off + prov_size):
        raise fail(f"bad data_offset {data_off} at byte 48, expected {_align(prov_off + prov_size)}")
    body = size - TRAILER_SIZE
    if data[body + 4:] != END_MAGIC:
        raise fail(f"bad end magic at byte {body + 4}: {bytes(data[body + 4:])!r}, expected {END_MAGIC!r}")
    entries = []
    names = set()
    prev_end = data_off
    for i in range(count):
        at = HEADER_SIZE + i * ENTRY_SIZE
        (raw, dtype, ndim, d0, d1, d2, d3, off, nbytes, tcrc, reserved) = _ENTRY.unpack_from(data, at)
        name_b = raw.split(b"\0", 1)[0]
        label = f"tensor #{i} ({name_b.decode('ascii', 'replace')!r}, entry at byte {at})"
        if len(name_b) == NAME_BYTES or raw[len(name_b):].strip(b"\0") or not _NAME_RE.match(name_b):
            raise fail(f"{label}: bad name field")
        name = name_b.decode("ascii")
        if name in names:
            raise fail(f"{label}: duplicate name")
        names.add(name)
        if dtype != DTYPE_FLOAT32:
            raise fail(f"{label}: unknown dtype {dtype} (only 1 = float32)")
        dims = [d0, d1, d2, d3]
        if not 1 <= ndim <= MAX_NDIM or any(d < 1 for d in dims[:ndim]) or any(dims[ndim:]):
            raise fail(f"{label}: bad shape ndim {ndim} dims {dims}")
        shape = tuple(dims[:ndim])
        if nbytes != 4 * int(np.prod(shape)):
            raise fail(f"{label}: nbytes {nbytes} does not match shape {shape}")
        if off % ALIGN or off < prev_end or off + nbytes > body:
            raise fail(f"{label}: data offset {off} (+{nbytes}) not 64-aligned, overlapping or "
                       f"outside [{prev_end}, {body})")
        if reserved:
            raise fail(f"{label}: reserved field is {reserved}, must be 0")
        prev_end = off + nbytes
        entries.append((name, shape, off, nbytes, tcrc, label))
    mv = memoryview(data)
    for name, shape, off, nbytes, tcrc, label in entries:
        got = crc32(mv[off:off + nbytes])
        if got != tcrc:
            raise fail(f"{label}: data checksum mismatch (stored {tcrc:#010x}, computed {got:#010x}) "
                       f"in bytes [{off}, {off + nbytes})")
    stored = struct.unpack_from("<I", data, body)[0]
    got = crc32(mv[:body])
    if stored != got:
        raise fail(f"file checksum mismatch at byte {body}: stored {stored:#010x}, computed {got:#010x} "
                   f"(header, table, provenance or padding damaged)")
    try:
        provenance = json.loads(bytes(data[prov_off:prov_off + prov_size]).decode("utf-8"),
                                parse_constant=_refuse_constant, object_pairs_hook=_unique_keys)
    except (UnicodeDecodeError, json.JSONDecodeError, ValueError) as e:
        raise fail(f"provenance at byte {prov_off} is not UTF-8 JSON: {e}") from None
    try:
        check_provenance(provenance, f"provenance at byte {prov_off}")
    except WeightFileError as e:
        raise fail(str(e)) from None
    tensors = {}
    for name, shape, off, nbytes, _, _ in entries:
        tensors[name] = np.frombuffer(data, dtype="<f4", count=nbytes // 4, offset=off).reshape(shape).copy()
    return WeightFile(tensors, provenance)


def read(path: str) -> WeightFile:
    with open(path, "rb") as f:
        return decode(f.read(), path)
