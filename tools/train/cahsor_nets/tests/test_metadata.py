"""Metadata: the novelty model (low-rank + diagonal Mahalanobis), label statistics, validation."""

import unittest

import numpy as np

from cahsor_nets import metadata


def gaussian(rng, n, r, rank=6):
    basis = rng.normal(size=(rank, r)) * np.linspace(3, 1, rank)[:, None]
    return rng.normal(size=(n, rank)) @ basis + 0.2 * rng.normal(size=(n, r)) + rng.normal(size=r)


class NoveltyTest(unittest.TestCase):
    def test_full_rank_is_the_mahalanobis_distance_of_the_shrunk_covariance(self):
        rng = np.random.default_rng(1)
        x = gaussian(rng, 400, 12)
        s = metadata.fit_novelty(x, rank=12, levels=(0.5, 0.9), default_level=0.9, shrinkage=1e-2)
        cov = np.cov(x, rowvar=False)
        tau = 1e-2 * np.trace(cov) / 12
        y = gaussian(rng, 5, 12)
        d = y - x.mean(0)
        ref = np.sqrt(np.einsum("ni,ij,nj->n", d, np.linalg.inv(cov + tau * np.eye(12)), d))
        np.testing.assert_allclose(metadata.novelty_distance(s, y), ref, rtol=1e-9)
        np.testing.assert_allclose(s["components"] @ s["components"].T, np.eye(12), atol=1e-12)

    def test_low_rank_form(self):
        rng = np.random.default_rng(2)
        x = gaussian(rng, 600, 40)
        s = metadata.fit_novelty(x, rank=6)
        self.assertEqual(s["components"].shape, (6, 40))
        self.assertTrue((np.diff(s["variances"]) <= 0).all())  # descending
        self.assertTrue((s["residual_variances"] > 0).all())
        self.assertEqual(float(metadata.novelty_distance(s, s["mean"][None])[0]), 0.0)
        # The score is a distance from the training data: far points score higher, and the
        # quantiles are those of the training rows' own scores (no calibration set given).
        near, far = x[:50], x[:50] + 5.0 * rng.normal(size=(50, 40))
        self.assertGreater(metadata.novelty_distance(s, far).min(), np.median(metadata.novelty_distance(s, near)))
        scores = metadata.novelty_distance(s, x)
        np.testing.assert_allclose(s["quantiles"], np.quantile(scores, metadata.QUANTILE_LEVELS))
        self.assertEqual(s["default_threshold"][0], s["quantiles"][metadata.QUANTILE_LEVELS.index(0.99)])
        # About 95 % of fresh in-distribution rows fall under the calibrated q95.
        cal = gaussian(np.random.default_rng(2), 600, 40)
        s2 = metadata.fit_novelty(x, rank=6, calibration=cal)
        fresh = gaussian(np.random.default_rng(2), 600, 40)
        frac = (metadata.novelty_distance(s2, fresh) <= s2["quantiles"][2]).mean()
        self.assertGreater(frac, 0.9)

    def test_degenerate_direction_stays_finite(self):
        x = np.random.default_rng(3).normal(size=(100, 8))
        x[:, 3] = 1.0  # never varies
        s = metadata.fit_novelty(x, rank=2)
        y = x[:2].copy()
        y[:, 3] = 2.0
        d = metadata.novelty_distance(s, y)
        self.assertTrue(np.isfinite(d).all())
        self.assertGreater(d.min(), 10 * np.median(metadata.novelty_distance(s, x)))

    def test_refuses_bad_input(self):
        with self.assertRaises(ValueError):
            metadata.fit_novelty(np.zeros((1, 4)))
        with self.assertRaises(ValueError):
            metadata.fit_novelty(np.full((5, 4), np.nan))
        with self.assertRaisesRegex(ValueError, "level"):
            metadata.fit_novelty(np.random.default_rng(0).normal(size=(9, 4)), default_level=0.97)


class LabelStatisticsTest(unittest.TestCase):
    def test_quantiles_of_magnitudes(self):
        y = np.random.default_rng(4).normal(size=(2000, 3)) * [0.3, 2.0, 20.0]
        s = metadata.label_statistics(y, default_level=(0.9, 0.99, 0.95))
        self.assertEqual(s["quantiles"].shape, (3, len(metadata.QUANTILE_LEVELS)))
        np.testing.assert_allclose(s["quantiles"][1], np.quantile(np.abs(y[:, 1]), metadata.QUANTILE_LEVELS))
        self.assertEqual(s["default_thresholds"][0], s["quantiles"][0][1])
        self.assertEqual(s["default_thresholds"][1], s["quantiles"][1][3])
        self.assertEqual(s["default_thresholds"][2], s["quantiles"][2][2])
        with self.assertRaises(ValueError):
            metadata.label_statistics(np.zeros((4, 2)))


class ValidationTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.meta = metadata.synthetic_metadata(1)

    def test_synthetic_metadata_is_valid_and_complete(self):
        t = metadata.metadata_tensors(self.meta)
        self.assertEqual(list(t)[:3], ["stats.quantile_levels", "labels.quantiles", "labels.default_thresholds"])
        for kind, width in metadata.REP_KINDS.items():
            self.assertEqual(t[f"novelty_{kind}.components"].shape, (metadata.NOVELTY_RANK, width))
            self.assertEqual(t[f"novelty_{kind}.mean"].shape, (width,))
        self.assertEqual(self.meta["variant"], metadata.RANDOM_VARIANT)
        for a in t.values():
            self.assertEqual(a.dtype, np.float32)

    def test_bad_fields_are_named(self):
        def bad(path, value):
            m = {k: (dict(v) if isinstance(v, dict) else v) for k, v in self.meta.items()}
            m["novelty"] = {k: dict(v) for k, v in self.meta["novelty"].items()}
            target = m
            for key in path[:-1]:
                target = target[key]
            target[path[-1]] = value
            return m

        cases = [
            (("variant",), "Tron VSI", "variant"),
            (("head_sets",), ["vs", "vs"], "head_sets"),
            (("command_period_s",), 0, "command_period_s"),
            (("training",), {"git_commit": "x"}, "training.data_manifest_sha256"),
            (("quantile_levels",), [0.5, 0.5, 0.9, 0.95, 0.99], "quantile_levels"),
            (("novelty", "vs", "variances"), -np.ones(64), "novelty_vs.variances"),
            (("novelty", "i", "residual_variances"), np.ones(511), "novelty_i.residual_variances"),
            (("novelty", "vsi", "components"), np.ones((0, 1024)), "novelty_vsi.components"),
            (("labels", "default_thresholds"), [1.0, np.inf, 1.0], "labels.default_thresholds"),
        ]
        for path, value, frag in cases:
            with self.subTest(path=path), self.assertRaisesRegex(ValueError, frag):
                metadata.metadata_tensors(bad(path, value))


if __name__ == "__main__":
    unittest.main()
