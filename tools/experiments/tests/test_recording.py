"""tools/experiments on synthetic recordings: LCM logs written event by event with the
repository's own types (lcm-gen), read back and analysed (issue 15)."""
import math
import os
import sys
import tempfile
import unittest


sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from cahsor_exp import lcmlog, recording, worlds  # noqa: E402

T = lcmlog.types().by_name
RADIUS = 10.0


def truth_log(path, n=4000, jump_at=None):
    """200 Hz truth of a vehicle circling at 2 m/s through four waypoints on a circle of
    RADIUS (one loop per 2 pi R / v = 31.4 s), gyro x with a step at `jump_at`."""
    with open(path, "wb") as f:
        for i in range(n):
            t = i * 0.005
            a = 2.0 * t / RADIUS - math.pi / 2
            m = T["sim_truth_t"]()
            m.t_ns = int(round((t + 1000.0) * 1e9))
            m.pos_enu_m = [RADIUS * math.cos(a), RADIUS + RADIUS * math.sin(a), 0.0]
            m.rpy_rad = [0.0, 0.0, a + math.pi / 2]
            m.vel_body_mps = [2.0, 0.0, 0.0]
            m.gyro_radps = [1.0 if (jump_at is not None and i >= jump_at) else 0.0, 0.0, 0.2]
            m.accel_mps2 = [0.0, 0.4, 9.81]
            m.sliding_mps = 0.1 if i % 400 else 0.5
            m.terrain = "grass" if m.pos_enu_m[0] < 0 else "pavement"
            m.world_set, m.world_seed = "heldout_location", 901
            lcmlog.write_event(f, i, int(t * 1e6), "CAHSOR_SIM_TRUTH", m.encode())
            if i % 40 == 0:  # another channel in between, skipped
                lcmlog.write_event(f, i, int(t * 1e6), "CAHSOR_IMU", b"\x00" * 30)


def daemon_log(path, n_ticks, t0_mono=5000.0, first_seq=3, cut_tail=True):
    """50 Hz control ticks and RC samples on the daemon's clock: the simulator's t = 0 is at
    t0_mono; the human asks 4.8 m/s, the sent command is 3.0 from tick 100 to 200."""
    with open(path, "wb") as f:
        k = 0
        for i in range(n_ticks):
            t = i * 0.02
            h = T["human_command_t"]()
            h.seq = first_seq + i
            h.t_ns = int(round((t0_mono + (first_seq + i) * 0.02 + 0.001) * 1e9))
            h.speed_mps, h.engage = 4.8, True
            lcmlog.write_event(f, k, int(t * 1e6), "CAHSOR_HUMAN_CMD", h.encode())
            k += 1
            c = T["filtered_command_t"]()
            c.t_ns = int(round((t0_mono + (first_seq + i) * 0.02 + 0.002) * 1e9))
            c.tick, c.state, c.filter_name = i, 3, "envelope"
            c.human_speed_mps = 4.8
            c.filter_speed_mps = 4.8
            c.out_speed_mps = 3.0 if 100 <= i < 200 else 4.8
            c.frame_sent = True
            c.clamp_mask = (1 << 3) if 100 <= i < 200 else 0
            lcmlog.write_event(f, k, int(t * 1e6), "CAHSOR_CMD", c.encode())
            k += 1
        if cut_tail:
            f.write(b"\xed\xa1\xda\x01\x00\x00")  # a logger stopped mid-event: ignored


def circle_course():
    wps = [[RADIUS * math.cos(a), RADIUS + RADIUS * math.sin(a)]
           for a in (-math.pi / 2, 0.0, math.pi / 2, math.pi)]
    return {"waypoints": wps}


