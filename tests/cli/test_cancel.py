"""Prompt cancellation and the per-point wall-clock cap (issue 15 "Long runs", issue 18 "Long
points and signals"; docs/CONTRACTS.md "Stopping").

The slow job: three SLIP map points, two with an apex too low to touch down (no stance: they
finish at once) and one whose stance is integrated with max_step = 3e-9 s (about 10^8 steps,
over 10 s here). Before the stop token, SIGTERM waited for that point (the issue measured 36 s
at max_step 1e-9); now:
- SIGTERM / SIGINT 1 s into the slow point: exit 143 / 130 within 2 s, the two finished points
  are stored, the slow one is pending in `hopstab status` (not journalled as a failure), and
  the printed resume command computes it; the resumed file equals an uninterrupted run
  (scripts/h5compare.py, /provenance aside);
- the loops that never enter the engine stop as promptly: jobs/aslip_fig14.ini (foothold
  planner, NLopt on the approximate map; SIGINT) and one fine moving-mass hop optimisation
  (IPOPT's intermediate callback; SIGTERM: 5.0 s to stop without the callback);
- a second signal ends the process at once (no final snapshot) with the journal intact;
- integrator.wall_time_max = 1 s: the slow point is stored as wall_time_limit (fields NaN),
  the run completes in about a second, the cap is not part of the job's identity (a resume
  without it is accepted) and --retry-failed recomputes the point.
"""

import os
import shlex
import signal
import textwrap
import time
import unittest

import h5py
import numpy as np

from hopstab_cli import (SLIP_CONFIG, SOURCE_DIR, TempDirTest, binary_available, compare,
                         journal_records, popen, run,
                         status_counts, write)

PENDING, NO_TOUCHDOWN, WALL_TIME_LIMIT = -1, 6, 18

SLOW_JOB = textwrap.dedent("""\
    [job]
    name = slowpoint
    analysis = map
    chunk = 1
    [model]
    include = {cfg}
    [grid]
    analysis.y = 0.5, 0.6, 1.2
    [analysis]
    xdot = 3
    [integrator]
    max_step = 3e-9
    max_steps = 1e9
    {extra}
    """)


def slow_job(folder, extra=""):
    return write(os.path.join(folder, "slow.ini"), SLOW_JOB.format(cfg=SLIP_CONFIG, extra=extra))


