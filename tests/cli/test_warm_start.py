"""Issue 17, parts 2-3 through the real `hopstab run`: warm starts along the grid, stability
boundaries, and [integrator] keys as grid axes. (Determinism of warm starts across threads,
chunks, shards and resume: test_determinism.py.)

References are independent of the code under test: warm starts are checked against the same
job without them (the fixed point does not depend on where Newton starts); boundaries against a
fine grid of plain fixed points across the bracketing cell (a different route: no bisection,
no warm starts), the type against the eigenvalues there; an [integrator] axis against separate
runs with the value in [integrator]."""

import os
import re
import sys
import textwrap
import unittest

import h5py
import numpy as np

from hopstab_cli import SLIP_CONFIG, SOURCE_DIR, TempDirTest, binary_available, run, write

sys.path.insert(0, os.path.join(SOURCE_DIR, "scripts", "figlib"))

TSLIP_CONFIG = os.path.join(SOURCE_DIR, "configs", "tslip_human.ini")


def slip_stability(grid, analysis="", integrator=""):
    return textwrap.dedent("""\
        [job]
        name = warmtest
        analysis = stability
        [model]
        include = {cfg}
        [grid]
        {grid}
        [analysis]
        y = 1.2
        xdot = 3
        {analysis}
        [integrator]
        {integrator}
        """).format(cfg=SLIP_CONFIG, grid=grid, analysis=analysis, integrator=integrator)


def tslip_job(grid, analysis="", model="mu = 0.4"):
    """Trunk-SLIP Fig. 2 at k~ = 10 (jobs/tslip_fig2.ini's settings) over `grid`."""
    return textwrap.dedent("""\
        [job]
        name = warmtest_tslip
        analysis = stability
        [model]
        name = tslip
        include = {cfg}
        k_tilde = 10
        {model}
        [grid]
        {grid}
        [analysis]
        y = 1.125 m
        phi = 90 deg
        xdot = 0
        phidot = 0
        {analysis}
        [integrator]
        rtol = 1e-10
        atol = 1e-10
        """).format(cfg=TSLIP_CONFIG, grid=grid, analysis=analysis, model=model)


def tslip_line(r_vpp, analysis=""):
    """Along r_VPP at mu = 0.4."""
    return tslip_job("model.r_vpp = %s m" % r_vpp, analysis)


