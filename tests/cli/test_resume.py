"""Resumable, crash-safe, deterministic sweeps and sharding (issue 4), through the real CLI.

- SIGINT / SIGTERM: exit 130 / 143, a printed resume command; resuming completes and the
  file equals an uninterrupted single-thread run (scripts/h5compare.py).
- A changed job is refused (exit 4, differing keys listed, nothing written); a concurrent run
  is refused at once (exit 4) and the lock does not outlive a killed run.
- --restart recomputes everything; --retry-failed recomputes the failed points only.
- Kill test: SIGKILL at seeded random moments (>= 5 times), resume each time; after every kill
  the snapshot opens and snapshot + journal (read here independently) still hold every point
  held before, with the reference's values; the final file equals the reference.
- Disk full (a small tmpfs, else `ulimit -f`): exit 3 with a clear error; the file left is
  readable and resumes to the reference once there is space.
- Shards: 1, 2 and 3 shards merged equal the single run; a missing, a duplicated or a foreign
  shard is reported and nothing is written.
"""

import glob
import os
import re
import resource
import shlex
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

import h5py
import numpy as np

from hopstab_cli import (BINARY, SOURCE_DIR, TempDirTest, binary_available, compare,
                         journal_header, journal_records, load_kill_test, popen, run, seal,
                         snapshot, status_counts)
from figlib.hopstab_h5 import lock_held  # scripts/ is on the path (hopstab_cli); as report.py checks


kill_test = load_kill_test()
persisted_points = kill_test.persisted_points

SMOKE_MAP = os.path.join(SOURCE_DIR, "jobs", "smoke", "slip_map.ini")
# The smoke map made slow enough to stop mid-run: 30000 points at rtol = atol = 1e-12, with
# snapshots every 0.2 s (not part of the job's identity).
SLOW_SETS = kill_test.DEFAULT_SETS
# Runs that a test interrupts once their first points are journalled hand points over every
# 512 (the default is 1 MB of payload, 9,363 points of this map, often most of such a run):
# they still have most of their work ahead when the test signals them or fills the disk.
SMALL_HANDOVER = 512
SMALL_HANDOVERS = dict(os.environ, HOPSTAB_TEST_HANDOVER_POINTS=str(SMALL_HANDOVER))
PENDING = -1


def sets(extra=()):
    out = []
    for s in list(SLOW_SETS) + list(extra):
        out += ["--set", s]
    return out


def wait_for(cond, timeout, step=0.01):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return True
        time.sleep(step)
    return False


