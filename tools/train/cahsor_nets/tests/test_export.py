"""Export: BN folding, the FORMAT.md description, file round trip, checkpoints, golden files."""

import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np
import torch

from cahsor_nets import container, export, golden, metadata
from cahsor_nets.nets import CahsorNets, randomize_
from cahsor_nets.tests.format_reference import FileNets

TRAIN_DIR = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
REPO = os.path.dirname(os.path.dirname(TRAIN_DIR))
KERNELS = os.path.join(REPO, "test", "data", "models", "kernels.cahw")
F64 = torch.float64


def close(test, got, ref, rel=1e-9):
    got, ref = np.asarray(got, np.float64), np.asarray(ref, np.float64)
    test.assertEqual(got.shape, ref.shape)
    err = np.abs(got - ref).max()
    test.assertLessEqual(err, rel * np.abs(ref).max(), f"max err {err} vs max {np.abs(ref).max()}")


class ExportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        cls.model = randomize_(CahsorNets(), 3).eval()
        cls.tensors = export.folded_tensors(cls.model)
        rng = np.random.default_rng(4)
        cls.patch = rng.uniform(0, 1, (3, 3, 64, 64)).astype(np.float32)
        cls.speed = golden.speeds(rng, 3)
        cls.accel = golden.imu_windows(rng, 3, True)
        cls.gyro = golden.imu_windows(rng, 3, False)
        cls.cmd = golden.commands(rng, 3)
        cls.meta = metadata.synthetic_metadata(3, "0123abc")

    def unfolded64(self):
        return randomize_(CahsorNets(), 3).double().eval()

    def test_names_are_state_dict_keys_with_bn_folded(self):
        keys = list(self.model.state_dict())
        names = list(self.tensors)
        self.assertFalse(any(k.endswith(("running_mean", "running_var", "num_batches_tracked")) for k in names))
        self.assertEqual(sum(n.endswith(".scale") for n in names), 12)  # one BN per conv
        plain = [k for k in keys if not any(k.startswith(p + ".") for p in
                                           [n[:-6] for n in names if n.endswith(".scale")])]
        self.assertEqual([n for n in names if not n.endswith((".scale", ".shift"))], plain)
        for n, a in self.tensors.items():
            self.assertEqual(a.dtype, np.float32, n)
        self.assertEqual(self.tensors["vs.vision.block4.conv.weight"].shape, (64, 32, 5, 5))
        self.assertEqual(self.tensors["heads_vsi.roll.fc1.weight"].shape, (256, 1034))
        self.assertEqual(self.tensors["heads_vsi.roll.ln.weight"].shape, (1024,))
        self.assertEqual(self.tensors["heads_i.cmd_std"].shape, (10,))
        self.assertEqual(self.tensors["inertia.accel.fc1.weight"].shape, (128, 603))

    def test_bn_fold_equals_unfolded_module_in_eval_mode(self):
        ref = self.unfolded64()
        folded = export.load_folded(self.tensors, F64)
        p, s = torch.from_numpy(self.patch).double(), torch.from_numpy(self.speed).double()
        with torch.no_grad():
            for a, b in zip(folded.vs.vision.stages(p), ref.vs.vision.stages(p)):
                close(self, a, b, 1e-6)  # float32 rounding of scale/shift only
            close(self, folded.vs(p, s), ref.vs(p, s), 1e-6)
        bn = ref.vs.vision.skip3.bn2
        scale = self.tensors["vs.vision.skip3.bn2.scale"]
        np.testing.assert_allclose(scale, (bn.weight / torch.sqrt(bn.running_var + 1e-5)).detach().numpy(),
                                   rtol=1e-6)

    def test_format_description_matches_modules(self):
        """FileNets follows FORMAT.md alone; it must agree with the modules on every network."""
        f = FileNets(self.tensors)
        m = export.load_folded(self.tensors, F64)
        d = lambda a: torch.from_numpy(np.asarray(a)).double()  # noqa: E731
        p, s, acc, gyr, cmd = map(d, (self.patch, self.speed, self.accel, self.gyro, self.cmd))
        with torch.no_grad():
            close(self, f.vision(p), m.vs.vision(p))
            close(self, f.speed(s), m.vs.speed(s))
            close(self, f.vs(p, s), m.vs(p, s))
            close(self, f.psd_features(acc, "accel"),
                  m.inertia.psd_features(acc, m.inertia.accel_mean, m.inertia.accel_std))
            close(self, f.inertia(acc, gyr), m.inertia(acc, gyr))
            rep = m.vs(p, s)
            close(self, f.projector(rep), m.projector(rep))
            close(self, f.heads("heads_vs", rep, cmd), m.heads_vs(rep, cmd))
            close(self, f.heads("heads_i", rep, cmd), m.heads_i(rep, cmd))
            vsi = torch.cat([rep, m.inertia(acc, gyr)], -1)
            close(self, f.heads("heads_vsi", vsi, cmd), m.heads_vsi(vsi, cmd))

    def test_file_round_trip(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "m.cahw")
            export.export(self.model, path, self.meta, {"type": "random", "seed": 3})
            w = container.read(path)
        self.assertEqual(w.kind, "cahsor-weights")
        self.assertEqual(w.provenance["format_version"], 2)
        self.assertEqual(w.provenance["source"], {"type": "random", "seed": 3})
        self.assertEqual(w.provenance["variant"], "random")
        self.assertEqual(w.provenance["head_sets"], ["vs", "i", "vsi"])
        self.assertEqual(w.provenance["training"]["git_commit"], "0123abc")
        self.assertEqual(w.provenance["command_period_s"], 0.02)
        net = export.network_tensors(w.tensors)
        self.assertEqual(list(net), list(self.tensors))
        for k in self.tensors:
            np.testing.assert_array_equal(w.tensors[k], self.tensors[k])
        # The metadata tensors follow the networks, in the order of FORMAT.md §3.8-3.9.
        meta_names = [k for k in w.tensors if k not in net]
        self.assertEqual(meta_names, list(metadata.metadata_tensors(self.meta)))
        self.assertEqual(list(w.tensors)[-len(meta_names):], meta_names)
        back = metadata.metadata_from_tensors(w.tensors, w.provenance)
        again = metadata.metadata_tensors(back)
        for k, v in again.items():
            np.testing.assert_array_equal(v, w.tensors[k])

    def test_random_export_is_marked_random(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "r.cahw")
            export.export_random(5, path)
            w = container.read(path)
        self.assertEqual(w.provenance["variant"], metadata.RANDOM_VARIANT)
        self.assertEqual(w.provenance["training"]["data_manifest_sha256"], "none")
        self.assertEqual(w.provenance["training"]["seeds"]["weights"], 5)

    def test_export_refuses_incomplete_metadata(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "x.cahw")
            for key in ("variant", "head_sets", "training", "command_period_s"):
                bad = {k: v for k, v in self.meta.items() if k != key}
                with self.subTest(key=key), self.assertRaisesRegex(ValueError, key):
                    export.export(self.model, path, bad, {"type": "random", "seed": 3})
            bad = dict(self.meta, training={k: v for k, v in self.meta["training"].items() if k != "metrics"})
            with self.assertRaisesRegex(ValueError, "training.metrics"):
                export.export(self.model, path, bad, {"type": "random", "seed": 3})
            self.assertFalse(os.path.exists(path))

    def test_load_folded_refuses_wrong_set_or_shape(self):
        t = dict(self.tensors)
        del t["heads_i.roll.fc3.bias"]
        with self.assertRaisesRegex(ValueError, "heads_i.roll.fc3.bias"):
            export.load_folded(t)
        t = dict(self.tensors)
        t["vs.fc1.weight"] = np.zeros((512, 1023), np.float32)
        with self.assertRaisesRegex(ValueError, "vs.fc1.weight"):
            export.load_folded(t)

    def test_negative_golden_sets_are_refused(self):
        """The Python side refuses every defect the C++ loader must refuse, naming the tensor."""
        full = export.file_tensors(self.model, self.meta)
        names = {"bad_shape": "heads_vsi.bumpiness.fc1.weight", "missing_tensor": "heads_i.roll.fc3.bias",
                 "extra_tensor": "heads_vs.roll.fc4.weight", "nan": "vs.fc2.bias"}
        for defect, bad in golden.bad_weight_sets(full).items():
            with self.subTest(defect=defect), self.assertRaises(ValueError) as cm:
                export.load_folded(bad)
            self.assertIn(names[defect], str(cm.exception))
        for defect, prov in golden.bad_provenances(export.provenance({"type": "random"}, self.meta)).items():
            with self.subTest(defect=defect), self.assertRaises((ValueError, KeyError)):
                metadata.validate_json_fields(prov)

    def test_refuses_non_finite_weights(self):
        m = randomize_(CahsorNets(), 3).eval()
        with torch.no_grad():
            m.heads_vs.roll.fc2.bias[3] = float("nan")
        with self.assertRaisesRegex(ValueError, "heads_vs.roll.fc2.bias"):
            export.folded_tensors(m)

    def test_checkpoint_cli(self):
        meta = dict(self.meta, variant="tron", head_sets=["vs", "vsi"],
                    training={"git_commit": "feedbeef", "data_manifest_sha256": "ab" * 32,
                              "seeds": {"tron": 1, "heads": 2}, "metrics": {"val_mse": np.float64(0.25)}})
        # Statistics as torch tensors, as a trainer may save them.
        meta["novelty"] = {k: {f: torch.as_tensor(np.asarray(v)) for f, v in s.items()}
                           for k, s in meta["novelty"].items()}
        with tempfile.TemporaryDirectory() as tmp:
            ckpt, out = os.path.join(tmp, "c.pt"), os.path.join(tmp, "c.cahw")
            torch.save({"state_dict": self.model.state_dict(), "metadata": meta}, ckpt)
            env = dict(os.environ, PYTHONPATH=TRAIN_DIR)
            subprocess.run([sys.executable, "-m", "cahsor_nets.export", "--checkpoint", ckpt, "--out", out],
                           check=True, env=env, capture_output=True)
            w = container.read(out)
            torch.save({"state_dict": self.model.state_dict(), "metadata": self.meta}, ckpt)
            r = subprocess.run([sys.executable, "-m", "cahsor_nets.export", "--checkpoint", ckpt, "--out", out],
                               env=env, capture_output=True, text=True)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("reserved", r.stderr)
            torch.save({"state_dict": self.model.state_dict()}, ckpt)
            with self.assertRaisesRegex(ValueError, "metadata"):
                export.load_checkpoint(ckpt)
        self.assertEqual(w.provenance["source"]["type"], "checkpoint")
        self.assertEqual(len(w.provenance["source"]["sha256"]), 64)
        self.assertEqual(w.provenance["variant"], "tron")
        self.assertEqual(w.provenance["head_sets"], ["vs", "vsi"])
        self.assertEqual(w.provenance["training"]["metrics"], {"val_mse": 0.25})
        for k in self.tensors:
            np.testing.assert_array_equal(w.tensors[k], self.tensors[k])
        np.testing.assert_array_equal(w.tensors["novelty_vs.components"],
                                      np.asarray(self.meta["novelty"]["vs"]["components"], np.float32))


