"""tools/experiments' planning, run specs and resumption (no simulator, no daemon)."""
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from cahsor_exp import methods, runner, worlds  # noqa: E402

WORLD = worlds.parse_world_txt("""set heldout_location
seed 901
cell_size 10
start 35 35 -2.2
row 2 PXGRG
row 1 RGMPG
row 0 PGPRR
waypoint 5 5
waypoint 45 5
waypoint 45 25
waypoint 5 25
""")


class Plan(unittest.TestCase):
    def test_table1_on_loop6_and_the_heldout_terrain_world_shared_on_the_worlds_loop(self):
        runs = runner.plan(["mppi-4.8", "sc-envelope"], "heldout_location", [901, 902], 3,
                           False, heldout_terrain_seed=904)
        keys = [r.key for r in runs]
        self.assertEqual(keys, ["mppi-4.8/heldout_location-901-loop6",
                                "mppi-4.8/heldout_location-902-loop6",
                                "mppi-4.8/heldout_location-904-world",
                                "sc-envelope/heldout_location-901-world",
                                "sc-envelope/heldout_location-902-world"])
        quick = runner.plan(["mppi-4.8"], "heldout_location", [901], 3, True, 904)
        self.assertEqual([r.key for r in quick], ["mppi-4.8/heldout_location-901-loop6-quick"])

    def test_extra_settings_only_for_tuning_runs_on_top_of_the_methods(self):
        with self.assertRaisesRegex(ValueError, "tuning runs only"):
            runner.plan(["mppi-4.8-cahsor"], "heldout_location", [901], 1, False,
                        extra_sets=["planner.max_sliding_mps=1.0"])
        runs = runner.plan(["mppi-4.8-cahsor"], "val", [101], 1, False, tuning=True,
                           extra_sets=["planner.max_sliding_mps=1.0"])
        self.assertEqual(runs[0].extra_sets, ["planner.max_sliding_mps=1.0"])
        # preflight checks them with the method's own and puts them last (a later --set wins)
        checked = []
        real = runner.daemon_check
        runner.daemon_check = lambda build, sets: (checked.append(list(sets)), (True, ""))[1]
        try:
            sets, _ = runner.preflight(runs[0], "/unused", worlds.course(WORLD, "loop6"))
        finally:
            runner.daemon_check = real
        self.assertEqual(sets[-1], "planner.max_sliding_mps=1.0")
        self.assertIn("planner.mode=cahsor", sets)
        self.assertEqual(checked[-1], sets)


class Spec(unittest.TestCase):
    def test_autonomous_spec_engages_the_planner_on_the_courses_gps_waypoints(self):
        run = runner.Run("mppi-4.8-cahsor", "heldout_location", 901, "loop6", 3)
        course = worlds.course(WORLD, "loop6")
        sets = methods.BY_NAME["mppi-4.8-cahsor"].daemon_sets(course)
        self.assertIn("planner.mode=cahsor", sets)
        self.assertIn("limits.max_speed_fwd_mps=4.8", sets)
        wp = [s for s in sets if s.startswith("waypoints=")][0]
        self.assertEqual(wp.count("lat_deg"), 6)
        spec = runner.spec_of(run, course, sets, runner.expected_s(run, course))
        self.assertIn("--rc-autonomy", spec["sim_args"])
        self.assertEqual(spec["sim_args"][spec["sim_args"].index("--driver") + 1][:9], "maneuver:")
        van = methods.BY_NAME["mppi-4.8"].daemon_sets(course)
        self.assertIn("planner.mode=vanilla", van)
        self.assertFalse(any(s.startswith("model.weights") for s in van))

    def test_shared_fault_starts_mid_drive_and_lasts_to_the_end(self):
        run = runner.Run("sc-cahsor-camera-lost", "heldout_location", 901, "world", 3)
        course = worlds.course(WORLD, "world")
        cap = runner.expected_s(run, course)
        spec = runner.spec_of(run, course, [], cap)
        f = spec["sim_args"][spec["sim_args"].index("--fault") + 1].split(":")
        self.assertEqual(f[:2], ["unplug", "camera"])
        drive = 3 * course["length_m"] / runner.HUMAN_SPEED_MPS
        self.assertAlmostEqual(float(f[2]), runner.START_S + 0.4 * drive, places=1)
        self.assertGreater(float(f[3]), cap)
        self.assertEqual(spec["sim_args"][spec["sim_args"].index("--laps") + 1], "3")

    def test_a_missing_weight_file_is_not_run_with_why(self):
        run = runner.Run("mppi-4.8-sterling", "heldout_location", 901, "loop6", 3)
        with self.assertRaisesRegex(runner.NotRun, "no weight file .*sterling"):
            runner.preflight(run, "/nonexistent-build", worlds.course(WORLD, "loop6"))


class Resume(unittest.TestCase):
    def test_a_finished_run_is_kept_for_the_same_spec_or_a_new_cap_after_its_loops(self):
        spec = {"method": "sc-envelope", "laps": 3, "duration_cap_s": 300.0, "sim_args": ["a"]}
        old = {"status": "done", "spec": dict(spec, duration_cap_s=200.0), "loops_completed": 3}
        self.assertTrue(runner.same_run(old, spec))
        self.assertFalse(runner.same_run(dict(old, loops_completed=1), spec))
        self.assertFalse(runner.same_run(old, dict(spec, sim_args=["b"])))
        self.assertTrue(runner.same_run(dict(old, spec=spec, loops_completed=0), spec))



class RunHealthTest(unittest.TestCase):
    def test_the_page_lists_the_runs_that_stopped_mid_run(self):
        from cahsor_exp import report
        calm = {"key": "m/a", "status": "done", "daemon": {"stops": []}}
        hit = {"key": "m/b", "status": "done", "daemon": {"stops": [
            {"t_s": 10.0, "state": "fault", "why": "motion feedback 0x221 stale: 118 ms"},
            {"t_s": 30.0, "state": "fault", "why": "motion feedback 0x221 stale: 118 ms"}]}}
        text = "\n".join(report.run_health([calm, hit]))
        self.assertIn("| m/b | 2 | fault: motion feedback 0x221 stale: 118 ms |", text)
        self.assertNotIn("m/a", text)
        self.assertIn("None:", "\n".join(report.run_health([calm])))


if __name__ == "__main__":
    unittest.main()
