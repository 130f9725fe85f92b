"""Hostile job files (issue 18): inputs that hung, exhausted memory or crashed `validate` and
`run` on main. Each must give exit 2 with one line naming the file, within a timeout.

- A line such as `%invalid_line%` hung both at 100 % CPU (Boost.Program_options substitutes
  `%name%` placeholders into its own error message and loops on this one).
- `include =` of a device (/dev/zero read until memory ran out), a directory (read as an empty
  file), a FIFO (blocks), a 5,000-character name or a symlink loop (internal errors), and a
  chain of 3,500 includes (stack overflow).
- The fuzz regression inputs (tests/fuzz/regressions): damaged result files that crashed
  `inspect` / `status` inside HDF5 on main are refused with exit 3 and one line.
"""

import glob
import os
import shutil
import unittest

from hopstab_cli import SLIP_MAP_JOB, SOURCE_DIR, TempDirTest, binary_available, run, write

TIMEOUT = 20  # seconds: every case here is refused in milliseconds


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class HostileJobs(TempDirTest):
    def assert_refused(self, job, what, pattern=None, code=2):
        for cmd in (["validate", job], ["run", job, "--quiet", "--output", self.path("out.h5")]):
            r = run(cmd, timeout=TIMEOUT)  # raises TimeoutExpired on a hang
            self.assertEqual(r.returncode, code, "%s: %s: %s" % (what, cmd[0], r.stderr))
            lines = r.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, "%s: %s: %r" % (what, cmd[0], r.stderr))
            self.assertNotIn("internal error", r.stderr)
            if pattern:
                self.assertRegex(r.stderr, pattern, what)
        self.assertFalse(os.path.exists(self.path("out.h5")))

    def job_with(self, extra, name="job.ini"):
        return write(self.path(name), SLIP_MAP_JOB.replace("[analysis]\n", extra + "\n[analysis]\n"))

    def test_placeholder_line_does_not_hang(self):
        for line in ("%invalid_line%", "%canonical_option%", "%option%", "%value% junk"):
            job = write(self.path("job.ini"), SLIP_MAP_JOB + line + "\n")
            self.assert_refused(job, line, r"job\.ini.*line \d+")

    def test_include_of_a_device_directory_fifo(self):
        os.mkdir(self.path("adir"))
        os.mkfifo(self.path("afifo"))
        for target, pattern in (("/dev/zero", "not a regular file"), (self.path("adir"), "directory"),
                                (self.path("afifo"), "not a regular file")):
            job = write(self.path("job.ini"), SLIP_MAP_JOB.replace("[model]\n", "[model]\ninclude = %s\n" % target))
            self.assert_refused(job, target, pattern)

    def test_job_file_that_is_a_device_or_fifo(self):
        os.mkfifo(self.path("job_fifo.ini"))
        for p in ("/dev/zero", self.path("job_fifo.ini")):
            r = run(["validate", p], timeout=TIMEOUT)
            self.assertEqual(r.returncode, 2, r.stderr)
            self.assertIn(p, r.stderr)

    def test_include_name_too_long_and_symlink_loop(self):
        job = write(self.path("job.ini"), SLIP_MAP_JOB.replace("[model]\n", "[model]\ninclude = %s\n" % ("x" * 5000)))
        self.assert_refused(job, "long name", "longer than")
        os.symlink(self.path("loop_b"), self.path("loop_a"))
        os.symlink(self.path("loop_a"), self.path("loop_b"))
        job = write(self.path("job.ini"), SLIP_MAP_JOB.replace("[model]\n", "[model]\ninclude = %s\n" % self.path("loop_a")))
        self.assert_refused(job, "symlink loop")

    def test_deep_include_chain(self):
        depth = 3500
        for i in range(depth):
            nxt = "include = inc%d.ini\n" % (i + 1) if i + 1 < depth else ""
            write(self.path("inc%d.ini" % i), "[model]\n" + nxt)
        job = write(self.path("job.ini"), SLIP_MAP_JOB.replace("[model]\n", "[model]\ninclude = inc0.ini\n"))
        self.assert_refused(job, "3500 includes", "deeper than")

    def test_grid_size_overflow(self):
        # 65536^4 = 2^64 points: on main the product wrapped to 0 ("the grid is empty"), and
        # other lengths wrap to a small count that validates and runs.
        job = write(self.path("job.ini"), SLIP_MAP_JOB.replace(
            "[grid]\nmodel.theta_td = linspace(100, 120, 3) deg\nanalysis.xdot = 1, 2, 3\n",
            "[grid]\nmodel.theta_td = linspace(100, 120, 65536) deg\nanalysis.xdot = linspace(1, 3, 65536)\n"
            "model.gamma = linspace(10, 30, 65536)\nmodel.mass = linspace(70, 90, 65536)\n"))
        self.assert_refused(job, "2^64 points", "2\\^64")

    def test_linspace_memory_bomb_is_refused_before_materialising(self):
        # linspace(..., 1e9) took 13 GB on main before the max-points error; now it is refused
        # at once. The time bound is generous for a loaded machine; the point is "not minutes".
        import time
        job = write(self.path("job.ini"), SLIP_MAP_JOB.replace(
            "model.theta_td = linspace(100, 120, 3) deg", "model.theta_td = linspace(100, 120, 1e9) deg"))
        t0 = time.monotonic()
        self.assert_refused(job, "linspace 1e9", "max_points")
        self.assertLess(time.monotonic() - t0, 10)

    def test_empty_output(self):
        job = write(self.path("job.ini"), SLIP_MAP_JOB.replace("[job]\n", "[job]\noutput =\n"))
        self.assert_refused(job, "empty output", "job.output")
        job = write(self.path("job2.ini"), SLIP_MAP_JOB)
        r = run(["run", job, "--quiet", "--output", ""], timeout=TIMEOUT)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("--output", r.stderr)

    def test_huge_include_is_refused_before_reading(self):
        big = self.path("big.ini")
        with open(big, "wb") as f:
            f.truncate(64 << 20)  # sparse: 64 MiB of zeros
        job = write(self.path("job.ini"), SLIP_MAP_JOB.replace("[model]\n", "[model]\ninclude = %s\n" % big))
        self.assert_refused(job, "64 MiB include", "larger than")


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class FuzzRegressions(TempDirTest):
    def test_regression_inputs_are_refused(self):
        files = sorted(glob.glob(os.path.join(SOURCE_DIR, "tests", "fuzz", "regressions", "*.h5")))
        self.assertGreater(len(files), 0)
        for src in files:
            p = self.path(os.path.basename(src))
            shutil.copy(src, p)
            for cmd in ("inspect", "status"):
                r = run([cmd, p], timeout=TIMEOUT)
                self.assertEqual(r.returncode, 3, "%s %s: %d %s" % (cmd, src, r.returncode, r.stderr))
                self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                self.assertIn(p, r.stderr)


if __name__ == "__main__":
    unittest.main()
