"""Model packages through the CLI (issue 12): the compatibility table of `hopstab list`, the
exit-2 refusal of an analysis a model cannot do (naming the models that qualify), the
moving-mass closed loop's apex times (the silent-NaN bug: the map called its apex-to-apex
time hop_time, the loop looked for step_time), and NaN in every field of a failed point.

Expected values come from the job files and from physics, not from hopstab: compatibility
from what each model is (only the trunk-SLIP has a trunk posture; only the active SLIP has a
closed-form stance approximation), apex times bounded by the ballistic flight of the body."""

import math
import os
import unittest

import h5py
import numpy as np

from hopstab_cli import SOURCE_DIR, TempDirTest, binary_available, run, write

MM_CONFIG = os.path.join(SOURCE_DIR, "configs", "moving_mass_b.ini")
TSLIP_CONFIG = os.path.join(SOURCE_DIR, "configs", "tslip_human.ini")


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class Packages(TempDirTest):
    def compat_table(self):
        r = run(["list"])
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = r.stdout.splitlines()
        start = next(i for i, l in enumerate(lines) if l.startswith("compatibility"))
        header = lines[start + 1].split()
        table = {}
        for l in lines[start + 2:]:
            if not l.startswith("  "):
                break
            cells = l.split()
            name = " ".join(cells[: len(cells) - len(header)])
            table[name] = dict(zip(header, cells[len(cells) - len(header):]))
        return header, table

    def test_list_shows_compatibility_from_what_models_are(self):
        header, t = self.compat_table()
        self.assertTrue({"aslip", "moving_mass", "slip", "tslip", "sea_leg"} <= set(header), header)
        # Every model has a return map and a fixed-point analysis.
        for m in header:
            self.assertEqual(t["map"][m], "x")
            self.assertEqual(t["stability"][m], "x")
        # Only the trunk-SLIP steers a trunk by a VPP angle.
        self.assertEqual([m for m in header if t["vpp_control"][m] == "x"], ["tslip"])
        self.assertEqual([m for m in header if t["controller vpp_lqr"][m] == "x"], ["tslip"])
        # Only the active SLIP has the closed-form approximate stance map of its paper.
        self.assertEqual([m for m in header if t["aslip_error"][m] == "x"], ["aslip"])
        # Trajectory optimisation of a hop exists for the moving-mass hopper only.
        self.assertEqual([m for m in header if t["trajopt"][m] == "x"], ["moving_mass"])
        # The moving-mass hopper has no input to choose at the apex.
        self.assertEqual(t["controller apex"]["moving_mass"], ".")
        # The series-elastic leg's adaptation analysis is its own.
        self.assertEqual([m for m in header if t["sea_leg_adaptation"][m] == "x"], ["sea_leg"])
        # Columns line up: every row has one cell per model.
        for name, row in t.items():
            self.assertEqual(len(row), len(header), name)

    def test_incompatible_pairing_is_exit_2_naming_the_qualifying_models(self):
        job = write(self.path("j.ini"), "[job]\nname = j\nanalysis = vpp_control\n[model]\n"
                    "include = %s\n[analysis]\nz_b = 0.6\ny = 0.04\nydot = 0\ndelta = 0\n"
                    "deltadot = 0\n" % MM_CONFIG)
        r = run(["validate", job])
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("job.analysis", r.stderr)
        self.assertIn("vpp_posture", r.stderr)
        self.assertIn("{tslip}", r.stderr)
        self.assertEqual(r.stderr.count("\n"), 1, r.stderr)  # one line

    def test_moving_mass_response_has_apex_times(self):
        out = self.path("r.h5")
        job = write(self.path("r.ini"), "[job]\nname = r\nanalysis = response\n[model]\n"
                    "include = %s\n[analysis]\nn_apex = 3\nt_end = 1\nz_b = 0.6\ny = 0.04\n"
                    "ydot = 0\ndelta = 0\ndeltadot = 0\n[integrator]\nrtol = 1e-9\n"
                    "atol = 1e-9\nmax_step = 1e-3\n" % MM_CONFIG)
        r = run(["run", job, "--output", out, "--threads", "1"], timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(out, "r") as f:
            t = f["results/apex_t"][()].ravel()
            n = int(f["results/n_valid_apex"][()].ravel()[0])
            z = f["results/apex_z_b"][()].ravel()
        self.assertGreaterEqual(n, 2)
        self.assertTrue(np.all(np.isfinite(t[:n])), t)
        # A loose physical bound that catches NaN, zero and runaway times: a hop lasts more
        # than nothing and less than a free fall from the apex height and back plus a
        # generous one-second stance.
        g = 9.81
        for k in range(1, n):
            dt = t[k] - t[k - 1]
            self.assertGreater(dt, 0.0)
            self.assertLess(dt, 2 * math.sqrt(2 * max(z[k - 1], z[k]) / g) + 1.0)

    def test_failed_stability_point_is_nan_in_every_field(self):
        # An apex below the touch-down height: no fixed point can be found from it.
        out = self.path("s.h5")
        job = write(self.path("s.ini"), "[job]\nname = s\nanalysis = stability\n[model]\n"
                    "include = %s\n[grid]\nanalysis.y = 0.5, 1.2\n[analysis]\nxdot = 5\n"
                    % os.path.join(SOURCE_DIR, "configs", "slip_default.ini"))
        r = run(["run", job, "--output", out, "--threads", "1"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(out, "r") as f:
            st = f["results/status"][()]
            self.assertNotEqual(st[0], 0)  # y = 0.5 < l0 sin(theta_td): fails
            for k, d in f["results"].items():
                if k == "status" or not isinstance(d, h5py.Dataset) or d.dtype.kind != "f":
                    continue
                if h5py.h5ds.is_scale(d.id):
                    continue  # a coordinate (the grid axis' copy for xarray)
                if d.shape[: st.ndim] != st.shape:
                    continue  # a dimension scale
                self.assertTrue(np.all(np.isnan(d[0])), k)


if __name__ == "__main__":
    unittest.main()
