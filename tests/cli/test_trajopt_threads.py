"""Two IPOPT solves at once must not crash: Debian's IPOPT uses the sequential MUMPS, whose
global state two sweep threads corrupted (SIGSEGV, 'double free', MPI_ABORT in 3 of 3 runs of
this job before the solves were serialised in lib/packages/moving_mass/trajopt_hop.cpp)."""

import os
import unittest

import h5py
import numpy as np

from hopstab_cli import SOURCE_DIR, TempDirTest, binary_available, run

JOB = os.path.join(SOURCE_DIR, "jobs", "smoke", "moving_mass_trajopt.ini")


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class ConcurrentTrajoptTest(TempDirTest):
    def test_two_threads_one_point_per_chunk(self):
        for i in range(3):
            out = self.path(f"t{i}.h5")
            r = run(["run", JOB, "--quiet", "--threads", "2", "--output", out, "--set",
                     "job.chunk=1", "--set", "grid.analysis.h_f_first=0.1,0.15,0.2,0.25"],
                    timeout=300)
            self.assertEqual(r.returncode, 0, r.stderr[-2000:])
            self.assertNotIn("MPI_ABORT", r.stdout + r.stderr)
            with h5py.File(out, "r") as f:
                self.assertTrue(np.all(f["results/status"][()] == 0))


if __name__ == "__main__":
    unittest.main()
