"""Full disks, reruns of complete jobs and side files (issue 18).

- A 100 % full disk was exit 4 "output directory ... is not writable" (the write probe could
  not tell ENOSPC from EACCES): now exit 3 "no space left", and a read-only folder stays 4.
- A rerun of a complete job rewrote the whole file (it needed free space equal to the file's
  size, failed on a full disk and left a journal behind): now the file is left byte for byte
  (same mtime) and nothing is written beside it, on a full disk too.
- Leftover `OUT.h5.tmp.<host>.<pid>.<hex>` temporaries of a killed run are removed by the next
  run that holds the lock: that exact pattern only, never a symlink, never another user's file.
- scripts/cluster/slurm-array.sbatch's merge step left `NAME.merging.h5.lock` behind (and a
  killed merge's temporary stayed forever; `merge` now removes it under the lock too).

Full disks are a small tmpfs as in test_resume.py's test_disk_full; where mount is not allowed,
`ulimit -f` (EFBIG, also "no space") stands in for the full disk and the read-only case is
skipped (said so in the skip message)."""

import glob
import os
import resource
import signal
import subprocess
import unittest

from hopstab_cli import (BINARY, SLIP_MAP_JOB, SOURCE_DIR, TempDirTest, binary_available,
                         file_digest, run, write)

