"""Writes the seed corpus of fuzz_weight_file (test/fuzz/corpus/weight_file/).

A few tiny valid files from the reference writer (tools/train/cahsor_nets/container.py), then
truncated and corrupted copies that each break one rule of models/FORMAT.md, so the fuzzer starts
next to every check: the container's, the provenance JSON's, and the model metadata's (a file
with every metadata tensor, one novelty component each, and a weight file's provenance keys).
Run with Debian's python3 (numpy):
  /usr/bin/python3 test/fuzz/make_weight_file_corpus.py
"""

import os
import struct
import sys
import zlib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools", "train"))
from cahsor_nets import container  # noqa: E402

OUT = os.path.join(HERE, "corpus", "weight_file")


def refresh_crc(b: bytearray) -> bytearray:
    body = len(b) - container.TRAILER_SIZE
    b[body:body + 4] = struct.pack("<I", zlib.crc32(bytes(b[:body])))
    return b


def metadata_file() -> tuple[dict, dict]:
    """Every metadata tensor of FORMAT.md §3.8-3.9 (Q = 2 levels, k = 1 component) and a weight
    file's provenance: ModelMetadata::from accepts it; the model loader then misses networks."""
    prov = {"kind": "cahsor-weights", "format_version": 2, "variant": "random",
            "head_sets": ["vs", "i", "vsi"], "command_period_s": 0.02,
            "training": {"git_commit": "0" * 40, "data_manifest_sha256": "none",
                         "seeds": {"weights": 7}, "metrics": {}}}
    t = {"stats.quantile_levels": np.array([0.5, 0.99]),
         "labels.quantiles": np.array([[0.1, 0.3], [1.0, 2.0], [5.0, 9.0]]),
         "labels.default_thresholds": np.array([0.3, 2.0, 9.0])}
    for kind, r in (("vs", 512), ("i", 512), ("vsi", 1024)):
        comp = np.zeros((1, r))
        comp[0, 0] = 1.0
        t.update({f"novelty_{kind}.mean": np.full(r, 0.01), f"novelty_{kind}.components": comp,
                  f"novelty_{kind}.variances": np.array([0.5]),
                  f"novelty_{kind}.residual_variances": np.full(r, 0.002),
                  f"novelty_{kind}.quantiles": np.array([20.0, 30.0]),
                  f"novelty_{kind}.default_threshold": np.array([30.0])})
    return prov, t


def prov_replace(data: bytes, old: bytes, new: bytes) -> bytes:
    """A same-length edit of the provenance text, file CRC refreshed."""
    assert len(old) == len(new) and old in data
    return bytes(refresh_crc(bytearray(data.replace(old, new, 1))))


def prov_bytes(base: bytes, text: bytes) -> bytes:
    """base with its provenance block replaced by text (any bytes), offsets and CRC made right."""
    b = bytearray(base)
    count = struct.unpack_from("<I", b, 12)[0]
    poff, psize, doff = struct.unpack_from("<QQQ", b, 32)
    new_doff = (poff + len(text) + 63) // 64 * 64
    out = bytearray(b[:poff]) + text + b"\0" * (new_doff - poff - len(text)) + b[doff:]
    shift = new_doff - doff
    struct.pack_into("<QQ", out, 40, len(text), new_doff)
    struct.pack_into("<Q", out, 56, len(out))
    for i in range(count):
        e = container.HEADER_SIZE + i * container.ENTRY_SIZE + 104
        struct.pack_into("<Q", out, e, struct.unpack_from("<Q", out, e)[0] + shift)
    return bytes(refresh_crc(out))


