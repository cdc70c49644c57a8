"""The training code: statistics, views, augmentation, VICReg, the data-parallel gradient, that
the loops learn, and the whole study on the synthetic fixture down to the weight file."""

import json
import os
import shutil
import tempfile
import unittest

import numpy as np
import torch
import torch.multiprocessing as mp

from cahsor_nets import container, export
from cahsor_nets.nets import command_features, tron_loss
from cahsor_train import augment, dataset, loops, models, results, study, synthetic, tensors
from cahsor_train.dist import GatherWithGrad
from cahsor_train.loops import Hyper, predict_heads, train_heads
from cahsor_train.dist import Dist

torch.set_num_threads(1)


def small_split(tmp, name="train"):
    ds = dataset.load(os.path.join(tmp, name))
    dataset.attach_truth(ds, os.path.join(tmp, "logs"))
    ok = dataset.usable(ds)
    return tensors.make_split(name, ds, np.nonzero(ok)[0], dataset.persistence_source(ds))


class PiecesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp()
        synthetic.make(cls.tmp, seed=5, n_train=120, n_val=48, n_eval=40)
        cls.train = small_split(cls.tmp)
        cls.val = small_split(cls.tmp, "val")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp)

    def test_statistics_are_the_training_moments(self):
        s = tensors.statistics(self.train)
        np.testing.assert_allclose(s["speed_mean"], self.train.speed.double().mean(0).numpy(), rtol=1e-9)
        np.testing.assert_allclose(s["accel_std"], self.train.accel.reshape(-1, 3).double().std(0).numpy(), rtol=1e-6)
        f = command_features(self.train.cmd).double()
        np.testing.assert_allclose(s["cmd_std"], np.maximum(f.std(0).numpy(), 1e-3), rtol=1e-6)
        np.testing.assert_allclose(s["label_mean"], self.train.labels.double().mean(0).numpy(), rtol=1e-9)
        # What a rank adds (all_sum) counts: two "ranks" holding the same data give the same.
        s2 = tensors.statistics(self.train, lambda t: 2 * t)
        np.testing.assert_allclose(s2["gyro_std"], s["gyro_std"], rtol=1e-3)  # n - 1 of twice the rows

    def test_two_views_are_different_and_present(self):
        g = torch.Generator().manual_seed(0)
        views = torch.tensor([1, 2, 3, 3, 2] * 40)
        a, b = tensors.random_views(views, g, distinct=2)
        two = views >= 2
        self.assertTrue(bool((a[two] != b[two]).all()))
        self.assertTrue(bool(((a < views) & (b < views)).all()))
        self.assertEqual(set(a[views == 3].tolist()), {0, 1, 2})

    def test_augmentation(self):
        x = tensors.patch_batch(self.train, torch.arange(8), torch.zeros(8, dtype=torch.long))
        g1, g2 = torch.Generator().manual_seed(1), torch.Generator().manual_seed(1)
        a, b = augment.augment(x, g1), augment.augment(x, g2)
        self.assertTrue(torch.equal(a, b))
        self.assertEqual(a.shape, x.shape)
        self.assertGreaterEqual(float(a.min()), 0.0)
        self.assertLessEqual(float(a.max()), 1.0)
        self.assertGreater(float((a - x).abs().mean()), 0.01)
        self.assertTrue(torch.equal(augment.augment(x, g1, strength=0), x))

    def test_vicreg_is_sterlings(self):
        g = torch.Generator().manual_seed(2)
        z1, z2 = torch.randn(32, 6, generator=g), torch.randn(32, 6, generator=g) * 0.3
        a, b = z1.double().numpy(), z2.double().numpy()
        inv = ((a - b) ** 2).mean()
        std = sum(np.maximum(0, 1 - np.sqrt(x.var(0, ddof=1) + 1e-4)).mean() for x in (a, b))
        cov = 0.0
        for x in (a, b):
            c = np.cov(x, rowvar=False)
            cov += ((c ** 2).sum() - (np.diag(c) ** 2).sum()) / 6
        ref = 25 * inv + 25 * std + cov
        self.assertAlmostEqual(float(models.vicreg(z1.double(), z2.double())), ref, places=9)

    def test_heads_learn_the_terrain(self):
        # Oracle heads (terrain one-hot + command) on the fixture, whose labels follow the terrain
        # and the command: far below predicting the training mean (weighted MSE ≈ 1.1).
        s = tensors.statistics(self.train)
        oh = lambda sp: torch.nn.functional.one_hot(torch.from_numpy(sp.terrain.astype(np.int64)), 5).float()
        hp = Hyper(epochs=40, batch=32, lr=2e-3, weight_decay=0.0)
        h, r = train_heads(5, oh(self.train)[:, None], self.train.views, self.train, oh(self.val), self.val, s,
                           hp, Dist(), 1, "oracle", progress=False)
        yv = tensors.z_labels(self.val.labels, s)
        z = predict_heads(h, oh(self.val), self.val.cmd)
        loss = float(((z - yv) ** 2).mean(0) @ torch.tensor(models.HEAD_WEIGHTS))
        const = float(((yv - yv.mean(0)) ** 2).mean(0) @ torch.tensor(models.HEAD_WEIGHTS))
        self.assertLess(loss, 0.5 * const)
        self.assertEqual(min(r.history["val_loss"]), r.history["val_loss"][r.best_epoch])


