"""Reading the builder's format (manifest, shards, checks), the truth join and the splits."""

import json
import os
import shutil
import tempfile
import unittest

import numpy as np

from cahsor_train import dataset, synthetic


class DatasetTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp()
        synthetic.make(cls.tmp, seed=3, n_train=80, n_val=20, n_eval=40)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def copy(self, name="train"):
        d = tempfile.mkdtemp(dir=self.tmp)
        dst = os.path.join(d, name)
        shutil.copytree(os.path.join(self.tmp, name), dst)
        return dst

    def test_loads_every_shard_in_order(self):
        ds = dataset.load(os.path.join(self.tmp, "train"), verify=True)
        self.assertEqual(len(ds), 80)
        self.assertEqual(ds.arrays["patches"].shape, (80, 3, 3, 64, 64))
        self.assertEqual(ds.arrays["patches"].dtype, np.uint8)
        self.assertEqual(list(np.unique(ds.log)), [0, 1])
        # Two logs, samples in manifest order: times restart with the second log.
        t = ds.arrays["time_s"]
        self.assertTrue((np.diff(t[ds.log == 0]) > 0).all())
        self.assertEqual(ds.horizon_s, 0.4)
        m, digest = dataset.read_manifest(os.path.join(self.tmp, "train"))
        self.assertEqual(ds.manifest_sha256, digest)
        part = dataset.load(os.path.join(self.tmp, "train"), shards=[1])
        self.assertEqual(len(part), m["shards"][1]["samples"])
        np.testing.assert_array_equal(part.arrays["labels"], ds.arrays["labels"][40:80])

    def test_refuses_other_format_version(self):
        d = self.copy()
        p = os.path.join(d, "manifest.json")
        m = json.load(open(p))
        m["format_version"] = 2
        json.dump(m, open(p, "w"))
        with self.assertRaisesRegex(dataset.DatasetError, "manifest.json: format 'cahsor-dataset' version 2"):
            dataset.load(d)

    def test_shape_and_hash_mismatch_name_the_file(self):
        d = self.copy()
        p = os.path.join(d, "manifest.json")
        m = json.load(open(p))
        m["shards"][0]["files"]["labels.npy"]["shape"] = [40, 4]
        json.dump(m, open(p, "w"))
        with self.assertRaisesRegex(dataset.DatasetError, r"shard-00000/labels.npy: <f4\[40, 3\], the manifest says <f4\[40, 4\]"):
            dataset.load(d)
        d = self.copy()
        f = os.path.join(d, "shard-00001", "accel.npy")
        b = bytearray(open(f, "rb").read())
        b[-1] ^= 0xFF
        open(f, "wb").write(b)
        dataset.load(d)  # sizes and shapes are fine
        with self.assertRaisesRegex(dataset.DatasetError, "shard-00001/accel.npy: SHA-256"):
            dataset.load(d, verify=True)

    def test_truth_join_and_cache(self):
        ds = dataset.load(os.path.join(self.tmp, "eval"))
        cache = os.path.join(tempfile.mkdtemp(dir=self.tmp), "truth.npz")
        dataset.attach_truth(ds, os.path.join(self.tmp, "logs"), cache)
        tr = ds.truth
        self.assertLessEqual(tr["truth_dt_s"].max(), 0.011)
        self.assertTrue((tr["terrain_id"] >= 0).all())
        # The synthetic truth's friction is the terrain's grip: the join put each sample on its type.
        for t in range(5):
            m = tr["terrain_id"] == t
            if m.any():
                self.assertLess(abs(np.median(tr["friction"][m]) - synthetic.GRIP[t]), 0.05)
        self.assertEqual(list(tr["training"]), list(tr["terrain_id"] < 3))
        self.assertEqual(sorted(set(tr["world_seed"])), [901, 902])
        self.assertEqual(list(tr["log_world_set"]), ["heldout_location"] * 2)
        again = dataset.truth_for(ds, "/nonexistent", cache)  # from the cache
        np.testing.assert_array_equal(again["terrain_id"], tr["terrain_id"])

    def test_missing_log_is_named(self):
        ds = dataset.load(os.path.join(self.tmp, "val"))
        with self.assertRaisesRegex(dataset.DatasetError, "log val_val_101.lcmlog is not in"):
            dataset.truth_for(ds, tempfile.mkdtemp(dir=self.tmp))

    def test_usable_and_persistence(self):
        ds = dataset.load(os.path.join(self.tmp, "train"))
        ok = dataset.usable(ds)
        self.assertFalse(ok[ds.flag_mask(["rollover"])].any())
        self.assertTrue((ds.arrays["view_count"][ok] >= 1).all())
        src = dataset.persistence_source(ds)
        t = ds.arrays["time_s"]
        have = src >= 0
        # The source's label time t' + Δ is this sample's time t, in the same log.
        np.testing.assert_allclose(t[src[have]] + ds.horizon_s, t[have], atol=1e-9)
        self.assertTrue((ds.log[src[have]] == ds.log[have]).all())
        # Every sample but the first Δ·rate of each log has one.
        self.assertEqual(int((~have).sum()), 2 * round(ds.horizon_s * ds.sample_rate_hz))

    def test_unknown_flag_is_named(self):
        ds = dataset.load(os.path.join(self.tmp, "val"))
        with self.assertRaisesRegex(dataset.DatasetError, "no flag 'wheelie'"):
            ds.flag_mask(["wheelie"])


if __name__ == "__main__":
    unittest.main()
