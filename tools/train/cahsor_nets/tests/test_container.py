"""Container format: round trip, layout rules of FORMAT.md §1, and rejection of damaged files."""

import json
import struct
import unittest
import zlib

import numpy as np

from cahsor_nets import container
from cahsor_nets.container import WeightFileError


def small_tensors():
    rng = np.random.default_rng(3)
    return {"a.weight": rng.normal(size=(3, 5)).astype(np.float32),
            "a.bias": rng.normal(size=3).astype(np.float32),
            "b.conv.weight": rng.normal(size=(2, 1, 3, 3)).astype(np.float32)}


class CrcTest(unittest.TestCase):
    def test_check_value(self):
        self.assertEqual(container.crc32(b"123456789"), 0xCBF43926)


class RoundTripTest(unittest.TestCase):
    def test_round_trip_and_layout(self):
        t = small_tensors()
        prov = {"kind": "cahsor-weights", "note": "ünïcode ok"}
        data = container.encode(t, prov)
        w = container.decode(data)
        self.assertEqual(list(w.tensors), list(t))
        for k in t:
            np.testing.assert_array_equal(w.tensors[k], t[k])
            self.assertEqual(w.tensors[k].dtype, np.float32)
        self.assertEqual(w.provenance, prov)
        self.assertEqual(w.kind, "cahsor-weights")
        # Layout facts the C++ loader relies on.
        magic, version, count, toff, tsize, poff, psize, doff, fsize = struct.unpack_from("<8sIIQQQQQQ", data)
        self.assertEqual((magic, version, count, toff, tsize), (b"CAHSORWT", 2, 3, 64, 384))
        self.assertEqual(poff, 64 + 384)
        self.assertEqual(json.loads(data[poff:poff + psize].decode("utf-8")), prov)
        self.assertEqual(doff % 64, 0)
        self.assertEqual(fsize, len(data))
        self.assertEqual(data[-4:], b"CEND")
        self.assertEqual(struct.unpack_from("<I", data, len(data) - 8)[0],
                         zlib.crc32(data[:-8]) & 0xFFFFFFFF)
        prev = doff
        for i, (name, arr) in enumerate(t.items()):
            e = struct.unpack_from("<80sII4IQQII", data, 64 + 128 * i)
            self.assertEqual(e[0].rstrip(b"\0").decode(), name)
            self.assertEqual(e[1:3], (1, arr.ndim))
            self.assertEqual(tuple(e[3:3 + arr.ndim]), arr.shape)
            self.assertTrue(all(d == 0 for d in e[3 + arr.ndim:7]))
            off, nbytes, crc = e[7], e[8], e[9]
            self.assertEqual(off % 64, 0)
            self.assertGreaterEqual(off, prev)
            self.assertEqual(nbytes, arr.nbytes)
            self.assertEqual(data[off:off + nbytes], arr.astype("<f4").tobytes())
            self.assertEqual(crc, zlib.crc32(arr.astype("<f4").tobytes()) & 0xFFFFFFFF)
            prev = off + nbytes

    def test_writer_refuses_bad_names_and_shapes(self):
        for bad in ("", "x" * 80, "a b", "a/b", "ä"):
            with self.assertRaises((ValueError, UnicodeEncodeError)):
                container.encode({bad: np.zeros(1)}, {"kind": "x"})
        with self.assertRaises(ValueError):
            container.encode({"x": np.zeros((1, 1, 1, 1, 2))}, {"kind": "x"})
        with self.assertRaises(ValueError):
            container.encode({"x": np.zeros((0, 3))}, {"kind": "x"})
        with self.assertRaises(ValueError):
            container.encode({}, {"kind": "x"})

    def test_writer_refuses_bad_provenance(self):
        t = small_tensors()
        for bad in ({}, {"kind": 3}, {"kind": "x", "format_version": 1}, {"kind": "x", "m": float("nan")}):
            with self.subTest(prov=bad), self.assertRaises(ValueError):
                container.encode(t, bad)


class DamagedFileTest(unittest.TestCase):
    def setUp(self):
        self.data = container.encode(small_tensors(), {"kind": "cahsor-weights"})

    def assert_rejected(self, data, *fragments):
        with self.assertRaises(WeightFileError) as cm:
            container.decode(data, "f.cahw")
        msg = str(cm.exception)
        self.assertTrue(msg.startswith("f.cahw: "), msg)
        for frag in fragments:
            self.assertIn(frag, msg)
        return msg

    def patched(self, at, fmt, value):
        d = bytearray(self.data)
        struct.pack_into(fmt, d, at, value)
        return bytes(d)

    def test_every_truncation_is_rejected(self):
        for n in range(len(self.data)):
            self.assert_rejected(self.data[:n])

    def test_trailing_bytes_rejected(self):
        self.assert_rejected(self.data + b"\0", "trailing bytes")

    def test_every_single_bit_flip_is_rejected(self):
        for i in range(len(self.data)):
            for bit in (0x01, 0x80):
                d = bytearray(self.data)
                d[i] ^= bit
                self.assert_rejected(bytes(d))

    def test_messages_name_the_fault(self):
        self.assert_rejected(b"XAHSORWT" + self.data[8:], "bad magic")
        self.assert_rejected(self.patched(8, "<I", 1), "format version 1", "knows 2")
        self.assert_rejected(self.patched(64 + 128 + 80, "<I", 2), "'a.bias'", "dtype 2")
        self.assert_rejected(self.patched(64 + 128 + 88, "<I", 4), "'a.bias'", "nbytes")
        # Damage to the second tensor's data names that tensor.
        off = struct.unpack_from("<Q", self.data, 64 + 128 + 104)[0]
        d = bytearray(self.data)
        d[off] ^= 0xFF
        self.assert_rejected(bytes(d), "'a.bias'", "data checksum mismatch")
        # Damage to the provenance is caught by the file checksum.
        d = bytearray(self.data)
        d[64 + 3 * 128 + 2] ^= 0x20
        self.assert_rejected(bytes(d), "file checksum mismatch")

    def test_provenance_rules(self):
        def with_prov(text: bytes) -> bytes:
            t = small_tensors()
            good = container.encode(t, {"kind": "k"})
            base = container.encode(t, {"kind": "k" + "x" * (len(text) - 13)}) if len(text) > 13 else good
            poff, psize = struct.unpack_from("<QQ", base, 32)
            self.assertEqual(psize, len(text))
            d = bytearray(base)
            d[poff:poff + psize] = text
            return bytes(d)

        def refresh(d: bytes) -> bytes:
            b = bytearray(d)
            struct.pack_into("<I", b, len(b) - 8, zlib.crc32(bytes(b[:-8])) & 0xFFFFFFFF)
            return bytes(b)

        for text, frag in ((b'{"kind": "a", "kind": "b"}', "duplicate key"), (b'{"kind": NaN, "x": 1}', "NaN"),
                           (b'["kind", "xxxxxxxxxxxxx"]', "not a JSON object"),
                           (b'{"kind": "a", "format_version": 1}', "format_version 1"),
                           (b'{"kind": "a", "d": ' + b"[" * 64 + b"]" * 64 + b"}", "nested deeper")):
            with self.subTest(text=text):
                self.assert_rejected(refresh(with_prov(text)), frag)

    def test_duplicate_names_rejected(self):
        d = bytearray(self.data)
        d[64 + 128:64 + 128 + 80] = d[64:64 + 80]
        self.assert_rejected(bytes(d), "duplicate name")


if __name__ == "__main__":
    unittest.main()