class GoldenTest(unittest.TestCase):
    def test_network_vectors_agree_with_format_reading(self):
        tensors = export.file_tensors(export.random_model(7), metadata.synthetic_metadata(7))
        g = golden.network_vectors(tensors, 7)
        f = FileNets(tensors)
        d = lambda k: torch.from_numpy(g[k].astype(np.float64))  # noqa: E731
        with torch.no_grad():
            close(self, f.vs(d("golden.vs.in_patch"), d("golden.vs.in_speed")), g["golden.vs.out"], 1e-6)
            close(self, f.inertia(d("golden.inertia.in_accel"), d("golden.inertia.in_gyro")),
                  g["golden.inertia.out"], 1e-6)
            close(self, f.psd(d("golden.psd.in")), g["golden.psd.out"], 1e-6)
            idx = torch.from_numpy(g["golden.query.in_patch_index"].astype(np.int64))
            psi = f.vs(d("golden.query.in_patch")[idx], d("golden.query.in_speed"))
            close(self, f.heads("heads_vs", psi, d("golden.query.in_cmd")), g["golden.query.out"], 1e-6)
            rep = torch.cat([f.vs(d("golden.shared.in_patch"), d("golden.shared.in_speed")),
                             f.inertia(d("golden.shared.in_accel"), d("golden.shared.in_gyro"))], -1)
            rows = torch.cat([d("golden.shared.in_cmd"), d("golden.shared.in_history").expand(100, -1)], -1)
            close(self, f.heads("heads_vsi", rep.expand(100, -1), rows), g["golden.shared.out"], 1e-6)
            for kind in ("vs", "i", "vsi"):
                close(self, f.novelty(kind, d(f"golden.novelty_{kind}.in")),
                      g[f"golden.novelty_{kind}.out"], 1e-6)
        for k, a in g.items():
            self.assertTrue(np.isfinite(a).all(), k)
            self.assertEqual(a.dtype, np.float32, k)

    def test_committed_kernel_vectors_are_current(self):
        w = container.read(KERNELS)
        self.assertEqual(w.kind, "cahsor-kernels")
        fresh = golden.kernel_vectors()
        self.assertEqual(list(w.tensors), list(fresh))
        for k in fresh:  # equal up to float32 rounding of a float64 result (BLAS may differ)
            close(self, w.tensors[k], fresh[k], 1e-6)


if __name__ == "__main__":
    unittest.main()
