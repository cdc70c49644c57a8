"""The metric definitions of tools/experiments, pinned on synthetic signals (issue 15)."""
import os
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from cahsor_exp import metrics  # noqa: E402

DT = 0.005  # 200 Hz, the truth channel's rate


class MeanAbsRate(unittest.TestCase):
    def test_a_ramp_gives_its_slope(self):
        t = np.arange(100) * DT
        out = metrics.mean_abs_rate(t, -3.0 * t)
        np.testing.assert_allclose(out[1:], 3.0)
        self.assertEqual(out[0], 0.0)  # no predecessor

    def test_one_step_is_averaged_over_exactly_20_samples(self):
        # A jump of 1 at sample 50: |dx/dt| = 200 there, so the 0.1 s mean is 200/20 = 10 for the
        # 20 samples whose window (t - 0.1, t] holds it, then 0.
        t = np.arange(200) * DT + 1000.0 - 1000.0
        x = np.zeros(200)
        x[50:] = 1.0
        out = metrics.mean_abs_rate(t, x)
        np.testing.assert_allclose(out[50:70], 10.0)
        self.assertEqual(out[70], 0.0)
        self.assertEqual(out[49], 0.0)

    def test_window_edge_is_exact_with_times_from_nanoseconds(self):
        # Times as the recording gives them (int ns / 1e9 - 1000): still 20 samples.
        t = (np.arange(300, dtype=np.int64) * 5_000_000 + 1_034_000_000_000) / 1e9 - 1000.0
        x = np.zeros(300)
        x[100:] = 2.0
        out = metrics.mean_abs_rate(t, x)
        self.assertEqual(int((out > 0).sum()), 20)

    def test_a_reset_starts_a_new_window(self):
        t = np.arange(100) * DT
        x = np.zeros(100)
        x[40:] = 5.0  # the vehicle was carried: not a jerk
        reset = np.zeros(100, dtype=bool)
        reset[40] = True
        out = metrics.mean_abs_rate(t, x, metrics.segments(reset))
        self.assertTrue(np.all(out == 0.0))

    def test_mean_not_sum_of_irregular_steps(self):
        t = np.array([0.0, 0.01, 0.03, 0.04])
        x = np.array([0.0, 1.0, 1.0, 3.0])
        out = metrics.mean_abs_rate(t, x)
        # rates 100, 0, 200 -> means over (t-0.1, t]
        np.testing.assert_allclose(out, [0.0, 100.0, 50.0, 100.0])


def square_drive(loops=3, side=20.0, speeds=(2.0, 3.0, 4.0)):
    """A vehicle driving a square of four waypoints `loops` times, one speed per loop."""
    wps = [(0.0, 0.0), (side, 0.0), (side, side), (0.0, side)]
    ts, xs, ys, vs = [], [], [], []
    t = 0.0
    for k in range(loops):
        v = speeds[k]
        for i in range(4):
            a, b = np.array(wps[i]), np.array(wps[(i + 1) % 4])
            n = int(round(side / v / DT))
            for j in range(n):
                p = a + (b - a) * j / n
                ts.append(t)
                xs.append(p[0])
                ys.append(p[1])
                vs.append(v)
                t += DT
    ts.append(t)
    xs.append(0.0)
    ys.append(0.0)
    vs.append(speeds[loops - 1])
    return wps, np.array(ts), np.array(xs), np.array(ys), np.array(vs)


class Laps(unittest.TestCase):
    def test_three_loops_of_a_square(self):
        wps, t, x, y, _ = square_drive()
        arrivals, ends = metrics.laps(t, x, y, wps, radius=1.0)
        self.assertEqual(len(ends), 3)
        self.assertEqual([i for _, i in arrivals], [1, 2, 3, 0] * 3)
        # 80 m at 2, 3, 4 m/s: loop times 40, 26.7, 20 s (arrival 1 m before the waypoint)
        lap = np.diff([0.0] + ends)
        np.testing.assert_allclose(lap, [40 - 0.5, 80 / 3, 20], atol=0.3)

    def test_waypoints_must_be_reached_in_order(self):
        wps = [(0, 0), (10, 0), (20, 0)]
        t = np.arange(5.0)
        x = np.array([0, 20, 10, 20, 0.0])  # skips 1 at first: 2 does not count until 1 is reached
        y = np.zeros(5)
        arrivals, ends = metrics.laps(t, x, y, wps, radius=1.0)
        self.assertEqual([i for _, i in arrivals], [1, 2, 0])
        self.assertEqual(ends, [4.0])


class Table1(unittest.TestCase):
    def test_columns_as_the_paper_defines_them(self):
        wps, t, x, y, v = square_drive()
        n = len(t)
        ps = {"speed": v, "sliding": np.zeros(n), "roll": np.zeros(n), "bumpiness": v * 10.0}
        ps["sliding"][1000] = 0.9
        ps["roll"][2000] = 7.0
        _, ends = metrics.laps(t, x, y, wps, radius=1.0)
        bounds = [0.0] + ends
        loops = [(t >= a) & (t < b) for a, b in zip(bounds[:-1], bounds[1:])]
        r = metrics.table1(ps, np.ones(n, dtype=bool), loops)
        self.assertAlmostEqual(r["top_speed_mps"], 4.0)
        # average speed: mean of the loops' means (2, 3, 4), sample std over loops = 1 (each
        # loop ends 1 m before waypoint 0, where the next speed has not begun: within 0.02)
        self.assertAlmostEqual(r["avg_speed_mps"], 3.0, delta=0.02)
        self.assertAlmostEqual(r["avg_speed_std_mps"], 1.0, delta=0.02)
        self.assertAlmostEqual(r["avg_bumpiness"], 30.0, delta=0.2)
        self.assertAlmostEqual(r["max_sliding_mps"], 0.9)
        self.assertAlmostEqual(r["max_roll"], 7.0)
        self.assertAlmostEqual(r["roll"]["p99"], 0.0)  # one spike: not the 99th percentile
        self.assertEqual(len(r["loop_avg_speed_mps"]), 3)

    def test_without_a_complete_loop_the_whole_window_counts(self):
        ps = {k: np.array([1.0, 2.0, 3.0]) for k in ("speed", "sliding", "roll", "bumpiness")}
        r = metrics.table1(ps, np.ones(3, dtype=bool), [])
        self.assertAlmostEqual(r["avg_speed_mps"], 2.0)
        self.assertIsNone(r["avg_speed_std_mps"])


