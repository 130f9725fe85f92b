"""The reproduction check (scripts/reproduce.py on jobs/reproduction.toml): CI runs the entries
whose jobs are fast, from fresh result files, so a change that moves a reproduced number out of
its tolerance (or breaks the test behind an explanation) fails here. Also: the check fails when a
number moves, and a bad manifest is refused with the key named."""

import os
import shutil
import subprocess
import sys
import tempfile
import unittest

from hopstab_cli import BINARY, SOURCE_DIR

SCRIPT = os.path.join(SOURCE_DIR, "scripts", "reproduce.py")
MANIFEST = os.path.join(SOURCE_DIR, "jobs", "reproduction.toml")


def reproduce(*args, timeout=900):
    return subprocess.run([sys.executable, SCRIPT, "--hopstab", BINARY] + list(args),
                          capture_output=True, text=True, timeout=timeout)


class FastEntries(unittest.TestCase):
    results = None

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="reproduce_")
        cls.results = os.path.join(cls.tmp, "results")
        cls.p = reproduce("--fast", "--run-missing", "--results", cls.results, "--verbose")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_fast_entries_hold(self):
        p = self.p
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("reproduced", p.stdout)
        # the check covers the papers with fast jobs, not an empty selection
        for prefix in ("tslip.", "aslip.", "control.", "mm.", "sea."):
            self.assertIn(prefix, p.stdout, f"no fast entry of {prefix}")

    def test_a_moved_number_fails(self):
        """Scale lambda_max of the trunk-SLIP map (the paper's 0.865 example) by 1 %: the
        entry leaves its +-0.001 tolerance and the check exits 1 naming it."""
        import h5py
        moved = os.path.join(self.tmp, "moved")
        shutil.copytree(self.results, moved)
        with h5py.File(os.path.join(moved, "tslip_fig2.h5"), "r+") as f:
            d = f["results/lambda_max"]
            d[...] = d[()] * 1.01
        p = reproduce("--fast", "--results", moved, "--only", "tslip.fp_example")
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        self.assertIn("tslip.fp_example.lambda_max", p.stderr)

    def test_a_stale_result_is_refused_then_moved_aside(self):
        """A result whose job hash is not its job's (the job was edited) is not evidence:
        refused without --run-missing; with it, moved aside (not overwritten) and rerun."""
        import h5py
        stale = os.path.join(self.tmp, "stale")
        os.makedirs(stale)
        shutil.copy(os.path.join(self.results, "tslip_fig2.h5"), stale)
        with h5py.File(os.path.join(stale, "tslip_fig2.h5"), "r+") as f:
            f.attrs["job_hash"] = "0000000000000000"
        p = reproduce("--fast", "--results", stale, "--only", "tslip.fp_example")
        self.assertEqual(p.returncode, 3, p.stdout + p.stderr)
        self.assertIn("stale", p.stderr)
        p = reproduce("--fast", "--results", stale, "--only", "tslip.fp_example",
                      "--run-missing")
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertTrue(os.path.exists(os.path.join(stale, "tslip_fig2.0000000000000000.h5")))

    def test_a_file_under_a_live_run_is_left_alone(self):
        """A stale or partial result whose lock a run holds is not moved aside (a second run
        would then start on the same output beside the live one): exit 4, file in place."""
        import fcntl
        import h5py
        live = os.path.join(self.tmp, "live")
        os.makedirs(live)
        path = os.path.join(live, "tslip_fig2.h5")
        shutil.copy(os.path.join(self.results, "tslip_fig2.h5"), path)
        with h5py.File(path, "r+") as f:
            f.attrs["job_hash"] = "0000000000000000"
        fd = os.open(path + ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            p = reproduce("--fast", "--results", live, "--only", "tslip.fp_example",
                          "--run-missing")
        finally:
            os.close(fd)
        self.assertEqual(p.returncode, 4, p.stdout + p.stderr)
        self.assertIn("holds its lock", p.stderr)
        self.assertEqual(sorted(os.listdir(live)), ["tslip_fig2.h5", "tslip_fig2.h5.lock"])

    def test_missing_result_without_run_missing(self):
        empty = os.path.join(self.tmp, "empty")
        p = reproduce("--fast", "--results", empty, "--only", "tslip.fp_example")
        self.assertEqual(p.returncode, 3, p.stdout + p.stderr)
        self.assertIn("--run-missing", p.stderr)


class BadManifest(unittest.TestCase):
    def write(self, text):
        d = tempfile.mkdtemp(prefix="reproduce_manifest_")
        self.addCleanup(shutil.rmtree, d, ignore_errors=True)
        path = os.path.join(d, "m.toml")
        with open(path, "w") as fh:
            fh.write(text)
        return path

    BASE = """
[papers.p]
title = "P"
[docs.main]
path = "docs/REPRODUCTION.md"
[runs.r]
job = "jobs/demo.ini"
[[entry]]
id = "e1"
paper = "p"
where = "Fig. 1"
result = "x"
paper_value = 1.0
doc = "main"
population = "one point"
ours = "{a:.3f}"
q.a = { run = "r", field = "lambda_max", reduce = "REDUCE" }
verdict = { status = "STATUS", value = "a", tolerance = { abs = 0.1 } }
"""

    def test_unknown_reduction_named(self):
        p = reproduce("--manifest", self.write(self.BASE.replace("REDUCE", "avg")
                                               .replace("STATUS", "reproduced")))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("'e1'", p.stderr)
        self.assertIn("q.a.reduce", p.stderr)
        self.assertIn("median", p.stderr)  # the allowed values are listed

    def test_unknown_status_named(self):
        p = reproduce("--manifest", self.write(self.BASE.replace("REDUCE", "min")
                                               .replace("STATUS", "roughly")))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("verdict.status", p.stderr)
        self.assertIn("not_implemented", p.stderr)

    def test_explained_needs_evidence(self):
        text = self.BASE.replace("REDUCE", "min").replace(
            'verdict = { status = "STATUS", value = "a", tolerance = { abs = 0.1 } }',
            'verdict = { status = "explained", explanation = "because" }')
        p = reproduce("--manifest", self.write(text))
        self.assertEqual(p.returncode, 2, p.stderr)
        self.assertIn("verdict.evidence", p.stderr)

    def test_the_manifest_loads(self):
        sys.path.insert(0, os.path.join(SOURCE_DIR, "scripts"))
        import repro_manifest
        m = repro_manifest.load(MANIFEST)
        ids = [e["id"] for e in m["entry"]]
        self.assertEqual(len(ids), len(set(ids)))
        # the fourth paper's results are listed and come from the sea_leg jobs
        sea = [e for e in m["entry"] if e["paper"] == "hutter"]
        self.assertTrue(sea)
        for e in sea:
            runs = {q["run"] for q in e.get("q", {}).values() if "run" in q}
            self.assertTrue(runs, e["id"])
            for r in runs:
                self.assertTrue(m["runs"][r]["job"].startswith("jobs/sea_leg_"), (e["id"], r))


if __name__ == "__main__":
    unittest.main()
