"""thread_stalls.py: the gap bookkeeping on scripted samples, and the tool on a live child process
that sleeps for 0.6 s (a gap in state S) between two short bursts of work."""
import contextlib
import io
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import thread_stalls  # noqa: E402


class MonitorTest(unittest.TestCase):
    def test_a_gap_without_cpu_time_is_reported_with_what_was_seen(self):
        m = thread_stalls.Monitor(0.1, ["imu"])
        cpu = {"1": 0, "2": 0, "3": 0}
        wait = 0
        ended = []
        for k in range(60):  # 10 ms samples; imu (tid 1) makes no progress from 0.10 to 0.40 s
            t = 0.01 * k
            stuck = 10 <= k < 40
            cpu["1"] += 0 if stuck else 1000
            cpu["2"] += 1000
            wait += 2_000_000 if stuck else 0  # runnable, waiting for a CPU, 2 ms per sample
            tasks = {"1": ("imu", cpu["1"], wait, "D" if stuck else "S",
                           "__flush_work" if stuck else "do_sys_poll"),
                     "2": ("gps", cpu["2"], 0, "S", "do_sys_poll"),  # not asked for
                     "3": ("imu", 7, 0, "S", "0")}  # never runs: its gap has not ended
            ended += m.sample(t, tasks)
        self.assertEqual(len(ended), 1)
        _, comm, gap, rq, states = ended[0]
        self.assertEqual(comm, "imu")
        self.assertAlmostEqual(gap, 0.31, places=6)
        self.assertAlmostEqual(rq, 0.06, places=6)
        self.assertEqual(states, ["D:__flush_work"])
        s = m.summary()
        self.assertEqual(set(s), {"imu"})
        self.assertEqual((s["imu"]["n"], s["imu"]["cpu_wait"], s["imu"]["d_state"]), (1, 0, 1))
        self.assertAlmostEqual(s["imu"]["max"], 0.31, places=6)


class LiveTest(unittest.TestCase):
    def test_a_sleeping_child_shows_one_gap_in_state_s(self):
        code = ("import time\n"
                "def burn(s):\n"
                "    e = time.monotonic() + s\n"
                "    while time.monotonic() < e: pass\n"
                "burn(0.3); time.sleep(0.6); burn(0.3)\n")
        child = subprocess.Popen([sys.executable, "-c", code])
        try:
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                rc = thread_stalls.main(["--pid", str(child.pid), "--seconds", "3",
                                         "--gap-ms", "400"])
        finally:
            child.wait()
        self.assertEqual(rc, 0)
        lines = [x for x in out.getvalue().splitlines() if "no CPU for" in x]
        self.assertEqual(len(lines), 1, out.getvalue())
        gap_ms = float(lines[0].split("no CPU for")[1].split("ms")[0])
        self.assertGreaterEqual(gap_ms, 400)
        self.assertIn("S:", lines[0])
        self.assertIn("1 gaps", out.getvalue())

    def test_no_such_process_is_an_error_naming_it(self):
        with self.assertRaises(SystemExit) as e:
            thread_stalls.main(["--comm", "no-such-process-name", "--seconds", "0.1"])
        self.assertIn("no-such-process-name", str(e.exception))


if __name__ == "__main__":
    unittest.main()