def wait_for_stored(out, n, timeout=60):
    """Waits until the journal (or snapshot) holds n points: the fast ones are done and the
    slow one is running."""
    deadline = time.monotonic() + timeout
    journal = out + ".journal"
    while time.monotonic() < deadline:
        if journal_records(journal) >= n:
            return True
        time.sleep(0.05)
    return False


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class CancelTest(TempDirTest):
    reference = None

    def reference_file(self):
        """An uninterrupted run of the slow job (computed once per test that needs it)."""
        ref = self.path("ref.h5")
        r = run(["run", slow_job(self.dir), "-j", "1", "-q", "-o", ref], timeout=600)
        self.assertEqual(r.returncode, 0, r.stderr)
        return ref

    def stop_during_slow_point(self, sig, second=False):
        job = slow_job(self.dir)
        out = self.path("o.h5")
        p = popen(["run", job, "-j", "1", "-o", out, "--progress", "none"])
        self.assertTrue(wait_for_stored(out, 2), "the fast points were never journalled")
        time.sleep(1.0)  # well inside the slow point (over 10 s)
        self.assertIsNone(p.poll(), "the slow point finished too soon to test a stop")
        t0 = time.monotonic()
        p.send_signal(sig)
        if second:
            time.sleep(0.02)
            if p.poll() is None:
                p.send_signal(sig)
        stdout, stderr = p.communicate(timeout=30)
        dt = time.monotonic() - t0
        code = 130 if sig == signal.SIGINT else 143
        self.assertEqual(p.returncode, code, stderr)
        self.assertLess(dt, 2.0, "took %.2f s to stop after the signal" % dt)
        return job, out, stdout, stderr

    def check_pending_and_resume(self, out, stderr):
        # The slow point is pending, not a failure: status says so.
        st = run(["status", out])
        self.assertEqual(st.returncode, 0, st.stderr)
        self.assertIn("0 ok, 2 failed, 1 pending", st.stdout)
        self.assertEqual(status_counts(out), {NO_TOUCHDOWN: 2, PENDING: 1})
        # The printed resume command, run as printed (shell-quoted), computes it.
        marker = "Resume with: "
        self.assertIn(marker, stderr)
        cmd = shlex.split(stderr.split(marker, 1)[1].splitlines()[0])
        self.assertEqual(cmd[:2], ["hopstab", "run"])
        r = run(cmd[1:] + ["-q"], timeout=600, cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("1 computed now", r.stdout)
        self.assertEqual(status_counts(out), {NO_TOUCHDOWN: 2, 0: 1})
        self.assertFalse(os.path.exists(out + ".journal"))
        self.assertEqual(compare(out, self.reference_file()), [])

    def test_sigterm_stops_a_long_point_within_two_seconds(self):
        _job, out, _stdout, stderr = self.stop_during_slow_point(signal.SIGTERM)
        self.assertIn("stopped by SIGTERM; 1 points pending", stderr)
        self.check_pending_and_resume(out, stderr)

    def test_sigint_stops_a_long_point_within_two_seconds(self):
        _job, out, _stdout, stderr = self.stop_during_slow_point(signal.SIGINT)
        self.assertIn("stopped by SIGINT; 1 points pending", stderr)
        self.assertEqual(status_counts(out), {NO_TOUCHDOWN: 2, PENDING: 1})
        st = run(["status", out])
        self.assertIn("0 ok, 2 failed, 1 pending", st.stdout)

    def test_sigint_stops_the_foothold_planner_within_two_seconds(self):
        # jobs/aslip_fig14.ini: each point runs thousands of planner decisions (Nelder-Mead on
        # the approximate map, which never enters the engine) and goes on after a failed step
        # (on_failure = reinit), so only the polls in the loop and the NLopt objective stop
        # it; the issue saw it ignore two Ctrl-C and a SIGTERM for over 25 s.
        out = self.path("f14.h5")
        p = popen(["run", "jobs/aslip_fig14.ini", "-j", "2", "-o", out, "--progress", "none"],
                  cwd=SOURCE_DIR)
        time.sleep(3.0)
        self.assertIsNone(p.poll())
        t0 = time.monotonic()
        p.send_signal(signal.SIGINT)
        _stdout, stderr = p.communicate(timeout=60)
        dt = time.monotonic() - t0
        self.assertEqual(p.returncode, 130, stderr)
        self.assertLess(dt, 2.0, "took %.2f s to stop after SIGINT" % dt)
        self.assertEqual(status_counts(out), {PENDING: 6})
        # Its journal records are 2 MB (foothold histories): reading the stopped output for
        # status and a dry run took 80 s and more (an 8 GB replay buffer); now a few seconds.
        t0 = time.monotonic()
        r = run(["status", out], timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("0 ok, 0 failed, 6 pending", r.stdout)
        self.assertLess(time.monotonic() - t0, 10.0)
        t0 = time.monotonic()
        r = run(["run", "--dry-run", "jobs/aslip_fig14.ini", "-o", out], cwd=SOURCE_DIR,
                timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("to do: 6 of 6 points", r.stdout)
        self.assertLess(time.monotonic() - t0, 10.0)

    def test_sigterm_stops_ipopt_within_two_seconds(self):
        # One moving-mass hop optimisation with the finest transcription allowed (n_flight =
        # n_stance = 1000): about 8 s here, nearly all inside IPOPT, whose intermediate
        # callback is the only poll there. (400 x 300 took 2.5-4 s by 2026-12-25, and the
        # signal at 2.5 s sometimes found the run finished.)
        out = self.path("mm.h5")
        p = popen(["run", "jobs/moving_mass_table1.ini", "-j", "1", "-o", out, "--progress",
                   "none", "--set", "analysis.n_clearances=1", "--set", "analysis.n_flight=1000",
                   "--set", "analysis.n_stance=1000", "--set", "grid.model.springs=1"],
                  cwd=SOURCE_DIR)
        time.sleep(1.5)
        self.assertIsNone(p.poll())
        t0 = time.monotonic()
        p.send_signal(signal.SIGTERM)
        _stdout, stderr = p.communicate(timeout=60)
        dt = time.monotonic() - t0
        self.assertEqual(p.returncode, 143, stderr)
        self.assertLess(dt, 2.0, "took %.2f s to stop after SIGTERM" % dt)
        self.assertEqual(status_counts(out), {PENDING: 1})

    def test_second_signal_exits_at_once_with_the_journal_intact(self):
        # Two signals while the process is stopped are both delivered when it continues: the
        # first asks to stop, the second (a handler that sees the stop already requested)
        # ends the process at once, before the final snapshot.
        job = slow_job(self.dir)
        out = self.path("o.h5")
        p = popen(["run", job, "-j", "1", "-o", out, "--progress", "none"])
        self.assertTrue(wait_for_stored(out, 2), "the fast points were never journalled")
        time.sleep(0.5)
        p.send_signal(signal.SIGSTOP)
        p.send_signal(signal.SIGINT)
        p.send_signal(signal.SIGTERM)
        t0 = time.monotonic()
        p.send_signal(signal.SIGCONT)
        _stdout, stderr = p.communicate(timeout=30)
        self.assertLess(time.monotonic() - t0, 2.0)
        self.assertIn(p.returncode, (130, 143), stderr)
        self.assertIn("second signal: exiting now", stderr)
        self.assertIn("Resume with: hopstab run", stderr)
        # No final snapshot: the two fast points are in the journal, the slow one pending.
        self.assertGreaterEqual(journal_records(out + ".journal"), 2)
        st = run(["status", out])
        self.assertEqual(st.returncode, 0, st.stderr)
        self.assertIn("0 ok, 2 failed, 1 pending", st.stdout)
        # A resume is not refused (the lock died with the process); stop it at once.
        p = popen(["run", job, "-j", "1", "-o", out, "--progress", "none"])
        time.sleep(1.0)
        p.send_signal(signal.SIGTERM)
        _o, e = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 143, e)
        self.assertIn("recovered from the journal", _o)

    def test_wall_time_max_stores_the_point_as_wall_time_limit(self):
        out = self.path("capped.h5")
        job = slow_job(self.dir, extra="wall_time_max = 1")
        t0 = time.monotonic()
        r = run(["run", job, "-j", "1", "-q", "-o", out], timeout=120)
        dt = time.monotonic() - t0
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertLess(dt, 5.0, "the 1 s cap did not cut the point")
        self.assertIn("wall_time_limit 1", r.stdout)
        self.assertEqual(status_counts(out), {NO_TOUCHDOWN: 2, WALL_TIME_LIMIT: 1})
        with h5py.File(out, "r") as f:
            st = f["results/status"][()]
            names = [n.decode() if isinstance(n, bytes) else n
                     for n in f["results/status"].attrs["reason_names"]]
            codes = list(f["results/status"].attrs["reason_codes"])
            self.assertEqual(names[codes.index(WALL_TIME_LIMIT)], "wall_time_limit")
            fields = [k for k in f["results"] if k not in ("status", "y", "point")]
            for k in fields:
                if f["results"][k].ndim >= 1 and f["results"][k].shape[:1] == st.shape:
                    self.assertTrue(np.all(np.isnan(f["results"][k][()][st == WALL_TIME_LIMIT])),
                                    k)
            self.assertNotIn("wall_time_max", f["options/integrator"].attrs)
            self.assertEqual(f["provenance"].attrs["wall_time_max"], 1.0)
        # Not part of the identity: the job with another cap resumes the file (no exit 4),
        # and --retry-failed recomputes the capped point (cut again, now at 2 s).
        with open(job) as f:
            text = f.read().replace("wall_time_max = 1", "wall_time_max = 2")
        job2 = write(self.path("cap2.ini"), text)
        v1, v2 = run(["validate", job]), run(["validate", job2])
        h = [v.stdout.split("job hash ")[1].split(",")[0] for v in (v1, v2)]
        self.assertEqual(h[0], h[1])
        t0 = time.monotonic()
        r = run(["run", job2, "-j", "1", "-q", "-o", out, "--retry-failed"], timeout=120)
        dt = time.monotonic() - t0
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("3 computed now", r.stdout)  # every failure, the capped one included
        self.assertGreater(dt, 2.0)
        self.assertEqual(status_counts(out), {NO_TOUCHDOWN: 2, WALL_TIME_LIMIT: 1})
        with h5py.File(out, "r") as f:
            self.assertEqual(f["provenance"].attrs["wall_time_max"], 2.0)

if __name__ == "__main__":
    unittest.main()
