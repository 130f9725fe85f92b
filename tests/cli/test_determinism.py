"""Same job, same result bytes (issue 12, docs/CONTRACTS.md "Determinism"): every smoke job
run on 1 and on 2 threads, as 2 shards merged, and SIGKILLed mid-run then resumed gives files
identical outside /provenance and /timings: every group, dataset (dtype, shape, raw bytes)
and attribute of /, /results, /grid, /job and /options (scripts/h5compare.py).

The kill is a real SIGKILL, sent by the run itself once half its points are stored
(HOPSTAB_TEST_KILL_AFTER_POINTS: the smoke sweeps last milliseconds, too short to time a kill
from outside), with interval snapshots every millisecond and one point per chunk so the
killed run leaves both a snapshot holding points and a journal. The killed run uses one
thread: with one point per chunk, two threads would run moving_mass_trajopt's two IPOPT
solves at once, and MUMPS (libdmumps_seq) crashes on concurrent solves (a separate bug);
the 2-thread reference and the resume cover the threads.

Warm starts (issue 17, lib/analyses/stability_line.hpp): a point's Newton run may start from
its neighbour's fixed point, so its bytes depend on the neighbour's being computed by the same
rule whichever worker, chunk, shard or run computes it. The smoke job
slip_stability_warm (blocks of 4 along gamma, boundaries on) is one of the smoke jobs above;
the second test splits it further: chunks of 1, 3 and 5 points on 2 threads (each chunk
starting mid-block, so the worker recomputes the block's prefix), 3 shards (no shard holds a
point's neighbour), and kills at several points of a block before resuming."""

import glob
import os
import signal
import unittest

import h5py

from hopstab_cli import SOURCE_DIR, TempDirTest, binary_available, run
import h5compare

SMOKE_JOBS = sorted(glob.glob(os.path.join(SOURCE_DIR, "jobs", "smoke", "*.ini")))
IGNORE = ("/provenance", "/timings")


def points(path):
    with h5py.File(path, "r") as f:
        return int(f["results/status"].size)


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class DeterminismTest(TempDirTest):

    def run_ok(self, args, env=None):
        r = run(args, timeout=300, env=env)
        self.assertEqual(r.returncode, 0, "%s: %s" % (" ".join(map(str, args)), r.stderr))
        return r

    def same(self, a, b, what):
        diffs = h5compare.compare(a, b, ignore=IGNORE)
        self.assertEqual(diffs, [], "%s differs from the 2-thread run: %s" % (what, diffs[:5]))

    def test_threads_shards_and_kill_resume_give_identical_files(self):
        self.assertTrue(SMOKE_JOBS)
        for job in SMOKE_JOBS:
            name = os.path.basename(job)[:-4]
            with self.subTest(job=name):
                ref = self.path(name + ".t2.h5")
                self.run_ok(["run", job, "--threads", 2, "--quiet", "--output", ref])
                t1 = self.path(name + ".t1.h5")
                self.run_ok(["run", job, "--threads", 1, "--quiet", "--output", t1])
                self.same(t1, ref, "1 thread")

                shards = []
                for i in (1, 2):
                    s = self.path("%s.shard%d.h5" % (name, i))
                    self.run_ok(["run", job, "--threads", 1, "--quiet", "--shard", "%d/2" % i,
                                 "--output", s])
                    shards.append(s)
                merged = self.path(name + ".merged.h5")
                self.run_ok(["merge", merged] + shards)
                self.same(merged, ref, "2 shards merged")

                n = points(ref)
                killed = self.path(name + ".killed.h5")
                env = dict(os.environ, HOPSTAB_TEST_KILL_AFTER_POINTS=str(max(1, n // 2)))
                knobs = ["--set", "job.snapshot_seconds=0.001", "--set", "job.chunk=1"]
                r = run(["run", job, "--threads", 1, "--quiet", "--output", killed] + knobs,
                        timeout=300, env=env)
                self.assertEqual(r.returncode, -signal.SIGKILL, "the run was not killed: " +
                                 r.stdout + r.stderr)
                if n > 1:
                    self.assertTrue(os.path.exists(killed + ".journal"), "no journal left")
                r = self.run_ok(["run", job, "--threads", 2, "--quiet", "--output", killed])
                self.same(killed, ref, "killed + resumed")

    def test_warm_started_stability_across_chunks_shards_and_resume(self):
        job = os.path.join(SOURCE_DIR, "jobs", "smoke", "slip_stability_warm.ini")
        ref = self.path("warm.ref.h5")
        self.run_ok(["run", job, "--threads", 1, "--quiet", "--output", ref,
                     "--set", "job.chunk=100000"])
        with h5py.File(ref, "r") as f:
            start = f["results/newton_start"][...]
            kinds = f["results/boundary_type"][...]
            across = f["results/boundary2_type"][...]
        # The job exercises what it is meant to: warm starts inside blocks, guesses at the
        # block starts (every 4th gamma), and located boundaries along both axes (the ones
        # across lines from the look-ahead to the next line).
        self.assertTrue((start[:, 0::4] == 0).all(), start)
        self.assertTrue((start[:, 1::4] >= 1).all(), start)
        self.assertGreater(int((kinds == kinds).sum()), 0, "no boundary located")
        self.assertGreater(int((across == across).sum()), 0, "no boundary located across")
        for chunk in (1, 3, 5, None):  # None: the analysis' chunks of whole lines
            out = self.path("warm.chunk%s.h5" % chunk)
            self.run_ok(["run", job, "--threads", 2, "--quiet", "--output", out] +
                        ([] if chunk is None else ["--set", "job.chunk=%d" % chunk]))
            self.same(out, ref, "chunk %s on 2 threads" % chunk)
        shards = []
        for i in (1, 2, 3):
            s = self.path("warm.shard%d.h5" % i)
            self.run_ok(["run", job, "--threads", 2, "--quiet", "--shard", "%d/3" % i,
                         "--set", "job.chunk=2", "--output", s])
            shards.append(s)
        merged = self.path("warm.merged.h5")
        self.run_ok(["merge", merged] + shards)
        self.same(merged, ref, "3 shards merged")
        n = points(ref)
        for after in (5, 18, n - 2):
            killed = self.path("warm.killed%d.h5" % after)
            env = dict(os.environ, HOPSTAB_TEST_KILL_AFTER_POINTS=str(after))
            r = run(["run", job, "--threads", 1, "--quiet", "--output", killed,
                     "--set", "job.snapshot_seconds=0.001", "--set", "job.chunk=1"],
                    timeout=300, env=env)
            self.assertEqual(r.returncode, -signal.SIGKILL, r.stdout + r.stderr)
            self.run_ok(["run", job, "--threads", 2, "--quiet", "--output", killed,
                         "--set", "job.chunk=3"])
            self.same(killed, ref, "killed after %d points + resumed" % after)
        # Points the wall-clock cap cut (integrator.wall_time_max) must not leave a cut
        # neighbour behind for the next warm start: computed again, the file is the same.
        cut = self.path("warm.cut.h5")
        self.run_ok(["run", job, "--threads", 2, "--quiet", "--output", cut,
                     "--set", "integrator.wall_time_max=0.0002"])
        with h5py.File(cut, "r") as f:
            cut_points = int((f["results/status"][()] != 0).sum())
        self.run_ok(["run", job, "--threads", 2, "--quiet", "--output", cut, "--retry-failed"])
        self.same(cut, ref, "%d points cut by wall_time_max, then retried" % cut_points)


if __name__ == "__main__":
    unittest.main()
