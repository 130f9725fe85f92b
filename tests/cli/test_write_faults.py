"""Every failed write, read or sync of a run is reported, and nothing wrong is ever installed.

A fault injector (tests/support/fail_pwrite.c, preloaded) fails one chosen call on the files
in the output's folder (the snapshots and the file written beside the sweep, OUT.h5.tmp*, the
journal, the lock, the folder itself): a write with ENOSPC, as a full disk would (that write
alone, every write from then on, or every later write to the journal), a read or an fsync
with EIO, as a failing device would. A first run logs the calls; then each in turn is failed
in a run of its own, each way. (The value blocks' hand-overs depend on timing, so a later
run's n-th call may be a neighbour of the logged one.) Whatever call fails:
- the run either completes with the reference's file, or exits 3 naming the cause, never
  anything else (no crash, no exit 0 with a wrong file);
- every point the file and its journal hold as finished is the reference's, status and values;
- a resume without the fault completes the job to the reference.
`merge` and `export` get the same: exit 3 naming the cause and nothing left behind (a lock file
aside), or a correct file.

Why: HDF5 holds a small dataset's raw data in the dataset's sieve buffer and writes it when the
dataset is closed, and the close's error was not checked. A snapshot whose status bytes never
reached a full disk was sealed and installed; read back as 0 ("ok") for points never computed,
with NaN values (seen in test_resume's test_disk_full, case c, about once in 200 runs under
load). Failing that one write reproduces it every time; so does failing the status write that
completes the file beside the sweep, which left a run exiting 0 with every status pending.
"""

import os
import re
import shutil
import subprocess
import unittest

from hopstab_cli import (BINARY, SOURCE_DIR, TempDirTest, binary_available, compare,
                         load_kill_test, run)

SMOKE_MAP = os.path.join(SOURCE_DIR, "jobs", "smoke", "slip_map.ini")
FAULT_LIB = os.environ.get("HOPSTAB_FAULT_LIB",
                           os.path.join(SOURCE_DIR, "build", "tests", "libhopstab_fail_pwrite.so"))


persisted_points = load_kill_test().persisted_points


def fault_env(path_text, nth, log="", **extra):
    """The environment of a command whose n-th counted call on a file whose path contains
    `path_text` fails (tests/support/fail_pwrite.c); nth 0 only logs them to `log`."""
    return dict(os.environ, LD_PRELOAD=FAULT_LIB, HOPSTAB_FAULT_PATH=path_text,
                HOPSTAB_FAULT_NTH=str(nth), HOPSTAB_FAULT_LOG=log, **extra)


def run_job(out, env=None):
    return subprocess.run([BINARY, "run", SMOKE_MAP, "--threads", "2", "--quiet", "--output", out],
                          capture_output=True, text=True, timeout=120, env=env)