def results(path):
    with h5py.File(path, "r") as f:
        return {k: f["results"][k][()] for k in f["results"].keys()}


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class WarmStartTest(TempDirTest):

    def run_job(self, text, name, *extra):
        job = write(self.path(name + ".ini"), text)
        out = self.path(name + ".h5")
        r = run(["run", job, "--threads", 2, "--quiet", "--output", out] + list(extra),
                timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        return results(out)

    def test_warm_starts_same_fixed_points_fewer_iterations(self):
        grid = ("model.theta_td = linspace(112, 120, 9) deg\n"
                "model.gamma = linspace(20, 40, 41)")
        cold = self.run_job(slip_stability(grid), "cold")
        warm = self.run_job(slip_stability(grid, "warm_start = neighbour\nwarm_block = 16"),
                            "warm")
        both = (cold["status"] == 0) & (warm["status"] == 0)
        self.assertGreater(both.sum(), 100)
        np.testing.assert_allclose(warm["lambda_max"][both], cold["lambda_max"][both],
                                   rtol=0, atol=1e-6)
        np.testing.assert_allclose(warm["fp_xdot"][both], cold["fp_xdot"][both], rtol=0,
                                   atol=1e-8)
        self.assertLess(np.nanmean(warm["newton_iterations"][both]),
                        np.nanmean(cold["newton_iterations"][both]) - 0.5)
        self.assertNotIn("newton_start", cold)
        start = warm["newton_start"]
        self.assertTrue(np.all(start[:, 0::16][warm["status"][:, 0::16] == 0] == 0))
        self.assertTrue(np.any(start == 1))

    def test_dry_run_times_runs_of_consecutive_points(self):
        # A run of consecutive points carries warm starts from point to point as the sweep
        # does, so a warm-started estimate is no longer an upper bound: here a few runs (each
        # up to a 64-point chunk, until it meets a point timed before) cover the 18 points.
        grid = "model.theta_td = linspace(112, 120, 9) deg\nmodel.gamma = 20, 30"
        for name, extra in (("dry_cold", ""), ("dry_warm", "warm_start = neighbour")):
            job = write(self.path(name + ".ini"), slip_stability(grid, extra))
            r = run(["run", "--dry-run", job, "--output", self.path(name + ".h5")], timeout=60)
            self.assertEqual(r.returncode, 0, r.stderr)
            m = re.search(r"(\d+) of 18 points timed in (\d+) runs? of consecutive", r.stdout)
            self.assertTrue(m, r.stdout)
            self.assertEqual(int(m.group(1)), 18)
            self.assertLessEqual(int(m.group(2)), 3, r.stdout)
            self.assertNotIn("upper bound", r.stdout)
            self.assertFalse(os.path.exists(self.path(name + ".h5")))

    def test_boundaries_match_a_fine_grid_by_another_route(self):
        coarse = self.run_job(tslip_line("linspace(0.14, 0.17, 7)", "boundaries = 1"), "coarse")
        r = np.linspace(0.14, 0.17, 7)
        found = {}
        for i in np.flatnonzero(~np.isnan(coarse["boundary_offset"])):
            x = r[i] + coarse["boundary_offset"][i] * (r[i + 1] - r[i])
            found[int(coarse["boundary_type"][i])] = (i, x)
            eig = complex(coarse["boundary_eig_re"][i], coarse["boundary_eig_im"][i])
            self.assertAlmostEqual(abs(eig), 1.0, delta=1e-6)
        # Along this line the trunk-SLIP loses stability by a complex pair (Neimark-Sacker)
        # and, further out, by a real eigenvalue through -1 (period doubling).
        self.assertEqual(sorted(found), [-1, 2], coarse["boundary_type"])
        # What the figures draw (scripts/figlib/boundaries.py) is the same crossing.
        import boundaries as bd
        with h5py.File(self.path("coarse.h5"), "r") as f:
            drawn = bd.points(f, r)
        self.assertEqual(sorted(drawn), [-1, 2])
        for kind, (x, _idx) in drawn.items():
            self.assertAlmostEqual(float(x[0]), found[kind][1], delta=1e-12)
        for kind, (i, x) in found.items():
            fine = self.run_job(tslip_line("linspace(%r, %r, 101)" % (r[i], r[i + 1])),
                                "fine%d" % kind)
            g = fine["lambda_max"] - 1
            self.assertTrue((fine["status"] == 0).all())
            cells = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
            self.assertEqual(len(cells), 1, g)
            xf = np.linspace(r[i], r[i + 1], 101)
            c = cells[0]
            self.assertGreaterEqual(x, xf[c])
            self.assertLessEqual(x, xf[c + 1])
            # The critical eigenvalue beside the crossing: complex for Neimark-Sacker, real
            # negative for period doubling.
            j = c + 1 if g[c + 1] > 0 else c
            re, im = fine["eig_eff_re"][j, 0], fine["eig_eff_im"][j, 0]
            if kind == 2:
                self.assertGreater(abs(im), 1e-3)
            else:
                self.assertLess(re, 0)
                self.assertEqual(im, 0)

    def test_boundaries_across_lines_match_a_fine_grid_and_the_transposed_grid(self):
        # At k~ = 10 and small r_VPP the stable region ends at mu ~ 0.54 by a fold (Fig. 2's
        # upper edge), a boundary that runs along r_VPP: boundaries = 2 locates it between
        # the mu lines.
        mu = np.linspace(0.50, 0.58, 5)
        rv = [0.03, 0.06]
        both = self.run_job(tslip_job("model.mu = linspace(0.50, 0.58, 5)\n"
                                      "model.r_vpp = 0.03, 0.06 m", "boundaries = 2", ""),
                            "across")
        self.assertEqual(both["boundary2_offset"].shape, (5, 2))
        self.assertTrue(np.isnan(both["boundary2_offset"][-1]).all())  # no next line
        found = np.argwhere(np.isfinite(both["boundary2_offset"]))
        self.assertEqual(len(found), 2, both["boundary2_offset"])  # one per r_VPP column
        # The same crossings by the other code path: mu the fastest axis, boundaries = 1.
        tr = self.run_job(tslip_job("model.r_vpp = 0.03, 0.06 m\n"
                                    "model.mu = linspace(0.50, 0.58, 5)", "boundaries = 1", ""),
                          "transposed")
        # What the figures draw (scripts/figlib/boundaries.py) are the same crossings.
        import boundaries as bd
        with h5py.File(self.path("across.h5"), "r") as f:
            drawn = bd.points_across(f, mu)
        self.assertEqual(sorted(drawn), [1])
        for i, j in found:
            y = mu[i] + both["boundary2_offset"][i, j] * (mu[i + 1] - mu[i])
            at = np.flatnonzero(drawn[1][1][-1] == j)
            self.assertEqual(len(at), 1)
            self.assertAlmostEqual(float(drawn[1][0][at[0]]), y, delta=1e-12)
            self.assertEqual(int(both["boundary2_type"][i, j]), 1)  # a fold
            eig = complex(both["boundary2_eig_re"][i, j], both["boundary2_eig_im"][i, j])
            self.assertAlmostEqual(eig.real, 1.0, delta=1e-6)
            self.assertAlmostEqual(tr["boundary_offset"][j, i], both["boundary2_offset"][i, j],
                                   delta=1e-6)
            self.assertEqual(tr["boundary_type"][j, i], both["boundary2_type"][i, j])
            # Plain fixed points on a fine line across the cell (no bisection, no warm starts).
            fine = self.run_job(tslip_job("model.mu = linspace(%r, %r, 101)" % (mu[i], mu[i + 1]),
                                          model="r_vpp = %r m" % rv[j]), "fine%d" % j)
            g = fine["lambda_max"] - 1
            self.assertTrue((fine["status"] == 0).all())
            cells = np.flatnonzero(np.sign(g[:-1]) != np.sign(g[1:]))
            self.assertEqual(len(cells), 1, g)
            yf = np.linspace(mu[i], mu[i + 1], 101)
            self.assertGreaterEqual(y, yf[cells[0]])
            self.assertLessEqual(y, yf[cells[0] + 1])
            # Beside the crossing the critical eigenvalue is real and near +1.
            k = cells[0] + 1 if g[cells[0] + 1] > 0 else cells[0]
            self.assertEqual(fine["eig_eff_im"][k, 0], 0)
            self.assertGreater(fine["eig_eff_re"][k, 0], 0.99)

    def test_integrator_axis_matches_separate_runs(self):
        grid = "integrator.rtol = 1e-6, 1e-9\nmodel.theta_td = 112, 116 deg"
        both = self.run_job(slip_stability(grid, integrator="atol = 1e-12"), "axis")
        for k, rtol in enumerate(("1e-6", "1e-9")):
            one = self.run_job(
                slip_stability("model.theta_td = 112, 116 deg",
                               integrator="atol = 1e-12\nrtol = %s" % rtol), "one%d" % k)
            self.assertEqual(both["lambda_max"][k].tobytes(), one["lambda_max"].tobytes())
            self.assertEqual(both["fp_xdot"][k].tobytes(), one["fp_xdot"].tobytes())
        self.assertEqual(list(both["rtol"]), [1e-6, 1e-9])
        # The tolerance changes the answer (the axis is applied, not ignored).
        self.assertNotEqual(both["lambda_max"][0, 0], both["lambda_max"][1, 0])

    def test_integrator_axis_survives_validate_print(self):
        job = write(self.path("axis.ini"), slip_stability(
            "integrator.rtol = 1e-6, 1e-9\nmodel.theta_td = 112, 116 deg",
            "warm_start = neighbour\nboundaries = 1", "atol = 1e-12"))
        v = run(["validate", job])
        self.assertEqual(v.returncode, 0, v.stderr)
        p = run(["validate", "--print", job])
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertRegex(p.stdout, r"(?m)^# rtol: a grid axis")
        again = write(self.path("again.ini"), p.stdout)
        w = run(["validate", again])
        self.assertEqual(w.returncode, 0, w.stderr)
        h = lambda t: re.search(r"job hash ([0-9a-f]{16})", t).group(1)
        self.assertEqual(h(w.stdout), h(v.stdout))

    def refused(self, text, key, pattern):
        job = write(self.path("bad.ini"), text)
        r = run(["validate", job])
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn(key, r.stderr)
        self.assertRegex(r.stderr, pattern)

    def test_bad_grids_are_refused(self):
        self.refused(slip_stability("mode = zip\nmodel.theta_td = 112, 116 deg\n"
                                    "model.gamma = 20, 30", "boundaries = 1"),
                     "analysis.boundaries", r"cartesian")
        self.refused(slip_stability("model.theta_td = 112, 116 deg\nintegrator.rtol = 1e-6, 1e-8",
                                    "boundaries = 1"),
                     "analysis.boundaries", r"integrator.rtol.*not a numeric")
        self.refused(slip_stability("model.gamma = 20, 30", "boundaries = 2"),
                     "analysis.boundaries", r"boundaries = 2 .* one axis")
        self.refused(slip_stability("integrator.rtol = 1e-6, 1e-8\nmodel.gamma = 20, 30",
                                    "boundaries = 2"),
                     "analysis.boundaries", r"second-fastest axis integrator.rtol")
        self.refused(slip_stability("model.gamma = 20, 30", "boundaries = 3"),
                     "analysis.boundaries", r"2")
        self.refused(slip_stability("integrator.rtol = 0, 1e-8"), "grid.integrator.rtol",
                     r"\(0, 1\)")
        self.refused(slip_stability("integrator.rtoll = 1e-6"), "grid.integrator.rtoll",
                     r"not a key of \[integrator\]")
        self.refused(slip_stability("solver.rtol = 1e-6"), "grid.solver.rtol",
                     r"integrator\.KEY")
        self.refused(slip_stability("model.gamma = 20, 30", "warm_start = sideways"),
                     "analysis.warm_start", r"none.*neighbour")


if __name__ == "__main__":
    unittest.main()