@unittest.skipUnless(binary_available(), "hopstab binary not built: " + BINARY)
class ResumeTest(TempDirTest):

    @classmethod
    def setUpClass(cls):
        # The uninterrupted single-thread runs every test compares against.
        cls._ref = tempfile.TemporaryDirectory(prefix="hopstab-cli-ref-")
        cls.slow_ref = os.path.join(cls._ref.name, "slow.h5")
        r = run(["run", SMOKE_MAP, "--threads", "1", "--quiet", "--output", cls.slow_ref] + sets(),
                timeout=300)
        assert r.returncode == 0, r.stderr
        cls.map_ref = os.path.join(cls._ref.name, "map.h5")
        r = run(["run", SMOKE_MAP, "--threads", "1", "--quiet", "--output", cls.map_ref])
        assert r.returncode == 0, r.stderr
        cls.slow_points = status_counts(cls.slow_ref)

    @classmethod
    def tearDownClass(cls):
        cls._ref.cleanup()

    def assert_same_as(self, ref, out):
        diffs = compare(ref, out)
        self.assertEqual(diffs, [], "differs from the uninterrupted single-thread run:\n" +
                         "\n".join(diffs[:20]))

    def start_slow(self, out, *extra, threads=2):
        return popen(["run", SMOKE_MAP, "--threads", threads, "--quiet", "--output", out] +
                     sets() + list(extra), cwd=self.dir, env=SMALL_HANDOVERS)

    def wait_progress(self, out, p, timeout=30):
        """Waits until some points are persisted (journal records), then freezes p with
        SIGSTOP (so that it cannot finish before the test signals it; SIGCONT resumes it)."""
        def some():
            j = out + ".journal"
            return p.poll() is not None or journal_records(j) >= 256
        self.assertTrue(wait_for(some, timeout), "no progress within %d s" % timeout)
        p.send_signal(signal.SIGSTOP)
        self.assertIsNone(p.poll(), "the run finished before it could be interrupted; "
                          "the job is too fast for this machine")

    # ---- signals ----

    def _signal_then_resume(self, sig, code, name):
        out = self.path("sig.h5")
        p = self.start_slow(out)
        self.wait_progress(out, p)
        t0 = time.monotonic()
        p.send_signal(sig)
        p.send_signal(signal.SIGCONT)
        stdout, stderr = p.communicate(timeout=30)
        stop_seconds = time.monotonic() - t0
        self.assertEqual(p.returncode, code, stderr)
        self.assertLess(stop_seconds, 10, "took %.1f s to stop" % stop_seconds)
        self.assertIn(name, stderr)
        m = re.search(r"[Rr]esume with: (.*)$", stderr, re.M)
        self.assertTrue(m, "no resume command printed: " + stderr)
        cmd = shlex.split(m.group(1))
        self.assertEqual(cmd[:2], ["hopstab", "run"])
        # After a clean stop the snapshot alone holds everything (journal emptied or absent).
        self.assertFalse(lock_held(out))
        with h5py.File(out, "r") as f:
            st = f["results/status"][()]
            self.assertEqual(f["provenance"].attrs["state"], "stopped")
        pending = int(np.sum(st == PENDING))
        self.assertGreater(pending, 0)
        self.assertIn("%d points pending" % pending, stderr)
        s = run(["status", out], cwd=self.dir)
        self.assertEqual(s.returncode, 0, s.stderr)
        self.assertRegex(s.stdout, r"\b%d pending\b" % pending)
        self.assertRegex(s.stdout, r"stopped|resumable")
        self.assertRegex(s.stdout, r"ETA")
        # The printed command resumes and completes; the file equals the reference.
        r = subprocess.run([BINARY] + cmd[1:] + ["--quiet"], capture_output=True, text=True,
                           timeout=300, cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b%d computed now\b" % pending)
        self.assert_same_as(self.slow_ref, out)
        self.assertFalse(os.path.exists(out + ".journal"), "journal left after a complete run")

    def test_sigint_resume(self):
        self._signal_then_resume(signal.SIGINT, 130, "SIGINT")

    def test_sigterm_resume(self):
        self._signal_then_resume(signal.SIGTERM, 143, "SIGTERM")

    # ---- refusals ----

    def test_changed_job_refused(self):
        out = self.path("part.h5")
        p = self.start_slow(out)
        self.wait_progress(out, p)
        p.kill()
        p.communicate()
        before = snapshot(self.dir)
        r = run(["run", SMOKE_MAP, "--quiet", "--output", out] +
                sets(["model.gamma=25", "analysis.y=1.3"]), cwd=self.dir)
        self.assertEqual(r.returncode, 4, r.stderr)
        for k in ("model.gamma", "analysis.y"):
            self.assertIn(k, r.stderr)
        self.assertNotIn("model.mass", r.stderr)
        after = snapshot(self.dir)
        for k in set(before) | set(after):
            if not k.endswith(".lock"):
                self.assertEqual(after.get(k), before.get(k), "%s changed" % k)
        # The unchanged job still resumes to the reference.
        r = run(["run", SMOKE_MAP, "--quiet", "--output", out] + sets(), cwd=self.dir, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_same_as(self.slow_ref, out)

    def test_concurrent_run_refused_and_lock_dies_with_its_process(self):
        out = self.path("busy.h5")
        p = self.start_slow(out)
        self.wait_progress(out, p)  # frozen: it keeps the lock and cannot finish meanwhile
        self.assertTrue(lock_held(out))
        t0 = time.monotonic()
        r = run(["run", SMOKE_MAP, "--quiet", "--output", out] + sets(), cwd=self.dir, timeout=30)
        secs = time.monotonic() - t0
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertLess(secs, 3.0, "the refusal was not immediate (%.1f s)" % secs)
        self.assertRegex(r.stderr, r"another hopstab run")
        self.assertIn(str(p.pid), r.stderr, "the lock holder's pid is not named")
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        s = run(["status", out])
        self.assertRegex(s.stdout, r"state: running")
        # SIGKILL the holder: the lock goes with it and a new run resumes.
        p.kill()
        p.communicate()
        self.assertFalse(lock_held(out))
        r = run(["run", SMOKE_MAP, "--quiet", "--output", out] + sets(), cwd=self.dir, timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_same_as(self.slow_ref, out)

    def test_file_independent_of_job_path_and_runtime_knobs(self):
        """Issue 4: the final file equals the uninterrupted run whatever the resumes looked
        like. A resume (or a shard on a cluster node) may name the job file by another path,
        or use other snapshot / chunk / sync settings (not part of the job's identity: the
        hash is the same); the file outside /provenance must not change with them."""
        a, b, c = self.path("abs.h5"), self.path("rel.h5"), self.path("knobs.h5")
        r = run(["run", SMOKE_MAP, "--quiet", "--output", a])
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run(["run", os.path.relpath(SMOKE_MAP, SOURCE_DIR), "--quiet", "--output", b],
                cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run(["run", SMOKE_MAP, "--quiet", "--output", c, "--set", "job.snapshot_seconds=30",
                 "--set", "job.chunk=16", "--set", "job.journal_sync_seconds=5"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(a, "r") as fa, h5py.File(c, "r") as fc:
            self.assertEqual(fa.attrs["job_hash"], fc.attrs["job_hash"])
        self.assertEqual(compare(a, b), [], "the job file's path changes the result file")
        self.assertEqual(compare(a, c), [], "runtime knobs change the result file")

    # ---- --restart, --retry-failed ----

    def test_restart(self):
        out = self.path("restart.h5")
        n = sum(status_counts(self.map_ref).values())
        # On a complete file: a plain run computes nothing, --restart everything.
        shutil.copyfile(self.map_ref, out)
        r = run(["run", SMOKE_MAP, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b0 computed now\b")
        r = run(["run", SMOKE_MAP, "--quiet", "--restart", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b%d computed now\b" % n)
        self.assertNotIn("recovered from the journal", r.stdout)
        self.assert_same_as(self.map_ref, out)
        # On a killed partial run of the slow job: --restart discards snapshot and journal.
        out2 = self.path("restart2.h5")
        p = self.start_slow(out2)
        self.wait_progress(out2, p)
        p.kill()
        p.communicate()
        self.assertGreater(len(persisted_points(out2)), 0)
        r = run(["run", SMOKE_MAP, "--quiet", "--restart", "--output", out2] + sets(),
                timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b%d computed now\b" % sum(self.slow_points.values()))
        self.assert_same_as(self.slow_ref, out2)

    def test_retry_failed(self):
        out = self.path("retry.h5")
        shutil.copyfile(self.map_ref, out)
        counts = status_counts(self.map_ref)
        failed = sum(n for c, n in counts.items() if c > 0)
        self.assertGreater(failed, 0, "the smoke map has no failed points to retry")
        r = run(["run", SMOKE_MAP, "--quiet", "--retry-failed", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b%d computed now\b" % failed)
        self.assert_same_as(self.map_ref, out)
        # Make some good points look failed (wrong status, garbage values): --retry-failed
        # must recompute exactly those and the failed ones, restoring the reference.
        with h5py.File(out, "r+") as f:
            st = f["results/status"]
            s = st[()]
            ok_idx = np.argwhere(s == 0)[::97]
            for i in ok_idx:
                s[tuple(i)] = 8  # no_convergence
            st[...] = s
            for n in f["results"]:
                if n != "status" and not h5py.h5ds.is_scale(f["results"][n].id):
                    d = f["results"][n]
                    a = d[()]
                    for i in ok_idx:
                        a[tuple(i)] = -12345.0
                    d[...] = a
        seal(out)  # the edit is a test fixture, not damage
        self.assertNotEqual(compare(self.map_ref, out), [])
        r = run(["run", SMOKE_MAP, "--quiet", "--output", out])
        self.assertRegex(r.stdout, r"\b0 computed now\b", "a plain resume recomputed failures")
        r = run(["run", SMOKE_MAP, "--quiet", "--retry-failed", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b%d computed now\b" % (failed + len(ok_idx)))
        self.assert_same_as(self.map_ref, out)

    # ---- SIGKILL at random moments ----

    def test_kill_at_random_moments(self):
        # Hand-overs of 512 points (the default is 1 MB of payload, 9,363 points here, which
        # these short runs seldom reach before their kill): many stored batches per run.
        handover = SMALL_HANDOVER
        os.environ["HOPSTAB_TEST_HANDOVER_POINTS"] = str(handover)
        try:
            kt = kill_test.KillTest(BINARY, SMOKE_MAP, self.dir, SLOW_SETS, threads=2,
                                    log=lambda s: print("  " + s))
            kt.use_reference(self.slow_ref)  # the same job and options, 1 thread, uninterrupted
            stats = kt.loop(kills=6, seed=20261214, min_delay=0.02, max_delay=0.6, probes=3,
                            timeout=150)
        finally:
            del os.environ["HOPSTAB_TEST_HANDOVER_POINTS"]
        print("  " + kill_test.summarize(stats))
        self.assertGreaterEqual(stats["kills"], 6)
        self.assertEqual(stats["unreadable"], 0, "a snapshot or journal was unreadable after a kill")
        self.assertEqual(stats["lost"], 0, "finished points were lost by a kill")
        self.assertEqual(stats["kill_changed_persisted"], 0,
                         "a SIGKILL changed what was persisted at the moment it struck")
        self.assertEqual(stats["wrong"], 0, "persisted points differ from the reference")
        self.assertEqual(stats["resume_failures"], 0)
        self.assertEqual(stats["mismatches"], 0, "the final file differs from the reference")
        self.assertGreater(sum(stats["persisted_gain"]), 0, "no kill landed after progress")
        # At most the points in flight are lost: what a worker has not yet handed over, at most
        # `handover` points per thread (jobs/sweep.hpp), plus the point each thread had started.
        self.assertLessEqual(max(stats["in_flight"] or [0]), 2 * handover + 2)

    # ---- disk full ----

    def _disk_full(self, out, mount_point=None, preexec=None, extra_sets=(), grow=None):
        r = subprocess.run([BINARY, "run", SMOKE_MAP, "--threads", "2", "--quiet", "--output",
                            out] + [a for s in extra_sets for a in ("--set", s)],
                           capture_output=True, text=True, timeout=60, preexec_fn=preexec)
        first = r
        self.assertRegex(r.stderr, r"(?i)no space left|disk full|file too large")
        self.assertRegex(r.stderr, r"[Rr]esume with: hopstab run")
        self.assertNotIn("internal error", r.stderr)
        # The file left is a readable result file; snapshot + journal hold what was done.
        done = persisted_points(out)
        ref_points = persisted_points(self.map_ref)
        for i, v in done.items():
            self.assertEqual(v, ref_points[i], "persisted point %d differs" % i)
        # The summary line counts what was stored, not what was computed and then refused.
        m = re.search(r"(\d+)/(\d+) points done", r.stdout)
        self.assertIsNotNone(m, r.stdout)
        self.assertEqual(int(m.group(1)), len(done), "the summary counts unstored points: " +
                         r.stdout)
        s = run(["status", out])
        self.assertEqual(s.returncode, 0, s.stderr)
        self.assertRegex(s.stdout, r"\bpending\b")
        # No partial snapshot is left; the file written beside the sweep stays only where a
        # journal of references keeps its values there (lib/io/journal.hpp).
        head = journal_header(out + ".journal")
        keep = head["values_file"] if head else None
        self.assertEqual([t for t in glob.glob(out + ".tmp*") if t != keep], [],
                         "a partial snapshot was left behind")
        grow()
        r = run(["run", SMOKE_MAP, "--threads", "2", "--quiet", "--output", out] +
                [a for s in extra_sets for a in ("--set", s)])
        self.assertEqual(r.returncode, 0, r.stderr)
        ref = self.map_ref
        if extra_sets:  # the overrides are recorded in /job: compare with the same overrides
            ref = self.path("ref_" + os.path.basename(out))
            r = run(["run", SMOKE_MAP, "--threads", "1", "--quiet", "--output", ref] +
                    [a for s in extra_sets for a in ("--set", s)])
            self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_same_as(ref, out)
        # Checked last so that a wrong code does not hide whether the file resumes.
        self.assertEqual(first.returncode, 3, "the run that hit the full disk exited %d "
                         "(-11: segfault), not 3: %s" % (first.returncode, first.stderr))
        return done

    def test_disk_full(self):
        # The smoke map's file is ~375 kB, its journal ~410 kB with values or 48 kB of
        # references beside the file written during the sweep: a 400 kB tmpfs takes the first
        # snapshot and fills while the journal grows, whichever the run can keep.
        mnt = self.mount_tmpfs("400k")
        if mnt is not None:
            def grow():
                subprocess.run(["mount", "-o", "remount,size=8m", mnt], check=True)

            def shrink():
                subprocess.run(["mount", "-o", "remount,size=400k", mnt], check=True)
            done = self._disk_full(os.path.join(mnt, "a.h5"), grow=grow)
            self.assertGreater(len(done), 0, "no finished point was preserved")
            for n in os.listdir(mnt):
                os.remove(os.path.join(mnt, n))
            shrink()
            self._disk_full(os.path.join(mnt, "b.h5"), extra_sets=["job.snapshot_seconds=0.01"],
                            grow=grow)
            # The same with the free-space check off, so that HDF5's own write fails inside
            # the library: still exit 3 with the old file intact (HDF5's exit-time clean-up
            # used to crash on the file it could not close: exit -11).
            for n in os.listdir(mnt):
                os.remove(os.path.join(mnt, n))
            shrink()
            os.environ["HOPSTAB_TEST_NO_SPACE_CHECK"] = "1"
            try:
                self._disk_full(os.path.join(mnt, "c.h5"),
                                extra_sets=["job.snapshot_seconds=0.01"], grow=grow)
            finally:
                del os.environ["HOPSTAB_TEST_NO_SPACE_CHECK"]
            return
        # No mount here: limit the file size of the run instead (EFBIG instead of ENOSPC).
        limit = 370 * 1024  # above the 366 kB snapshot, below the 384 kB full journal

        def preexec():
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
        done = self._disk_full(self.path("c.h5"), preexec=preexec, grow=lambda: None)
        self.assertGreater(len(done), 0, "no finished point was preserved")

    def test_a_full_disk_during_a_run_that_journals_references(self):
        # A fresh run journals references: the values are in the file written beside the
        # sweep (reserved at the start), the records (16 bytes) in the journal. The disk fills
        # while it runs: exit 3, every persisted point right, and the next run reads the values
        # back from that file and completes the job exactly.
        mnt = self.mount_tmpfs("16m")
        if mnt is None:
            self.skipTest("mounting a tmpfs is not allowed here")
        out = os.path.join(mnt, "r.h5")
        p = subprocess.Popen([BINARY, "run", SMOKE_MAP, "--threads", "2", "--quiet", "--output",
                              out] + sets(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True, env=SMALL_HANDOVERS)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and p.poll() is None:
            if journal_records(out + ".journal") >= 256:
                break
            time.sleep(0.01)
        with open(out + ".journal", "rb") as fh:
            self.assertEqual(fh.read(8), b"HOPJRNL2")
        with open(os.path.join(mnt, "filler"), "wb", buffering=0) as fh:  # the rest of the disk
            try:
                while fh.write(b"\0" * 4096):
                    pass
            except OSError:
                pass
        _, err = p.communicate(timeout=120)
        self.assertEqual(p.returncode, 3, err)
        self.assertRegex(err, r"(?i)no space left")
        done = persisted_points(out)
        ref_points = persisted_points(self.slow_ref)
        self.assertGreater(len(done), 0, "no finished point was preserved")
        for i, v in done.items():
            self.assertEqual(v, ref_points[i], "persisted point %d differs" % i)
        os.remove(os.path.join(mnt, "filler"))
        r = run(["run", SMOKE_MAP, "--threads", "2", "--quiet", "--output", out] + sets())
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b%d computed now\b" % (30000 - len(done)))
        self.assert_same_as(self.slow_ref, out)
        self.assertEqual(glob.glob(out + ".tmp*"), [])

    def test_tight_disk_that_fits_the_whole_write_still_completes(self):
        # The final file written beside the sweep takes a whole file's disk for the whole run.
        # On a 1200 kB tmpfs (room for the snapshot, its successor and the journal, not for a
        # third file too) session 4's binary completed 5 of 5 runs with snapshots every 0.01 s,
        # and this one failed 5 of 5 ("no space left") until the streamed file learnt to yield.
        mnt = self.mount_tmpfs("1200k")
        if mnt is None:
            self.skipTest("cannot mount a tmpfs here")
        out = os.path.join(mnt, "tight.h5")
        extra = ["--set", "job.snapshot_seconds=0.01"]
        for attempt in range(4):  # the snapshots land at other moments in each run
            for n in os.listdir(mnt):
                os.remove(os.path.join(mnt, n))
            r = subprocess.run([BINARY, "run", SMOKE_MAP, "--threads", "2", "--quiet", "--output",
                                out] + extra, capture_output=True, text=True, timeout=120)
            self.assertEqual(r.returncode, 0, "run %d: %s" % (attempt, r.stderr))
            self.assertEqual(glob.glob(out + ".tmp*"), [], "a temporary was left behind")
        ref = self.path("ref_tight.h5")
        r = run(["run", SMOKE_MAP, "--threads", "1", "--quiet", "--output", ref] + extra)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_same_as(ref, out)

    # ---- shards ----

    def _shards(self, n, prefix):
        files = []
        for i in range(1, n + 1):
            f = self.path("%s%dof%d.h5" % (prefix, i, n))
            r = run(["run", SMOKE_MAP, "--threads", "2", "--quiet", "--shard", "%d/%d" % (i, n),
                     "--output", f])
            self.assertEqual(r.returncode, 0, r.stderr)
            files.append(f)
        return files

    def test_shards_merge_to_the_single_run(self):
        total = sum(status_counts(self.map_ref).values())
        for n in (1, 2, 3):
            with self.subTest(shards=n):
                files = self._shards(n, "s")
                sizes = []
                for f in files:
                    c = status_counts(f)
                    sizes.append(total - c.get(-2, 0))
                    self.assertEqual(c.get(PENDING, 0), 0)
                self.assertEqual(sum(sizes), total)
                self.assertLessEqual(max(sizes) - min(sizes), 1, "unbalanced shards %s" % sizes)
                merged = self.path("merged%d.h5" % n)
                r = run(["merge", merged] + files[::-1])  # order of arguments does not matter
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assert_same_as(self.map_ref, merged)

    def test_merge_refuses_gaps_overlaps_and_foreign_shards(self):
        files = self._shards(3, "g")
        cases = {
            "missing": [files[0], files[2]],
            "duplicated": [files[0], files[1], files[1], files[2]],
            "duplicated_copy": [files[0], files[1], self._copy(files[1]), files[2]],
        }
        other = self.path("other1of3.h5")
        r = run(["run", SMOKE_MAP, "--quiet", "--shard", "1/3", "--set", "model.gamma=21",
                 "--output", other])
        self.assertEqual(r.returncode, 0, r.stderr)
        cases["foreign"] = [other, files[1], files[2]]
        two = self._shards(2, "h")
        cases["mixed_counts"] = [files[0], files[1], two[1]]
        cases["not_a_shard"] = [self.map_ref]
        for name, args in cases.items():
            with self.subTest(case=name):
                out = self.path("m_%s.h5" % name)
                before = {f: snapshot_file(f) for f in args}
                r = run(["merge", out] + args)
                self.assertNotEqual(r.returncode, 0, "merge accepted %s shards" % name)
                self.assertIn(r.returncode, (2, 4), r.stderr)
                self.assertFalse(os.path.exists(out), "merge wrote a file")
                self.assertEqual(glob.glob(out + ".tmp*"), [])
                self.assertTrue(r.stderr.strip(), "no message")
                if name == "missing":
                    self.assertRegex(r.stderr, r"(?i)gap.*shard 2")
                if name.startswith("duplicated"):
                    self.assertRegex(r.stderr, r"(?i)overlap.*shard 2")
                for f in args:
                    self.assertEqual(snapshot_file(f), before[f], "merge changed " + f)
        # A partial shard (a gap inside a shard: points still pending) is refused too.
        part = self.path("p2of3.h5")
        shutil.copyfile(files[1], part)
        with h5py.File(part, "r+") as f:
            st = f["results/status"]
            s = st[()]
            mine = np.argwhere(s != -2)
            for i in mine[:5]:
                s[tuple(i)] = PENDING
            st[...] = s
        seal(part)  # the edit is a test fixture, not damage
        out = self.path("m_partial.h5")
        r = run(["merge", out, files[0], part, files[2]])
        self.assertNotEqual(r.returncode, 0)
        self.assertRegex(r.stderr, r"(?i)gap.*5 pending")
        self.assertFalse(os.path.exists(out))

    def _copy(self, f):
        c = f.replace(".h5", "_copy.h5")
        shutil.copyfile(f, c)
        return c


def snapshot_file(f):
    st = os.stat(f)
    with open(f, "rb") as fh:
        import hashlib
        return hashlib.sha256(fh.read()).hexdigest(), st.st_mtime_ns


if __name__ == "__main__":
    unittest.main()