def main() -> None:
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(7)
    valid = {
        "one": container.encode({"w": np.array([1.5], dtype=np.float32)}, {"kind": "x"}),
        "four_dims": container.encode(
            {
                "vs.vision.block1.conv.weight": rng.standard_normal((2, 1, 3, 3)),
                "vs.vision.block1.bn.scale": rng.standard_normal(2),
                "vs.vision.block1.bn.shift": rng.standard_normal(2),
            },
            {"kind": "cahsor-weights", "source": {"type": "random", "seed": 7}},
        ),
        "heads": container.encode(
            {
                "heads_vs.cmd_mean": rng.standard_normal(2),
                "heads_vs.cmd_std": rng.uniform(0.5, 2, 2),
                "heads_vs.sliding.fc1.weight": rng.standard_normal((3, 4)),
                "heads_vs.sliding.fc1.bias": rng.standard_normal(3),
                "heads_vs.sliding.ln.weight": rng.standard_normal((1, 2, 2)),
            },
            {"kind": "cahsor-golden"},
        ),
    }
    meta_prov, meta_tensors = metadata_file()
    valid["metadata"] = container.encode(meta_tensors, meta_prov)
    for name, data in valid.items():
        container.decode(data, name)  # the reference reader accepts every valid seed
        with open(os.path.join(OUT, f"valid_{name}.cahw"), "wb") as f:
            f.write(data)

    base = bytearray(valid["four_dims"])
    entry1 = container.HEADER_SIZE + container.ENTRY_SIZE  # second table entry
    data_off = struct.unpack_from("<Q", base, 48)[0]
    bad = {
        "truncated_half": bytes(base[: len(base) // 2]),
        "truncated_trailer": bytes(base[:-4]),
        "extended": bytes(base) + b"\0" * 64,
        "bad_magic": bytes(refresh_crc(bytearray(b"CAHSORWX" + base[8:]))),
        "bad_version": bytes(refresh_crc(bytearray(base[:8] + struct.pack("<I", 1) + base[12:]))),
        "bad_end_magic": bytes(base[:-4] + b"CENX"),
        "file_crc": bytes(base[:-8] + bytes([base[-8] ^ 1]) + base[-7:]),
    }

    def patched(offset: int, fmt: str, value: int, crc: bool = True) -> bytes:
        b = bytearray(base)
        struct.pack_into(fmt, b, offset, value)
        return bytes(refresh_crc(b) if crc else b)

    bad["count_huge"] = patched(12, "<I", 100000)
    # provenance_offset + provenance_size wraps past 2^64 to 191, so data_offset 192 looks right.
    one = bytearray(valid["one"])
    struct.pack_into("<QQ", one, 40, 2**64 - 1, 192)
    bad["prov_size_wraps"] = bytes(refresh_crc(one))
    bad["data_offset"] = patched(48, "<Q", data_off + 64)
    bad["dtype"] = patched(entry1 + 80, "<I", 2)
    bad["ndim"] = patched(entry1 + 84, "<I", 5)
    bad["zero_dim"] = patched(entry1 + 88, "<I", 0)
    bad["unused_dim"] = patched(entry1 + 92, "<I", 1)
    bad["offset_past_end"] = patched(entry1 + 104, "<Q", len(base))
    bad["offset_overlap"] = patched(entry1 + 104, "<Q", data_off)
    bad["nbytes"] = patched(entry1 + 112, "<Q", 12)
    bad["tensor_crc"] = patched(entry1 + 120, "<I", 0)
    bad["reserved"] = patched(entry1 + 124, "<I", 1)
    dup = bytearray(base)
    dup[entry1:entry1 + 80] = base[container.HEADER_SIZE:container.HEADER_SIZE + 80]
    bad["duplicate_name"] = bytes(refresh_crc(dup))
    name = bytearray(base)
    name[entry1 + 3] = ord("-")
    bad["name_char"] = bytes(refresh_crc(name))
    # Provenance JSON and weight-file keys (each breaks one rule of FORMAT.md §1.5).
    bad["json_syntax"] = prov_bytes(valid["one"], b'{"kind": "x",}')
    bad["json_duplicate"] = prov_bytes(valid["one"], b'{"kind": "x", "kind": "y"}')
    bad["json_nan"] = prov_bytes(valid["one"], b'{"kind": "x", "v": NaN}')
    bad["json_utf8"] = prov_bytes(valid["one"], b'{"kind": "\xc3\x28"}')
    bad["json_deep"] = prov_bytes(valid["one"], b'{"kind": "x", "d": ' + b"[" * 70 + b"]" * 70 + b"}")
    for key, value in (("variant", "Not OK"), ("head_sets", ["vs", "vs"]), ("command_period_s", 0),
                       ("training", {"git_commit": "x"}), ("format_version", 1)):
        bad[f"key_{key}"] = container.encode(meta_tensors, dict(meta_prov, **{key: value})) \
            if key != "format_version" else prov_replace(valid["metadata"], b'"format_version": 2',
                                                         b'"format_version": 1')
    for name, index, value in (("novelty_vs.variances", 0, 0.0), ("stats.quantile_levels", 1, 0.2),
                               ("labels.quantiles", 1, -1.0), ("novelty_i.components", 0, 0.5),
                               ("labels.default_thresholds", 2, float("nan"))):
        t = dict(meta_tensors)
        t[name] = t[name].copy()
        t[name].reshape(-1)[index] = value
        bad[f"meta_{name.replace('.', '_')}"] = container.encode(t, meta_prov)
    for name, data in bad.items():
        with open(os.path.join(OUT, f"bad_{name}.cahw"), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
