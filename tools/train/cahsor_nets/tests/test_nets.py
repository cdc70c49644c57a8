"""Network shapes and sizes (the paper; the authors' TRON/model/tron_model.py), heads, Barlow loss."""

import unittest

import torch

from cahsor_nets.nets import (CMD_FEATURES, CMD_RAW, CahsorNets, KinodynamicHeads, barlow_loss,
                              command_features, parameter_count, randomize_, tron_loss)


class ShapesTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        torch.set_num_threads(1)
        cls.m = randomize_(CahsorNets(), 5).eval()

    def test_parameter_counts_match_the_original(self):
        m = self.m
        self.assertEqual(parameter_count(m.vs.vision) - parameter_count(m.vs.vision.fc), 155_816)
        self.assertEqual(parameter_count(m.vs.vision.fc), 131_584)
        self.assertEqual(parameter_count(m.vs.speed), 66_432)
        self.assertEqual(parameter_count(m.vs), 1_141_288)
        self.assertEqual(parameter_count(m.inertia), 745_984)
        self.assertEqual(parameter_count(m.projector), 1_574_913)

    def test_output_shapes_and_norms(self):
        m = self.m
        with torch.no_grad():
            p, s = torch.rand(3, 3, 64, 64), torch.randn(3, 2)
            stages = m.vs.vision.stages(p)
            self.assertEqual([tuple(t.shape[1:]) for t in stages],
                             [(8, 32, 32), (8, 32, 32), (16, 16, 16), (16, 16, 16), (32, 8, 8),
                              (32, 8, 8), (64, 2, 2), (64, 2, 2)])
            vs = m.vs(p, s)
            self.assertEqual(tuple(vs.shape), (3, 512))
            torch.testing.assert_close(vs.norm(dim=-1), torch.ones(3))
            i = m.inertia(torch.randn(3, 400, 3), torch.randn(3, 400, 3))
            self.assertEqual(tuple(i.shape), (3, 512))
            torch.testing.assert_close(i.norm(dim=-1), torch.ones(3))
            self.assertEqual(tuple(m.projector(vs).shape), (3, 1024))
            cmd = torch.randn(3, CMD_RAW)
            self.assertEqual(tuple(m.heads_vs(vs, cmd).shape), (3, 3))
            self.assertEqual(tuple(m.heads_i(i, cmd).shape), (3, 3))
            self.assertEqual(tuple(m.heads_vsi(torch.cat([vs, i], -1), cmd).shape), (3, 3))

    def test_heads_denormalise_and_depend_on_the_command(self):
        h = randomize_(CahsorNets(), 6).heads_vs.eval()
        rep = torch.nn.functional.normalize(torch.randn(4, 512), dim=-1)
        cmd = torch.randn(4, CMD_RAW)
        with torch.no_grad():
            z = h.forward_z(rep, cmd)
            torch.testing.assert_close(h(rep, cmd), z * h.label_std + h.label_mean)
            torch.testing.assert_close(h.normalise_labels(h(rep, cmd)), z)
            self.assertFalse(torch.allclose(h(rep, cmd), h(rep, cmd + 1.0)))
            later = cmd.clone()
            later[:, 2:] += 0.5  # same candidate, other history
            self.assertFalse(torch.allclose(h(rep, cmd), h(rep, later)))
        self.assertIsInstance(h, KinodynamicHeads)

    def test_command_features(self):
        raw = torch.arange(2 * CMD_RAW, dtype=torch.float64).reshape(2, CMD_RAW)
        f = command_features(raw)
        self.assertEqual(tuple(f.shape), (2, CMD_FEATURES))
        torch.testing.assert_close(f[:, :CMD_RAW], raw)
        torch.testing.assert_close(f[:, CMD_RAW:], raw[:, 0:2] - raw[:, 2:4])
        with self.assertRaisesRegex(ValueError, "8 values"):
            command_features(torch.zeros(3, 2))

    def test_command_does_not_gate_the_representation(self):
        """ψ and the command are normalised separately: the first layer's response to a change of
        ψ is the same whatever the command (with a LayerNorm over [ψ ‖ c] it shrank as |c| grew)."""
        h = randomize_(CahsorNets(), 7).heads_vsi.eval()
        psi1 = torch.nn.functional.normalize(torch.randn(1, 1024, dtype=torch.float64), dim=-1)
        psi2 = torch.nn.functional.normalize(torch.randn(1, 1024, dtype=torch.float64), dim=-1)
        h = h.double()
        with torch.no_grad():
            def pre(psi, cmd):
                c = (command_features(cmd) - h.cmd_mean) / h.cmd_std
                return h.roll.fc1(torch.cat([h.roll.ln(psi), c], -1))
            small, large = torch.zeros(1, CMD_RAW, dtype=torch.float64), torch.full((1, CMD_RAW), 40.0,
                                                                                      dtype=torch.float64)
            torch.testing.assert_close(pre(psi1, small) - pre(psi2, small), pre(psi1, large) - pre(psi2, large))

    def test_statistics_validated(self):
        m = CahsorNets()
        stats = {k: torch.ones(n) for k, n in [("speed_mean", 2), ("speed_std", 2), ("accel_mean", 3),
                                                 ("accel_std", 3), ("gyro_mean", 3), ("gyro_std", 3),
                                                 ("cmd_mean", 10), ("cmd_std", 10), ("label_mean", 3),
                                                 ("label_std", 3)]}
        m.set_statistics(stats)
        stats["gyro_std"] = torch.tensor([1.0, 0.0, 1.0])
        with self.assertRaisesRegex(ValueError, "gyro_std"):
            m.set_statistics(stats)


