"""The truth reader: our sim_truth_t decoding against lcm-gen's own Python for the type in
tools/sim/lcmtypes, and the event-log framing (truncated tail, damage named by byte offset)."""

import glob
import importlib
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from cahsor_train import lcmlog

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.abspath(__file__))))))
TYPES = sorted(glob.glob(os.path.join(REPO, "tools", "sim", "lcmtypes", "*.lcm")))


class LcmGenTest(unittest.TestCase):
    """lcm-gen (liblcm-bin, tools/install-deps) generates the reference decoder of the real type."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        subprocess.run(["lcm-gen", "--python", "--ppath", cls.tmp.name, *TYPES], check=True,
                       capture_output=True)
        sys.path.insert(0, cls.tmp.name)
        for m in [m for m in sys.modules if m == "cahsor" or m.startswith("cahsor.")]:
            del sys.modules[m]
        cls.gen = importlib.import_module("cahsor.sim_truth_t").sim_truth_t
        cls.surface = importlib.import_module("cahsor.sim_surface_t").sim_surface_t

    @classmethod
    def tearDownClass(cls):
        sys.path.remove(cls.tmp.name)
        for m in [m for m in sys.modules if m == "cahsor" or m.startswith("cahsor.")]:
            del sys.modules[m]
        cls.tmp.cleanup()

    def test_fingerprint_is_the_types(self):
        self.assertEqual(self.gen._get_packed_fingerprint(), lcmlog.SIM_TRUTH_FINGERPRINT)

    def test_generated_message_decodes(self):
        m = self.gen()
        m.t_ns = 1234567890123
        m.terrain, m.terrain_id, m.training_terrain = "mud", 4, False
        m.world_set, m.world_seed = "heldout_location", 903
        m.wheels_on_ground, m.reset = 3, True
        m.sliding_mps, m.roll_metric, m.bumpiness = 0.25, 3.5, 42.0
        m.centre = self.surface()
        m.centre.terrain_id, m.centre.training = 4, False
        m.centre.friction, m.centre.wetness, m.centre.dust = 0.3125, 0.75, 0.125
        m.wheel = [self.surface() for _ in range(4)]
        r = lcmlog.decode_truth(m.encode(), "test")
        self.assertEqual(r.t_ns, m.t_ns)
        self.assertEqual((r.terrain_id, r.training, r.world_set, r.world_seed), (4, False, "heldout_location", 903))
        self.assertEqual((r.wheels_on_ground, r.reset), (3, True))
        self.assertEqual((r.sliding, r.roll, r.bumpiness), (0.25, 3.5, 42.0))
        f = dict(zip(lcmlog.SURFACE_FIELDS, r.centre))
        self.assertEqual((f["friction"], f["wetness"], f["dust"]), (0.3125, 0.75, 0.125))

    def test_our_encoder_is_what_lcm_gen_decodes(self):
        b = lcmlog.encode_truth(99, 2, True, "train", 5, tuple(0.5 * i for i in range(11)), (1.0, 2.0, 3.0))
        m = self.gen.decode(b)
        self.assertEqual((m.t_ns, m.terrain, m.terrain_id, m.world_set, m.world_seed), (99, "rocks", 2, "train", 5))
        self.assertEqual((m.centre.friction, m.centre.dust), (0.0, 5.0))
        self.assertEqual(m.bumpiness, 3.0)


class LogFramingTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.tmp.name, "x.lcmlog")
        ev = []
        for k in range(10):
            ev.append((k, lcmlog.TRUTH_CHANNEL,
                       lcmlog.encode_truth(int(1e9 + k * 5e6), k % 5, k % 5 < 3, "val", 101)))
            ev.append((k, "CAHSOR_IMU_RAW", b"\x01\x02\x03"))
        lcmlog.write_log(self.path, ev)

    def tearDown(self):
        self.tmp.cleanup()

    def test_reads_every_truth_event_sorted(self):
        t = lcmlog.read_truth(self.path)
        self.assertEqual(len(t["t_s"]), 10)
        np.testing.assert_allclose(t["t_s"], 1.0 + np.arange(10) * 5e-3)
        self.assertEqual(list(t["terrain_id"]), [k % 5 for k in range(10)])
        self.assertEqual(str(t["world_set"]), "val")

    def test_truncated_tail_ends_the_log(self):
        # Cut into the last truth event (the log ends with a 45-byte IMU event after it).
        size = os.path.getsize(self.path)
        with open(self.path, "r+b") as f:
            f.truncate(size - 45 - 5)
        self.assertEqual(len(lcmlog.read_truth(self.path)["t_s"]), 9)

    def test_damage_is_named_by_offset(self):
        with open(self.path, "r+b") as f:
            data = bytearray(f.read())
            second = data.find(b"\xed\xa1\xda\x01", 4)
            data[second] = 0
            f.seek(0)
            f.write(data)
        with self.assertRaisesRegex(lcmlog.LogError, f"byte offset {second}"):
            lcmlog.read_truth(self.path)

    def test_other_type_on_the_channel_is_refused(self):
        bad = b"\x00" * 8 + lcmlog.encode_truth(1, 0, True, "val", 1)[8:]
        lcmlog.write_log(self.path, [(0, lcmlog.TRUTH_CHANNEL, bad)])
        with self.assertRaisesRegex(lcmlog.LogError, "fingerprint"):
            lcmlog.read_truth(self.path)

    def test_log_without_truth_is_refused(self):
        lcmlog.write_log(self.path, [(0, "CAHSOR_IMU_RAW", b"\x00")])
        with self.assertRaisesRegex(lcmlog.LogError, "no CAHSOR_SIM_TRUTH"):
            lcmlog.read_truth(self.path)


if __name__ == "__main__":
    unittest.main()
