"""Writes the seed corpus of fuzz_weight_file (test/fuzz/corpus/weight_file/).

A few tiny valid files from the reference writer (tools/train/cahsor_nets/container.py), then
truncated and corrupted copies that each break one rule of models/FORMAT.md, so the fuzzer starts
next to every check. Run with Debian's python3 (numpy):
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


def main() -> None:
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(7)
    valid = {
        "one": container.encode({"w": np.array([1.5], dtype=np.float32)}, {}),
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
        "bad_version": bytes(refresh_crc(bytearray(base[:8] + struct.pack("<I", 2) + base[12:]))),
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
    for name, data in bad.items():
        with open(os.path.join(OUT, f"bad_{name}.cahw"), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main()
