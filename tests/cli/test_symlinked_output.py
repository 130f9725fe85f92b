"""An output reached through a symlink is written at the link's target (issue 18): the link
stays a link, the target is the result, and runs through the link and through the target
share one lock. Before, the snapshot's rename replaced the link by a regular file beside the
target, so the two paths shared a lock but wrote different files."""

import fcntl
import os
import unittest

from hopstab_cli import TempDirTest, binary_available, compare, run, slip_map_job, write


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class SymlinkedOutputTest(TempDirTest):
    def setUp(self):
        super().setUp()
        self.job = write(self.path("j.ini"), slip_map_job(8, 6))
        os.makedirs(self.path("real"))
        self.real = self.path("real", "r.h5")
        self.link = self.path("link.h5")
        os.symlink(self.real, self.link)

    def test_run_through_a_link_writes_the_target(self):
        r = run(["run", self.job, "--quiet", "--output", self.link])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.islink(self.link))
        self.assertTrue(os.path.isfile(self.real))
        ref = self.path("ref.h5")
        self.assertEqual(run(["run", self.job, "--quiet", "--output", ref]).returncode, 0)
        self.assertEqual(compare(self.real, ref), [])
        # A restart through the link rewrites the target, never the link.
        r = run(["run", self.job, "--quiet", "--restart", "--output", self.link])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.islink(self.link))
        self.assertEqual(compare(self.real, ref), [])
        self.assertFalse([n for n in os.listdir(self.dir) if n.startswith("link.h5.")],
                         os.listdir(self.dir))

    def test_link_and_target_share_one_lock(self):
        fd = os.open(self.real + ".lock", os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            r = run(["run", self.job, "--quiet", "--output", self.link])
        finally:
            os.close(fd)
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertTrue(os.path.islink(self.link))

    def test_merge_through_a_link_writes_the_target(self):
        shards = []
        for i in (1, 2):
            s = self.path(f"s{i}.h5")
            r = run(["run", self.job, "--quiet", "--shard", f"{i}/2", "--output", s])
            self.assertEqual(r.returncode, 0, r.stderr)
            shards.append(s)
        r = run(["merge", self.link] + shards)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.islink(self.link))
        self.assertTrue(os.path.isfile(self.real))


if __name__ == "__main__":
    unittest.main()