class TrainingStepTest(unittest.TestCase):
    def test_tron_and_head_losses_reach_every_parameter(self):
        torch.manual_seed(0)
        m = randomize_(CahsorNets(), 8).train()
        b = 6
        p1, p2, s = torch.rand(b, 3, 64, 64), torch.rand(b, 3, 64, 64), torch.randn(b, 2)
        acc, gyr = torch.randn(b, 400, 3), torch.randn(b, 400, 3)
        psi_i = m.inertia(acc, gyr)
        loss = tron_loss(m.projector(m.vs(p1, s)), m.projector(m.vs(p2, s)), m.projector(psi_i))
        cmd, y = torch.randn(b, CMD_RAW), torch.randn(b, 3)
        rep_vs = m.vs(p1, s).detach()
        for h, rep in ((m.heads_vs, rep_vs), (m.heads_i, psi_i.detach()),
                       (m.heads_vsi, torch.cat([rep_vs, psi_i.detach()], -1))):
            loss = loss + torch.nn.functional.mse_loss(h.forward_z(rep, cmd), h.normalise_labels(y))
        loss.backward()
        for name, p in m.named_parameters():
            self.assertIsNotNone(p.grad, name)
            self.assertTrue(bool(torch.isfinite(p.grad).all()), name)
            self.assertGreater(float(p.grad.abs().sum()), 0.0, name)


class FreezeTest(unittest.TestCase):
    def test_frozen_encoders_stay_frozen_in_train_mode(self):
        m = randomize_(CahsorNets(), 9).freeze_encoders_()
        m.train()
        self.assertTrue(m.heads_vs.training)
        self.assertFalse(m.vs.training or m.inertia.training or m.vs.vision.block1.bn.training)
        before = m.vs.vision.block1.bn.running_mean.clone()
        p, s = torch.rand(4, 3, 64, 64), torch.randn(4, 2)
        a, b = m.vs(p, s), m.vs(p, s)
        torch.testing.assert_close(a, b)  # Dropout off
        torch.testing.assert_close(m.vs.vision.block1.bn.running_mean, before)  # BN stats fixed
        loss = m.heads_vs(a, torch.randn(4, CMD_RAW)).square().sum()
        loss.backward()
        self.assertTrue(all(q.grad is None for q in m.vs.parameters()))
        self.assertIsNotNone(m.heads_vs.roll.fc1.weight.grad)


class BarlowTest(unittest.TestCase):
    def explicit(self, z1, z2, gamma):
        z1 = z1 - z1.mean(0)
        z2 = z2 - z2.mean(0)
        d = z1.shape[1]
        loss = 0.0
        for i in range(d):
            for j in range(d):
                c = (z1[:, i] * z2[:, j]).sum() / (z1[:, i].square().sum().sqrt() * z2[:, j].square().sum().sqrt())
                loss += (1 - c) ** 2 if i == j else gamma * c ** 2
        return loss

    def test_matches_the_paper_formula(self):
        g = torch.Generator().manual_seed(0)
        z1 = torch.randn(32, 6, generator=g, dtype=torch.float64)
        z2 = z1 + 0.5 * torch.randn(32, 6, generator=g, dtype=torch.float64)
        got = barlow_loss(z1, z2, gamma=0.3, eps=0.0)
        torch.testing.assert_close(got, self.explicit(z1, z2, 0.3))

    def test_identical_decorrelated_views_give_zero(self):
        q, _ = torch.linalg.qr(torch.randn(64, 8, dtype=torch.float64))
        q = q - q.mean(0)  # columns stay nearly orthogonal; invariance term exactly 0
        self.assertLess(float(barlow_loss(q, q, gamma=0.0, eps=0.0)), 1e-20)

    def test_tron_loss_weights(self):
        a, b, c = (torch.randn(16, 4, dtype=torch.float64) for _ in range(3))
        torch.testing.assert_close(tron_loss(a, b, c),
                                   barlow_loss(a, b) + 0.5 * barlow_loss(a, c) + 0.5 * barlow_loss(b, c))

    def test_constant_dimension_stays_finite(self):
        z = torch.randn(16, 4)
        z[:, 2] = 1.0
        self.assertTrue(torch.isfinite(barlow_loss(z, z)))


if __name__ == "__main__":
    unittest.main()
