"""periodogram_psd against scipy.signal.periodogram with its defaults (fs = 200)."""

import unittest

import numpy as np
import scipy.signal
import torch

from cahsor_nets.nets import periodogram_psd


class PsdTest(unittest.TestCase):
    def check(self, x, dtype, rtol_of_max):
        ref = scipy.signal.periodogram(x, fs=200.0, axis=-2)[1]
        got = periodogram_psd(torch.from_numpy(x).to(dtype), 200.0).numpy()
        self.assertEqual(got.shape, ref.shape)
        err = np.abs(got - ref).max()
        self.assertLessEqual(err, rtol_of_max * np.abs(ref).max(), f"max err {err}")

    def test_matches_scipy_float64(self):
        rng = np.random.default_rng(0)
        x = rng.normal(3.0, 2.0, size=(5, 400, 3))
        self.check(x, torch.float64, 1e-12)

    def test_matches_scipy_float32(self):
        rng = np.random.default_rng(1)
        t = np.arange(400) / 200.0
        x = 9.81 + np.sin(2 * np.pi * 7.5 * t)[None, :, None] + rng.normal(0, 0.3, size=(2, 400, 3))
        self.check(x.astype(np.float32).astype(np.float64), torch.float32, 1e-5)

    def test_shape_bins_and_odd_length(self):
        x = np.random.default_rng(2).normal(size=(1, 400, 3))
        self.assertEqual(periodogram_psd(torch.from_numpy(x)).shape, (1, 201, 3))
        self.check(np.random.default_rng(3).normal(size=(2, 401, 3)), torch.float64, 1e-12)

    def test_known_values(self):
        # A pure tone on a bin: all power in that bin, density A^2/2 / (fs/N) = A^2 N / (2 fs).
        t = np.arange(400) / 200.0
        x = (2.0 * np.cos(2 * np.pi * 10.0 * t) + 5.0)[None, :, None]
        p = periodogram_psd(torch.from_numpy(x)).numpy()[0, :, 0]
        self.assertAlmostEqual(p[20], 4.0 * 400 / (2 * 200.0), places=9)
        self.assertLess(np.abs(np.delete(p, 20)).max(), 1e-20 + 1e-12)  # DC removed by detrend


if __name__ == "__main__":
    unittest.main()