def logged_calls(log):
    with open(log) as fh:
        return [line.split(" ", 3) for line in fh.read().splitlines()]


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class WriteFaultTest(TempDirTest):
    def setUp(self):
        super().setUp()
        self.assertTrue(os.path.exists(FAULT_LIB), "the fault injector is not built: " + FAULT_LIB)
        self.ref = self.path("ref.h5")
        r = run(["run", SMOKE_MAP, "--threads", "1", "--quiet", "--output", self.ref])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.ref_points = persisted_points(self.ref)

    # How the disk behaves after the chosen write failed: space is freed (the other writes
    # succeed), it stays full, or it stays full for the journal only (the file being written
    # finds space, as when the journal's rewrite freed some: how the fault was first seen).
    MODES = {"alone": {}, "full": {"HOPSTAB_FAULT_STICKY": "1"},
             "journal full": {"HOPSTAB_FAULT_THEN_PATH": ".journal"}}

    def check_outcome(self, r, out, what, cause, before=(), hint=False):
        """A faulty run's outcome: exit 0 with the reference's file, or exit 3 naming `cause`
        with every finished point the reference's, every point of `before` kept, and a resume
        (no fault) that recomputes none of those and completes the job to the reference.
        `hint`: a run that leaves finished points prints the resume command."""
        self.assertIn(r.returncode, (0, 3), "%s: exit %d: %s" % (what, r.returncode, r.stderr))
        self.assertNotIn("internal error", r.stderr, what)
        if r.returncode == 0:
            self.assertEqual(compare(self.ref, out), [], what + ": exit 0, wrong file")
            return 0
        self.assertRegex(r.stderr, cause, what)
        done = persisted_points(out)
        wrong = [i for i, v in done.items() if v != self.ref_points[i]]
        lost = [i for i in before if i not in done]
        self.assertEqual((wrong[:5], lost[:5]), ([], []), "%s: %d points wrong, %d stored "
                         "before lost: %s" % (what, len(wrong), len(lost), r.stderr))
        if hint and done:
            self.assertRegex(r.stderr, r"resume with: hopstab run", what)
        r = run_job(out)
        self.assertEqual(r.returncode, 0, what + ": the next resume: " + r.stderr)
        m = re.search(r"(\d+) computed now", r.stdout)
        self.assertIsNotNone(m, r.stdout)
        self.assertLessEqual(int(m.group(1)), len(self.ref_points) - len(done),
                             what + ": the next resume recomputed stored points")
        self.assertEqual(compare(self.ref, out), [], what + ": the resumed file")
        return 3

    def killed_run(self):
        """A folder holding a killed run's out.h5 and what beside it holds its points: an
        all-pending snapshot, a journal of references and the file holding their values."""
        base = self.path("partial")
        if os.path.isdir(base):
            return base
        os.mkdir(base)
        env = dict(os.environ, HOPSTAB_TEST_HANDOVER_POINTS="256",
                   HOPSTAB_TEST_KILL_AFTER_POINTS="1000")
        r = run_job(os.path.join(base, "out.h5"), env)
        self.assertEqual(r.returncode, -9, r.stderr)
        self.assertGreater(len(persisted_points(os.path.join(base, "out.h5"))), 0)
        return base

    def copy_of(self, base, name):
        d = self.path(name)
        shutil.copytree(base, d)
        return os.path.join(d, "out.h5")

    def fresh(self, name):
        os.mkdir(self.path(name))
        return self.path(name, "out.h5")

    def each_fault(self, make_out, kind, extra, cause, before=(), modes=None, least=5,
                   hint=False):
        """Fails each counted call of a run of the job (on the files of its output's folder) in
        turn, in each of `modes`, and checks every outcome; returns the exit codes' counts."""
        log = self.path("%s.log" % kind)
        out = make_out("%s_logged" % kind)
        r = run_job(out, fault_env(os.path.dirname(out), 0, log, **extra))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(compare(self.ref, out), [])
        calls = logged_calls(log)
        self.assertGreaterEqual(len(calls), least, kind + ": the injector saw too few calls")
        exits = {}
        for n, mode in [(n, m) for n in range(1, len(calls) + 1) for m in (modes or [""])]:
            what = "%s: call %d of %d (%s bytes at %s in %s)%s" % (
                kind, n, len(calls), calls[n - 1][1], calls[n - 1][2],
                os.path.basename(calls[n - 1][3]), ", then " + mode if mode else "")
            with self.subTest(kind=kind, call=n, mode=mode):
                out = make_out("%s_%d_%s" % (kind, n, mode.replace(" ", "_")))
                env = fault_env(os.path.dirname(out), n, **extra, **self.MODES.get(mode, {}))
                code = self.check_outcome(run_job(out, env), out, what, cause, before, hint)
                exits[code] = exits.get(code, 0) + 1
        print("%s: exit codes over %d faulty runs: %s" % (kind, sum(exits.values()), exits))
        return exits, len(calls)

    def test_each_failed_write_is_reported_and_nothing_wrong_is_installed(self):
        # The snapshot at the start, the file beside the sweep (its skeleton, the value blocks,
        # its completion), the journal, the lock: well over a hundred writes.
        exits, n = self.each_fault(self.fresh, "fresh_writes", {}, r"(?i)no space left|disk full",
                                   modes=list(self.MODES), least=40, hint=True)
        # Most writes are the file's own: failing one fails the run.
        self.assertGreater(exits.get(3, 0), n, exits)

    def test_each_failed_write_of_a_resume_keeps_what_was_stored(self):
        # A resume reads the killed run's state back, completes it and installs the file.
        base = self.killed_run()
        self.each_fault(lambda name: self.copy_of(base, name), "resume_writes", {},
                        r"(?i)no space left|disk full",
                        before=persisted_points(os.path.join(base, "out.h5")),
                        modes=list(self.MODES), least=10)

    def test_each_failed_read_of_a_resume_loses_nothing(self):
        # A read the system refuses (EIO, a bad sector) while a resume reads the killed run's
        # snapshot, journal and values back. A failed read of the journal was taken for a torn
        # end (the journal truncated there) or a missing header (the values file it points at
        # removed as a stale temporary); one of the result file, for a damaged or foreign
        # file (exit 4).
        base = self.killed_run()
        self.each_fault(lambda name: self.copy_of(base, name), "resume_reads",
                        {"HOPSTAB_FAULT_READS": "1"}, r"Input/output error",
                        before=persisted_points(os.path.join(base, "out.h5")), least=20)

    def test_each_failed_sync_loses_nothing(self):
        # An fsync the device refuses (EIO), of a file or of the folder after a rename, in a
        # fresh run and in a resume of a killed run.
        base = self.killed_run()
        self.each_fault(self.fresh, "fresh_syncs", {"HOPSTAB_FAULT_SYNCS": "1"},
                        r"Input/output error")
        self.each_fault(lambda name: self.copy_of(base, name), "resume_syncs",
                        {"HOPSTAB_FAULT_SYNCS": "1"}, r"Input/output error",
                        before=persisted_points(os.path.join(base, "out.h5")))

    def faulty(self, args, path_text, nth, log=""):
        return subprocess.run([BINARY] + args, capture_output=True, text=True, timeout=120,
                              env=fault_env(path_text, nth, log))

    def writes_of(self, args, path_text):
        log = self.path("writes_%d.log" % len(os.listdir(self.dir)))
        r = self.faulty(args, path_text, 0, log)
        self.assertEqual(r.returncode, 0, r.stderr)
        return len(logged_calls(log))

    def test_a_failed_merge_writes_nothing(self):
        shards = []
        for i in (1, 2):
            shards.append(self.path("s%d.h5" % i))
            r = run(["run", SMOKE_MAP, "--quiet", "--shard", "%d/2" % i, "--output", shards[-1]])
            self.assertEqual(r.returncode, 0, r.stderr)
        n = self.writes_of(["merge", self.path("probe.h5")] + shards, "probe.h5")
        self.assertGreater(n, 10)
        for k in range(1, n + 1):
            with self.subTest(write=k):
                out = self.path("m%d.h5" % k)
                r = self.faulty(["merge", out] + shards, os.path.basename(out), k)
                self.assertIn(r.returncode, (0, 3), "merge, write %d of %d: %s" % (k, n, r.stderr))
                if r.returncode == 0:  # the lock's pid (advisory) is the one write it survives
                    self.assertEqual(compare(self.ref, out), [])
                    continue
                self.assertRegex(r.stderr, r"(?i)no space left", r.stderr)
                # Nothing left but the lock file (kept by design: io/lock.cpp).
                left = [f for f in os.listdir(self.dir) if f.startswith("m%d." % k)]
                self.assertEqual([f for f in left if not f.endswith(".lock")], [],
                                 "merge, write %d: something was left" % k)
                r = run(["merge", out] + shards)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertEqual(compare(self.ref, out), [])

    def test_a_failed_export_leaves_no_file(self):
        out = self.path("t.csv")
        n = self.writes_of(["export", self.ref, "-f", "csv", "-o", self.path("probe.csv")],
                           "probe.csv")
        for k in range(1, n + 1):
            r = self.faulty(["export", self.ref, "-f", "csv", "-o", out], "t.csv", k)
            self.assertEqual(r.returncode, 3, r.stderr)
            self.assertRegex(r.stderr, r"cannot write .*t\.csv: No space left on device")
            self.assertEqual([f for f in os.listdir(self.dir) if f.startswith("t.csv")], [])


if __name__ == "__main__":
    unittest.main()
