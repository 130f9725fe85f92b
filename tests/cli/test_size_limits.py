"""Memory bombs (issue 18): jobs whose grid or per-point histories cannot fit are refused by
`validate` and `run` with exit 2, one line naming the file and the key, before anything is
materialised. On main, `linspace(100, 120, 1e8) deg` with max_points = 1e12 took seconds and
about 1 GB before validating as ok, `samples = 1e11` was "internal error: std::bad_alloc",
`response` with t_end = 3000 s, dt = 1e-6 s wrapped an int and n_apex = 100000 over 1e4
points passed validate (bad_alloc when run).

`validate` prints the estimate of the result arrays; it is checked here against the datasets
of a real file (read with h5py, an independent count of the bytes), and the cap
`[job] max_result_bytes` against it (refused one byte below, accepted at it)."""

import math
import os
import re
import resource
import unittest

from hopstab_cli import SLIP_MAP_JOB, SOURCE_DIR, TempDirTest, Timer, binary_available, run, write

RESPONSE_JOB = os.path.join(SOURCE_DIR, "jobs", "smoke", "tslip_response.ini")
TIMEOUT = 20
ADDRESS_LIMIT = 1 << 30  # 1 GiB of address space: main's 1e8-value linspace alone needed 0.8 GB


def limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_LIMIT, ADDRESS_LIMIT))


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class SizeLimits(TempDirTest):
    def assert_refused(self, job, sets, pattern, cmds=("validate", "run")):
        for cmd in cmds:
            args = [cmd, job] + [a for s in sets for a in ("--set", s)]
            if cmd == "run":
                args += ["--quiet", "--output", self.path("out.h5")]
            with Timer() as t:
                r = run(args, timeout=TIMEOUT, preexec_fn=limit_memory)
            self.assertEqual(r.returncode, 2, "%s %s: %s" % (cmd, sets, r.stderr))
            lines = r.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, r.stderr)
            self.assertNotIn("internal error", r.stderr)
            self.assertIn(job, r.stderr)
            self.assertRegex(r.stderr, pattern)
            self.assertLess(t.seconds, 5, "%s took %.1f s before refusing" % (cmd, t.seconds))
        self.assertFalse(os.path.exists(self.path("out.h5")))

    def job(self):
        return write(self.path("job.ini"), SLIP_MAP_JOB)

    def test_huge_linspace_refused_before_materialised(self):
        # 3e8 points of 14 doubles: 34 GB of results, refused by the size check; the 1e8 axis
        # values are never allocated (1 GiB address-space limit, under 5 s).
        self.assert_refused(self.job(), ["job.max_points=1e12",
                                         "grid.model.theta_td=linspace(100, 120, 1e8) deg"],
                            r"job\.max_result_bytes: the result arrays would need [\d.]+ GB")
        self.assert_refused(self.job(), ["job.max_points=1e12",
                                         "grid.model.theta_td=linspace(100, 120, 1e9) deg"],
                            r"job\.max_result_bytes")

    def test_random_samples_refused(self):
        self.assert_refused(self.job(), ["job.max_points=1e12", "grid.mode=random",
                                         "grid.samples=1e11",
                                         "grid.model.theta_td=uniform(100, 120) deg",
                                         "grid.analysis.xdot=uniform(1, 3)"],
                            r"job\.max_result_bytes: .*100000000000 points")

    def test_response_history_longer_than_an_int(self):
        # t_end / dt = 3e9 samples per history (more than 2^31): 120 GB per point.
        self.assert_refused(RESPONSE_JOB, ["analysis.t_end=3000", "analysis.dt=1e-6"],
                            r"job\.max_result_bytes: .*hist_t, 3000000001 values per point")
        self.assert_refused(RESPONSE_JOB, ["analysis.t_end=1e300", "analysis.dt=1e-300"],
                            r"analysis\.t_end")

    def test_long_apex_histories_over_many_points(self):
        # n_apex = 100000 over 2 x 10000 points: about 96 GB.
        self.assert_refused(RESPONSE_JOB, ["analysis.n_apex=100000",
                                           "grid.model.k_tilde=linspace(15, 25, 10000)"],
                            r"job\.max_result_bytes: .*20000 points.*100001 values per point")

    def test_raised_cap_still_refuses_more_than_the_machine_has(self):
        phys = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        points = int(phys // (14 * 8)) + 1000  # 14 doubles per point of the map job
        if points > 1e12:
            self.skipTest("more memory than max_points can reach (%d bytes)" % phys)
        n = int(math.isqrt(points)) + 1  # two axes of n values each (a linspace takes 1e9)
        self.assert_refused(self.job(), ["job.max_points=1e12", "job.max_result_bytes=1.8e19",
                                         "grid.model.theta_td=linspace(100, 120, %d) deg" % n,
                                         "grid.analysis.xdot=linspace(1, 3, %d)" % n],
                            r"job\.max_result_bytes: .*more than this machine's", cmds=("validate",))

    def test_estimate_matches_the_file_and_the_cap_applies(self):
        import h5py
        job = self.job()
        v = run(["validate", job])
        self.assertEqual(v.returncode, 0, v.stderr)
        m = re.search(r"result size: .*\((\d+) bytes\).*\((\d+) points x (\d+) doubles per point",
                      v.stdout)
        self.assertIsNotNone(m, v.stdout)
        estimate, points, payload = (int(x) for x in m.groups())
        out = self.path("o.h5")
        r = run(["run", job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        # Bytes of the arrays a run holds, counted from the file: status, every field (in
        # /results and /timings), the grid's axis values.
        with h5py.File(out, "r") as f:
            status = f["results/status"]
            fields = [d for g in ("results", "timings") if g in f for d in f[g].values()
                      if d.name != "/results/status" and not d.attrs.get("CLASS") == b"DIMENSION_SCALE"]
            n_points = status.size
            file_payload = sum(d.size for d in fields) // n_points
            axes = sum(d.nbytes for d in f["grid"].values())
            counted = status.nbytes + sum(d.nbytes for d in fields) + axes
        self.assertEqual(points, n_points)
        self.assertEqual(payload, file_payload)
        self.assertEqual(estimate, counted)
        self.assertLess(estimate, os.path.getsize(out))  # the file adds metadata
        # The cap: one byte below the estimate is refused, the estimate itself accepted.
        self.assert_refused(job, ["job.max_result_bytes=%d" % (estimate - 1)],
                            r"job\.max_result_bytes = %d" % (estimate - 1))
        ok = run(["validate", job, "--set", "job.max_result_bytes=%d" % estimate])
        self.assertEqual(ok.returncode, 0, ok.stderr)


if __name__ == "__main__":
    unittest.main()