SBATCH = os.path.join(SOURCE_DIR, "scripts", "cluster", "slurm-array.sbatch")


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class DiskAndSideFiles(TempDirTest):
    def setUp(self):
        super().setUp()
        self.job = write(self.path("job.ini"), SLIP_MAP_JOB)

    @staticmethod
    def fill(folder):
        """Fills the file system of `folder` to the last block."""
        fd = os.open(os.path.join(folder, "fill"), os.O_WRONLY | os.O_CREAT | os.O_APPEND)
        try:
            while True:
                os.write(fd, b"\0" * 4096)
        except OSError:
            pass
        finally:
            os.close(fd)
        st = os.statvfs(folder)
        assert st.f_bavail == 0, "the disk is not full"

    def assert_untouched_rerun(self, out, preexec=None):
        before = (file_digest(out), os.stat(out).st_mtime_ns, sorted(os.listdir(os.path.dirname(out))))
        r = run(["run", self.job, "--quiet", "--output", out], preexec_fn=preexec)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotIn("error", r.stderr)
        after = (file_digest(out), os.stat(out).st_mtime_ns, sorted(os.listdir(os.path.dirname(out))))
        self.assertEqual(before[0], after[0], "the complete file was rewritten")
        self.assertEqual(before[1], after[1], "the complete file was replaced (mtime)")
        self.assertFalse(os.path.exists(out + ".journal"), "a journal was left behind")
        self.assertEqual(glob.glob(out + ".tmp*"), [])
        extra = set(after[2]) - set(before[2])
        self.assertEqual(extra, set(), "new files beside the output")

    def test_complete_rerun_leaves_the_file_untouched(self):
        out = self.path("o.h5")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_untouched_rerun(out)
        # --retry-failed with failures (3 of the 9 points go backwards) is work: computed and
        # written (a new snapshot, so a new mtime).
        mtime = os.stat(out).st_mtime_ns
        r = run(["run", self.job, "--quiet", "--output", out, "--retry-failed"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b3 computed now")
        self.assertNotEqual(os.stat(out).st_mtime_ns, mtime)

    def test_full_disk(self):
        mnt = self.mount_tmpfs("1m")
        if mnt is None:
            self.skipTest("cannot mount a tmpfs here (test_no_space_without_mount covers EFBIG)")
        out = os.path.join(mnt, "o.h5")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.fill(mnt)
        # A rerun of the complete job needs no space: exit 0, the file untouched.
        self.assert_untouched_rerun(out)
        # A new output on the full disk: exit 3 "no space left", not exit 4 "not writable".
        new = os.path.join(mnt, "new.h5")
        r = run(["run", self.job, "--quiet", "--output", new])
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertRegex(r.stderr, r"job\.ini: job\.output: no space left in .*No space left on device")
        self.assertNotIn("not writable", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertFalse(os.path.exists(new))
        self.assertEqual(glob.glob(os.path.join(mnt, "*.tmp*")) + glob.glob(os.path.join(mnt, ".hopstab-write-test*")), [])
        # An incomplete file on the full disk: exit 3 as well, the file left as it was.
        os.remove(os.path.join(mnt, "fill"))
        part = os.path.join(mnt, "part.h5")
        env = dict(os.environ, HOPSTAB_TEST_KILL_AFTER_POINTS="1")
        subprocess.run([BINARY, "run", self.job, "--quiet", "--threads", "1", "--output", part],
                       capture_output=True, env=env, timeout=60)
        self.assertTrue(os.path.exists(part))
        self.fill(mnt)
        d = file_digest(part)
        r = run(["run", self.job, "--quiet", "--output", part])
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertRegex(r.stderr, r"no space left")
        self.assertEqual(file_digest(part), d)
        # A read-only folder is still exit 4 "not writable".
        os.remove(os.path.join(mnt, "fill"))
        subprocess.run(["mount", "-o", "remount,ro", mnt], check=True)
        self.addCleanup(lambda: subprocess.run(["mount", "-o", "remount,rw", mnt], check=False))
        r = run(["run", self.job, "--quiet", "--output", os.path.join(mnt, "ro.h5")])
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertRegex(r.stderr, r"not writable \(Read-only file system")

    def test_no_inodes_left(self):
        # A file system out of inodes: the probe and the new lock file cannot be created
        # (ENOSPC); exit 3, not exit 4 "cannot lock".
        mnt = self.path("inodes")
        os.makedirs(mnt)
        m = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m,nr_inodes=16", "tmpfs", mnt],
                           capture_output=True, text=True)
        if m.returncode != 0:
            self.skipTest("cannot mount a tmpfs here")
        self.addCleanup(lambda: subprocess.run(["umount", mnt], check=False))
        k = 0
        try:
            while True:
                open(os.path.join(mnt, "f%d" % k), "w").close()
                k += 1
        except OSError:
            pass
        r = run(["run", self.job, "--quiet", "--output", os.path.join(mnt, "o.h5")])
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertRegex(r.stderr, r"job\.output: .*No space left on device")
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)

    def test_no_space_without_mount(self):
        # ulimit -f 0: every write of a byte fails with EFBIG (SIGXFSZ ignored), the stand-in
        # for a full disk where mount is not allowed.
        def preexec():
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (0, 0))
        out = self.path("o.h5")
        r = run(["run", self.job, "--quiet", "--output", out], preexec_fn=preexec)
        self.assertEqual(r.returncode, 3, r.stderr)
        self.assertRegex(r.stderr, r"no space left .*File too large")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assert_untouched_rerun(out, preexec=preexec)

    def test_stale_temporaries_of_a_killed_run_are_removed(self):
        out = self.path("o.h5")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        hexes = "0123456789abcdef"
        mine = [out + ".tmp.node1.4242." + hexes, out + ".progress.tmp.node1.77." + hexes]
        for p in mine:
            write(p, "left by a killed run")
        keep = [out + ".tmp.node1.4242.xyz", out + ".tmp.node1.x." + hexes, out + ".tmp",
                out + ".tmp.a.b.c." + hexes, self.path("other.h5.tmp.node1.1." + hexes)]
        for p in keep:
            write(p, "not ours")
        target = write(self.path("victim"), "precious")
        link = out + ".tmp.node1.5." + hexes
        os.symlink(target, link)
        foreign = out + ".tmp.node1.6." + hexes
        write(foreign, "another user's")
        os.chown(foreign, 65534, 65534)
        # Needs the lock and a run: --retry-failed recomputes the 3 failed points.
        r = run(["run", self.job, "--quiet", "--output", out, "--retry-failed"])
        self.assertEqual(r.returncode, 0, r.stderr)
        for p in mine:
            self.assertFalse(os.path.exists(p), p)
        for p in keep + [foreign]:
            self.assertTrue(os.path.exists(p), p)
        self.assertTrue(os.path.islink(link))
        with open(target) as f:
            self.assertEqual(f.read(), "precious")

    def test_slurm_merge_step_leaves_no_lock(self):
        shards = []
        for i in (1, 2):
            s = self.path("res", "clitest.shard%d-of-2.h5" % i)
            os.makedirs(os.path.dirname(s), exist_ok=True)
            r = run(["run", self.job, "--quiet", "--shard", "%d/2" % i, "--output", s])
            self.assertEqual(r.returncode, 0, r.stderr)
            shards.append(s)
        # A killed earlier merge's temporary: removed by the merge that holds the lock.
        write(self.path("res", "clitest.merging.h5.tmp.node9.12.0123456789abcdef"), "torn")
        r = subprocess.run(["bash", SBATCH, "merge", BINARY, self.job, "2", self.path("res"),
                            "clitest"], capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(self.path("res", "clitest.h5")))
        left = sorted(n for n in os.listdir(self.path("res")) if "merging" in n)
        self.assertEqual(left, [], "the merge step left %s" % left)


if __name__ == "__main__":
    unittest.main()
