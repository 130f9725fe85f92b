"""Issue 15, "Many jobs": `hopstab run JOB...` and `hopstab run DIR` run several jobs one after
another, each into its own output (default results/<job name>.h5), skip complete ones on a
rerun, check every job before running any (a bad one is exit 2 with nothing written), and end
with a table of each job's state. Expected counts come from the job files (2 points each)."""

import os
import re
import textwrap
import unittest

import h5py
import numpy as np

from hopstab_cli import SLIP_CONFIG, TempDirTest, binary_available, run, write

JOB = textwrap.dedent("""\
    [job]
    name = {name}
    analysis = map
    [model]
    include = {cfg}
    [grid]
    model.theta_td = 100, 110 deg
    [analysis]
    y = 1.2
    xdot = 3
    """)


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class RunMany(TempDirTest):
    def setUp(self):
        super().setUp()
        os.mkdir(self.path("jobs"))
        for n in ["one", "two"]:
            write(self.path("jobs", n + ".ini"), JOB.format(name=n, cfg=SLIP_CONFIG))

    def test_run_a_folder_then_rerun_skips_complete_jobs(self):
        r = run(["run", "jobs", "-q", "-j", "1"], cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        for n in ["one", "two"]:
            with h5py.File(self.path("results", n + ".h5"), "r") as f:
                self.assertTrue(np.all(f["results/status"][()] == 0))
            self.assertRegex(r.stdout, r"(?m)^%s +results/%s.h5 +done$" % (n, n))
        self.assertIn("all 2 jobs done", r.stdout)
        again = run(["run", "jobs/one.ini", "jobs/two.ini", "-q"], cwd=self.dir)
        self.assertEqual(again.returncode, 0, again.stderr)
        self.assertEqual(len(re.findall(r"\b0 computed now\b", again.stdout)), 2, again.stdout)

    def test_a_bad_job_among_good_ones_runs_nothing(self):
        write(self.path("jobs", "zbad.ini"), JOB.format(name="zbad", cfg=SLIP_CONFIG)
              .replace("xdot = 3", "xdot = 3 deg"))
        r = run(["run", "jobs", "-q"], cwd=self.dir)
        self.assertEqual(r.returncode, 2)
        self.assertIn("zbad.ini", r.stderr)
        self.assertFalse(os.path.exists(self.path("results")))
        o = run(["run", "jobs/one.ini", "jobs/two.ini", "-o", "x.h5"], cwd=self.dir)
        self.assertEqual(o.returncode, 2)
        self.assertIn("--output", o.stderr)


if __name__ == "__main__":
    unittest.main()