class Recordings(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def test_truth_round_trip_and_metrics(self):
        p = os.path.join(self.dir.name, "sim.lcmlog")
        truth_log(p, n=14000, jump_at=5000)
        tr = recording.load_truth(p)
        self.assertEqual(len(tr["t"]), 14000)
        self.assertAlmostEqual(tr["t"][1] - tr["t"][0], 0.005)
        self.assertEqual(tr["world_seed"], 901)
        res, series = recording.analyse(tr, None, circle_course(), laps_wanted=2)
        # 70 s at 2 m/s on a 62.8 m circle: two whole loops (31.4 s each, from t = 1 s)
        self.assertEqual(res["loops_completed"], 2)
        t1 = res["table1"]
        self.assertAlmostEqual(t1["avg_speed_mps"], 2.0)
        self.assertAlmostEqual(t1["max_sliding_mps"], 0.5)
        # one gyro step of 1 rad/s: 200 rad/s^2 for one sample, averaged over 20 samples
        self.assertAlmostEqual(t1["max_roll"], 10.0)
        self.assertAlmostEqual(t1["avg_bumpiness"], 0.0)
        self.assertEqual(sorted(res["per_terrain"]), ["grass", "pavement"])
        self.assertEqual(res["resets"], 0)
        self.assertEqual(res["rollovers"], 0)

    def test_daemon_clock_alignment_and_interventions(self):
        p = os.path.join(self.dir.name, "telemetry.lcmlog")
        daemon_log(p, 500)
        d = recording.load_daemon(p)
        self.assertAlmostEqual(recording.sim_zero_on_daemon_clock(d["human"]), 5000.001, places=6)
        tp = os.path.join(self.dir.name, "sim.lcmlog")
        truth_log(tp, n=2100)
        res, _ = recording.analyse(recording.load_truth(tp), d, circle_course())
        dm = res["daemon"]
        self.assertEqual(dm["filter_name"], ["envelope"])
        self.assertEqual(dm["interventions"]["count"], 1)
        self.assertAlmostEqual(dm["interventions"]["mean_abs_du_speed_mps"], 100 * 1.8 / dm["control_ticks"])
        self.assertAlmostEqual(dm["envelope_clamp_share"]["accel"], 100 / dm["control_ticks"])
        self.assertEqual(dm["filter_stage"]["count"], 0)
        self.assertIsNone(dm["binding_share"])  # no CAHSOR_FILTER: n/a

    def test_stops_during_the_run_only(self):
        # (daemon time, state, representation, reason): t0 = 100 s, the run 50 s long.
        sup = [(100.5, 3, 0, "engaged"), (110.0, 6, 0, "motion feedback 0x221 stale: 118 ms"),
               (111.0, 6, 0, "still"), (112.0, 1, 0, "faults clear"), (120.0, 3, 0, "engaged"),
               (130.0, 5, 0, "critical thread stalled (mask 0x8)"), (131.0, 2, 0, "standstill"),
               (151.0, 6, 0, "after the simulator stopped")]
        st = recording.stops(sup, 100.0, 50.0)
        self.assertEqual([(x["t_s"], x["state"]) for x in st],
                         [(10.0, "fault"), (30.0, "controlled_stop")])
        self.assertEqual(st[1]["why"], "critical thread stalled (mask 0x8)")
        self.assertEqual(recording.stops(sup[:1], 100.0, 50.0), [])

    def test_a_damaged_log_names_the_offset(self):
        p = os.path.join(self.dir.name, "bad.lcmlog")
        with open(p, "wb") as f:
            lcmlog.write_event(f, 0, 0, "X", b"abc")
            f.write(b"\x00" * 40)  # header 28 + channel 1 + data 3: damage at byte 32
        with self.assertRaisesRegex(lcmlog.LogError, r"byte 32: not an LCM log event"):
            list(lcmlog.events(p))

    def test_binding_label_from_a_code_or_a_string(self):
        class FakeDecision:
            __slots__ = ["t_ns", "outcome", "binding"]
            OUTCOME_NOT_RUN, OUTCOME_PASSED, OUTCOME_ADJUSTED = 0, 1, 2
            BINDING_NONE, BINDING_SLIDING, BINDING_ROLL = 0, 1, 2

            def __init__(self, b, o=1):
                self.binding, self.outcome = b, o
        # codes shared by two constant families are named by the field's own family
        self.assertEqual(recording.binding_label(FakeDecision(1)), "sliding")
        self.assertEqual(recording.outcome_label(FakeDecision(1, 2)), "adjusted")
        self.assertEqual(recording.binding_label(FakeDecision(0)), "none")
        self.assertEqual(recording.binding_label(FakeDecision("roll")), "roll")

    def test_filter_decisions_give_the_binding_share(self):
        fd = T.get("filter_decision_t")
        if fd is None:
            self.skipTest("no filter_decision_t.lcm in this tree yet (branch issue14-filter)")
        p = os.path.join(self.dir.name, "telemetry.lcmlog")
        daemon_log(p, 500, cut_tail=False)
        with open(p, "ab") as f:
            for i in range(500):
                m = fd()
                m.t_ns = int(round((5000.0 + (3 + i) * 0.02 + 0.003) * 1e9))
                m.outcome = fd.OUTCOME_NOT_RUN if i < 100 else fd.OUTCOME_ADJUSTED
                m.binding = fd.BINDING_ROLL if i < 400 else fd.BINDING_SLIDING
                lcmlog.write_event(f, 2000 + i, 0, "CAHSOR_FILTER", m.encode())
        tp = os.path.join(self.dir.name, "sim.lcmlog")
        truth_log(tp, n=2100)
        res, _ = recording.analyse(recording.load_truth(tp), recording.load_daemon(p),
                                   circle_course())
        # ticks 100..499 ran (10.5 s of truth covers them all): roll 300, sliding 100
        self.assertAlmostEqual(res["daemon"]["binding_share"]["roll"], 0.75)
        self.assertAlmostEqual(res["daemon"]["binding_share"]["sliding"], 0.25)
        self.assertEqual(res["daemon"]["filter_outcome_share"], {"adjusted": 1.0})


class Worlds(unittest.TestCase):
    def test_enu_geodetic_round_trip(self):
        for e, n in ((0, 0), (55, 25), (-30, 70)):
            lat, lon, h = worlds.enu_to_geodetic(e, n)
            back = worlds.geodetic_to_enu(lat, lon, h)
            self.assertAlmostEqual(back[0], e, places=6)
            self.assertAlmostEqual(back[1], n, places=6)
        lat, lon, _ = worlds.enu_to_geodetic(0, 111.0)
        self.assertAlmostEqual(lat - 38.83, 0.001, places=4)  # about 111 km per degree

    WORLD = """set heldout_location
seed 901
cell_size 10
start 35 35 -2.2
row 2 PXG
row 1 RGM
row 0 PGP
waypoint 5 5
waypoint 25 15
waypoint 15 25
"""

    def test_world_txt_and_courses(self):
        w = worlds.parse_world_txt(self.WORLD)
        self.assertEqual(w["rows"], ["PGP", "RGM", "PXG"])  # south first
        self.assertEqual(worlds.cell_type(w, 25, 15), "mud")
        c = worlds.course(w, "loop6")
        self.assertEqual(len(c["waypoints"]), 6)
        self.assertTrue(all(t in worlds.TRAINING_TYPES for t in c["terrains"]))
        self.assertEqual(len({tuple(p) for p in c["waypoints"]}), 6)
        cw = worlds.course(w, "world")
        self.assertEqual(cw["terrains"], ["pavement", "mud", "gravel"])
        self.assertAlmostEqual(cw["start"][2], math.atan2(10, 20))

    def test_training_worlds_are_refused(self):
        for s in ("train", "val"):
            with self.assertRaisesRegex(ValueError, "training"):
                worlds.load_world("/nonexistent", s, 1, self.id())

    def test_tuning_runs_on_the_validation_worlds_only(self):
        for s in ("train", "heldout_location"):
            with self.assertRaisesRegex(ValueError, "tuning runs on the 'val' worlds only"):
                worlds.load_world("/nonexistent", s, 1, self.id(), tuning=True)
        # val passes the check and reaches the generator (which does not exist here).
        with tempfile.TemporaryDirectory() as d, self.assertRaises((OSError, ValueError)) as e:
            worlds.load_world("/nonexistent", "val", 101, d, tuning=True)
        self.assertNotIn("tuning runs", str(e.exception))


if __name__ == "__main__":
    unittest.main()