class PaperSummary(unittest.TestCase):
    def test_the_papers_own_numbers_give_its_headline(self):
        cahsor = metrics.paper_row("mppi-4.8-cahsor")
        vanilla = metrics.paper_row("mppi-4.8")
        s = metrics.paper_summary(cahsor, vanilla)
        self.assertAlmostEqual(s["parts"]["avg_bumpiness"], 0.509, places=3)
        self.assertAlmostEqual(s["parts"]["max_sliding"], 0.441, places=3)
        self.assertAlmostEqual(s["parts"]["max_roll"], 0.908, places=3)
        self.assertEqual(round(100 * s["instability_reduction"]), 62)
        self.assertAlmostEqual(100 * s["speed_loss"], 8.6, places=1)

    def test_an_increase_is_a_negative_reduction(self):
        base = {"avg_bumpiness": 1.0, "max_sliding_mps": 1.0, "max_roll": 1.0, "avg_speed_mps": 4}
        worse = {"avg_bumpiness": 2.0, "max_sliding_mps": 1.0, "max_roll": 1.0, "avg_speed_mps": 5}
        s = metrics.paper_summary(worse, base)
        self.assertAlmostEqual(s["instability_reduction"], -1 / 3)
        self.assertAlmostEqual(s["speed_loss"], -0.25)


class Interventions(unittest.TestCase):
    def test_episodes_shares_and_mean_deviation(self):
        n = 100
        t = np.arange(n) * 0.02
        hv, hs = np.full(n, 4.8), np.zeros(n)
        ov, os_ = hv.copy(), hs.copy()
        ov[10:20] = 3.0       # 10 ticks overruled by 1.8 m/s: one intervention
        ov[50:52] = 4.0       # 2 ticks (40 ms < 0.1 s): not an intervention, still a deviation
        os_[70:80] = 0.1      # steering changed by 0.1 rad for 0.2 s: one
        eng = np.ones(n, dtype=bool)
        eng[90:] = False      # not engaged: ignored
        ov[95:] = 0.0
        r = metrics.interventions(t, hv, hs, ov, os_, eng)
        self.assertEqual(r["count"], 2)
        self.assertAlmostEqual(r["time_share"], 22 / 90)
        self.assertAlmostEqual(r["mean_abs_du_speed_mps"], (10 * 1.8 + 2 * 0.8) / 90)
        self.assertAlmostEqual(r["mean_abs_du_steer_rad"], 10 * 0.1 / 90)
        self.assertAlmostEqual(r["per_minute"], 2 / (90 * 0.02 / 60))


class Rollovers(unittest.TestCase):
    def test_one_event_per_rollover_until_upright(self):
        t = np.arange(1000) * DT
        roll = np.zeros(1000)
        roll[100:300] = 1.5   # rolled over
        roll[310:320] = 1.2   # still rocking within 1 s of righting: the same event
        roll[700:800] = -1.4  # a second one
        self.assertEqual(len(metrics.rollovers(roll, np.zeros(1000), t)), 2)


class PerSample(unittest.TestCase):
    def test_speed_is_the_forward_speed_and_sliding_its_magnitude(self):
        t = np.arange(5) * DT
        tr = {"t": t, "vx": np.full(5, -3.0), "vy": np.full(5, 4.0),
              "sliding": np.array([0.1, -0.2, 0.3, -0.4, 0.5]), "gx": np.zeros(5),
              "az": np.full(5, 9.81), "reset": np.zeros(5, dtype=bool)}
        ps = metrics.per_sample(tr)
        np.testing.assert_allclose(ps["speed"], 3.0)  # not the 5.0 of the ground speed
        np.testing.assert_allclose(ps["sliding"], [0.1, 0.2, 0.3, 0.4, 0.5])
        np.testing.assert_allclose(ps["bumpiness"], 0.0)


class TimeShares(unittest.TestCase):
    def test_shares(self):
        s = metrics.time_shares(["sliding", "none", "sliding", "roll"])
        self.assertEqual(s, {"sliding": 0.5, "none": 0.25, "roll": 0.25})
        self.assertIsNone(metrics.time_shares([]))


class PerTerrain(unittest.TestCase):
    def test_split_by_the_terrain_under_the_vehicle(self):
        terrain = np.array(["grass"] * 4 + ["mud"] * 2)
        ps = {"speed": np.array([1, 1, 1, 1, 3, 3.0]), "sliding": np.arange(6.0),
              "roll": np.zeros(6), "bumpiness": np.ones(6)}
        r = metrics.per_terrain(ps, terrain, np.ones(6, dtype=bool), DT)
        self.assertEqual(sorted(r), ["grass", "mud"])
        self.assertAlmostEqual(r["grass"]["seconds"], 4 * DT)
        self.assertAlmostEqual(r["mud"]["sliding"]["max"], 5.0)
        self.assertAlmostEqual(r["mud"]["mean_speed_mps"], 3.0)


if __name__ == "__main__":
    unittest.main()
