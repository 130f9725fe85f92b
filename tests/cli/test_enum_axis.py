"""Enumerated keys as grid axes: `model.stance = numerical, approximate` sweeps both stance
maps of the active SLIP in one job. The expected values come from separate one-stance runs
of the same grid (`--set model.stance=...`), so the test checks that each slice of the
combined file is exactly what the single-choice job computes; bad lists get exit 2 with the
allowed choices named."""

import os
import textwrap
import unittest

import h5py
import numpy as np

from hopstab_cli import SOURCE_DIR, TempDirTest, binary_available, run, write

FIG5 = os.path.join(SOURCE_DIR, "configs", "aslip_fig5.ini")


def job(stance_line, mode=""):
    return textwrap.dedent("""\
        [job]
        name = clitest_enum_axis
        analysis = map
        [model]
        include = {cfg}
        {stance_model}
        [grid]
        {mode}
        model.l_c2 = linspace(-0.04, 0.04, 5) m
        {stance_grid}
        [analysis]
        y = 1.4
        xdot = 2.0
        [integrator]
        rtol = 1e-10
        atol = 1e-10
        """).format(cfg=FIG5, mode=mode,
                    stance_model=stance_line if not stance_line.startswith("model.") else "",
                    stance_grid=stance_line if stance_line.startswith("model.") else "")


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class EnumeratedAxisTest(TempDirTest):
    def test_stance_axis_matches_single_stance_runs(self):
        both = write(self.path("both.ini"), job("model.stance = numerical, approximate"))
        r = run(["run", both, "--threads", "2", "--quiet", "--output", self.path("both.h5")])
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(self.path("both.h5"), "r") as f:
            ax = f["grid/stance"]
            self.assertEqual(list(ax[()]), [0.0, 1.0])
            self.assertEqual([s.decode() if isinstance(s, bytes) else s
                              for s in ax.attrs["labels"]], ["numerical", "approximate"])
            fields = {k: f["results"][k][()] for k in f["results"]
                      if not h5py.h5ds.is_scale(f["results"][k].id)}  # not the coordinates
        self.assertEqual(fields["status"].shape, (5, 2))
        for i, choice in enumerate(["numerical", "approximate"]):
            single = write(self.path(choice + ".ini"), job("stance = " + choice))
            out = self.path(choice + ".h5")
            r = run(["run", single, "--threads", "1", "--quiet", "--output", out])
            self.assertEqual(r.returncode, 0, r.stderr)
            with h5py.File(out, "r") as f:
                for k, v in fields.items():
                    ref = f["results"][k][()]
                    np.testing.assert_array_equal(v[:, i], ref, err_msg="%s, %s" % (choice, k))
        # The two maps really differ (the approximation has an error of its own), so the
        # axis is not silently ignored.
        numeric = [k for k in fields if k != "status" and fields[k].dtype.kind == "f"]
        self.assertTrue(any(np.nanmax(np.abs(fields[k][:, 0] - fields[k][:, 1])) > 1e-6
                            for k in numeric), "stance axis had no effect")
        i = run(["inspect", self.path("both.h5")])
        self.assertEqual(i.returncode, 0, i.stderr)
        self.assertIn("model.stance = numerical, approximate", i.stdout)

    def test_bad_choice_lists(self):
        cases = [
            (job("model.stance = numerical, analytic"), r"'analytic' is not allowed.*numerical, approximate"),
            (job("model.stance = numerical", mode="mode = random\nsamples = 3").replace(
                "linspace(-0.04, 0.04, 5)", "uniform(-0.04, 0.04)"), r"cannot be a random axis"),
        ]
        for text, pattern in cases:
            p = write(self.path("bad.ini"), text)
            r = run(["validate", p])
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertRegex(r.stderr, pattern)
            self.assertIn("grid.model.stance", r.stderr)

    def test_axis_needing_larger_fields_is_refused(self):
        # n_steps sets the length of every history field, laid out once per job from the
        # [analysis] value (9 here): an axis value above it would overflow the fields.
        text = open(os.path.join(SOURCE_DIR, "jobs", "smoke", "control_convergence.ini")).read()
        text = text.replace("include = configs/", "include = " + SOURCE_DIR + "/configs/")
        text = text.replace("[grid]\n", "[grid]\nanalysis.n_steps = 3, 12\n")
        p = write(self.path("steps.ini"), text)
        r = run(["validate", p])
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("grid.analysis.n_steps", r.stderr)
        self.assertRegex(r.stderr, r"value 12 needs larger result fields than the \[analysis\] "
                                   r"value 9")


if __name__ == "__main__":
    unittest.main()