def _ddp_worker(rank, world, path, x, out):
    os.environ["GLOO_SOCKET_IFNAME"] = "lo"
    torch.distributed.init_process_group("gloo", init_method=f"file://{path}", rank=rank, world_size=world)
    torch.manual_seed(0)
    lin = torch.nn.Linear(x.shape[1], 16).double()
    n = x.shape[0] // world
    xs = x[rank * n:(rank + 1) * n]
    z = lin(xs)
    z1, z2, zi = (GatherWithGrad.apply(t) for t in (z, z * 0.5 + 0.1 * torch.tanh(z), torch.sin(z)))
    tron_loss(z1, z2, zi).backward()
    g = lin.weight.grad.clone()
    torch.distributed.all_reduce(g)  # what DDP does: the mean over the ranks
    out[rank] = (g / world).numpy()
    torch.distributed.destroy_process_group()


class DataParallelTest(unittest.TestCase):
    def test_gathered_loss_gives_the_one_process_gradient(self):
        """Barlow Twins needs the whole batch: gathering the embeddings of both ranks with
        GatherWithGrad and averaging the gradients as DDP does equals one process on the batch."""
        x = torch.randn(24, 5, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
        torch.manual_seed(0)
        lin = torch.nn.Linear(5, 16).double()
        z = lin(x)
        tron_loss(z, z * 0.5 + 0.1 * torch.tanh(z), torch.sin(z)).backward()
        ref = lin.weight.grad.numpy()
        with tempfile.TemporaryDirectory() as d:
            out = mp.Manager().dict()
            mp.spawn(_ddp_worker, args=(2, os.path.join(d, "rdv"), x, out), nprocs=2, join=True)
        for r in range(2):
            np.testing.assert_allclose(out[r], ref, rtol=1e-9, atol=1e-12)


class StudyTest(unittest.TestCase):
    """The whole study on the fixture (a few variants): the weight file it writes is a valid
    trained file whose networks are the trained ones, and the page renders."""

    def test_study_to_weight_file_and_page(self):
        tmp = tempfile.mkdtemp()
        try:
            hashes = synthetic.make(tmp, seed=7, n_train=96, n_val=40, n_eval=48)
            out = os.path.join(tmp, "study")
            rc = study.main(["--data", tmp, "--logs", os.path.join(tmp, "logs"), "--out", out,
                             "--profile", "test", "--variants", "persistence,commands,oracle,e2e-i,tron-i,tron-vs,tron-vsi",
                             "--no-progress", "--threads", "1"])
            self.assertEqual(rc, 0)
            with open(os.path.join(out, "study.json")) as f:
                info = json.load(f)
            z = np.load(os.path.join(out, "study.npz"))
            for v in ("persistence", "commands", "oracle", "e2e-i", "tron-i", "tron-vs", "tron-vsi"):
                self.assertEqual(z[f"pred_{v}_eval"].shape, z["labels_eval"].shape)
                self.assertTrue(np.isfinite(z[f"pred_{v}_eval"]).all())
            # Persistence is the label at t: exact where the sample 0.4 s earlier is in the split.
            wf = container.read(os.path.join(out, "tron.cahw"))
            tensors_, prov = wf.tensors, wf.provenance
            self.assertEqual(prov["variant"], "tron")
            self.assertEqual(prov["head_sets"], ["vs", "i", "vsi"])
            self.assertEqual(prov["training"]["data_manifest_sha256"], hashes["train"])
            self.assertIn("vsi_heldout_location_mse_z", prov["training"]["metrics"])
            # The file computes what the study's heads predicted (PyTorch reading of the file).
            m = export.load_folded(tensors_).double()
            psi = torch.from_numpy(np.concatenate([z["tron_psi_vs_eval"], z["tron_psi_i_eval"]], 1)).double()
            cmd = torch.from_numpy(z["cmd_eval"]).double()
            with torch.no_grad():
                zz = m.heads_vsi.forward_z(psi, cmd).numpy()
            np.testing.assert_allclose(zz, z["pred_tron-vsi_eval"], rtol=1e-4, atol=1e-4)
            self.assertEqual(z["novelty_vsi_eval"].shape, (z["labels_eval"].shape[0],))
            self.assertIn("tron-ssl", info["history"])
            page = os.path.join(tmp, "page", "RESULTS.md")
            results.main(["--study", out, "--out", page])
            with open(page) as f:
                text = f.read()
            for s in ("Table 2 analog", "Per terrain", "novelty", "TRON VSI", "persistence"):
                self.assertIn(s, text)
            self.assertTrue(os.path.exists(os.path.join(tmp, "page", "results", "novelty.png")))
        finally:
            shutil.rmtree(tmp)

    def test_e2e_vs_weight_file(self):
        """e2e-vs becomes a weight file the planner can load: its encoder and heads in the vs
        slots, the other slots the base file's, variant end-to-end-vs with head set vs only."""
        tmp = tempfile.mkdtemp()
        try:
            synthetic.make(tmp, seed=9, n_train=96, n_val=40, n_eval=48)
            base = os.path.join(tmp, "base.cahw")
            export.export_random(3, base)
            out = os.path.join(tmp, "study")
            rc = study.main(["--data", tmp, "--logs", os.path.join(tmp, "logs"), "--out", out,
                             "--profile", "test", "--variants", "e2e-vs", "--e2e-base", base,
                             "--no-progress", "--threads", "1"])
            self.assertEqual(rc, 0)
            wf = container.read(os.path.join(out, "e2e_vs.cahw"))
            prov = wf.provenance
            self.assertEqual(prov["variant"], "end-to-end-vs")
            self.assertEqual(prov["head_sets"], ["vs"])
            self.assertIn("vs_heldout_location_mse_z", prov["training"]["metrics"])
            self.assertEqual(prov["training"]["unused_slots"]["from"], "base.cahw")
            b = container.read(base).tensors
            for name in ("inertia.", "projector.", "heads_i.", "heads_vsi."):
                keys = [k for k in b if k.startswith(name)]
                self.assertTrue(keys)
                for k in keys:
                    np.testing.assert_array_equal(wf.tensors[k], b[k])
            self.assertFalse(np.array_equal(wf.tensors["heads_vs.sliding.fc1.weight"],
                                            b["heads_vs.sliding.fc1.weight"]))
            # The file's vs encoder and heads predict what the study recorded for e2e-vs.
            z = np.load(os.path.join(out, "study.npz"))
            ev, _ = study.load_split("eval", os.path.join(tmp, "eval"), os.path.join(tmp, "logs"),
                                     out, Dist(), training=False, shard=False)
            m = export.load_folded(wf.tensors)
            rep = loops.encode(lambda p, sp, a, g: m.vs(p, sp), ev, False, 64, Dist(), True,
                               progress=False)
            zz = predict_heads(m.heads_vs, rep, ev.cmd).numpy()
            np.testing.assert_allclose(zz, z["pred_e2e-vs_eval"], rtol=1e-3, atol=1e-3)
        finally:
            shutil.rmtree(tmp)

    def test_level_views_are_compared_never_trained_on(self):
        import compare_level_cut as clc
        tmp = tempfile.mkdtemp()
        try:
            synthetic.make(tmp, seed=11, n_train=48, n_val=16, n_eval=40)
            logs, ev, lvl = (os.path.join(tmp, d) for d in ("logs", "eval", "level"))
            shutil.copytree(ev, lvl)
            man = os.path.join(lvl, "manifest.json")
            with open(man) as f:
                m = json.load(f)
            m["config"]["views"]["level"] = True
            with open(man, "w") as f:
                json.dump(m, f)
            with self.assertRaisesRegex(dataset.DatasetError, "views.level"):
                study.load_split("level", lvl, logs, tmp, Dist(), training=True, shard=False)
            w = os.path.join(tmp, "w.cahw")
            export.export_random(3, w)
            # The same patches: the same predictions, verdicts and novelty.
            r, _ = clc.compare(clc.load(ev, logs, False), clc.load(lvl, logs, True), w)
            self.assertGreater(len(r["index"]), 0)
            np.testing.assert_array_equal(r["z_imu"], r["z_level"])
            np.testing.assert_array_equal(r["novelty_imu"], r["novelty_level"])
            # Other patches for the first shard of the level copy: those samples differ, only they.
            sh = m["shards"][0]
            path = os.path.join(lvl, sh["dir"], "patches.npy")
            np.save(path, 255 - np.load(path))
            r, _ = clc.compare(clc.load(ev, logs, False), clc.load(lvl, logs, True), w)
            first = r["index"] < sh["first_sample"] + sh["samples"]
            self.assertTrue(first.any() and (~first).any())
            self.assertTrue((np.abs(r["z_imu"] - r["z_level"])[first].max(axis=1) > 0).all())
            np.testing.assert_array_equal(r["z_imu"][~first], r["z_level"][~first])
            with self.assertRaises(SystemExit):  # a dataset that is not what the flag says
                clc.load(ev, logs, True)
        finally:
            shutil.rmtree(tmp)

    def test_auc(self):
        self.assertEqual(results.auc([3, 4], [1, 2]), 1.0)
        self.assertEqual(results.auc([1, 2], [3, 4]), 0.0)
        self.assertEqual(results.auc([1, 2], [1, 2]), 0.5)
        rng = np.random.default_rng(0)
        p, n = rng.normal(1, 1, 300), rng.normal(0, 1, 400)
        ref = (p[:, None] > n[None]).mean() + 0.5 * (p[:, None] == n[None]).mean()
        self.assertAlmostEqual(results.auc(p, n), ref, places=12)


if __name__ == "__main__":
    unittest.main()
