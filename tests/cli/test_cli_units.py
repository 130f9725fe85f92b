"""Issue 15, "Units with dimensions": a written unit must have the key's dimension (every
mismatch the issue lists is exit 2 naming the file, the key, the unit written and the units
allowed); `inf` only where the key documents "inf = unlimited"; physically meaningless values
(a negative apex height) refused at load. Conversions that are right stay right: the expected
values are unit identities (100 cm = 1 m, 1000 mm = 1 m, 80000 g = 80 kg), not hopstab output."""

import re
import textwrap
import unittest

from hopstab_cli import SLIP_CONFIG, SOURCE_DIR, TempDirTest, binary_available, run, write

SLIP_JOB = textwrap.dedent("""\
    [job]
    name = units
    analysis = map
    [model]
    name = slip
    mass = 80
    l0 = 1
    g = 9.81
    gamma = 20
    theta_td = 110 deg
    [analysis]
    y = 1.2
    xdot = 3
    """)


def with_line(text, section, line):
    """`text` with `line` set in [section] (replacing the key if present)."""
    key = line.split("=")[0].strip()
    out, cur, done = [], None, False
    for l in text.splitlines():
        s = l.strip()
        if s.startswith("["):
            if cur == section and not done:
                out.append(line)
                done = True
            cur = s[1:-1]
        elif cur == section and s.split("=")[0].strip() == key:
            if not done:
                out.append(line)
                done = True
            continue
        out.append(l)
    if not done:
        if cur != section:
            out.append("[" + section + "]")
        out.append(line)
    return "\n".join(out) + "\n"


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class Dimensions(TempDirTest):
    def validate(self, text, name="j.ini"):
        return run(["validate", write(self.path(name), text)])

    def assert_refused(self, r, path, key, written, allowed):
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        err = r.stderr
        self.assertIn(path, err)
        self.assertIn(key, err)
        self.assertIn("'" + written + "'", err)
        listed = err.split("units allowed: ")[1].split(" (or a plain number")[0].split(", ")
        for u in allowed:
            self.assertIn(u, listed)

    def test_every_mismatch_of_the_issue_is_exit_2(self):
        cases = [
            ("model", "l0 = 100 deg", "model.l0", "deg", ["m", "cm", "mm"]),
            ("analysis", "xdot = 3 deg", "analysis.xdot", "deg", ["m/s", "km/h"]),
            ("model", "mass = 80 m", "model.mass", "m", ["kg", "g"]),
            ("model", "theta_td = 1.9 m/s", "model.theta_td", "m/s", ["rad", "deg"]),
            # A ratio is not an angle (slip's gamma = k l0 / (M g)).
            ("model", "gamma = 20 deg", "model.gamma", "deg", ["1", "%"]),
            ("model", "g = 9.81 m/s", "model.g", "m/s", ["m/s^2"]),
            ("integrator", "t_max = 5 m", "integrator.t_max", "m", ["s", "ms"]),
        ]
        for section, line, key, unit, allowed in cases:
            p = self.path(key.replace(".", "_") + ".ini")
            r = self.validate(with_line(SLIP_JOB, section, line), p)
            self.assert_refused(r, p, key, unit, allowed)

    def test_grid_axes_and_overrides_are_checked_too(self):
        job = with_line(SLIP_JOB, "grid", "model.l0 = linspace(1, 2, 3) deg")
        p = self.path("grid.ini")
        r = self.validate(job, p)
        self.assert_refused(r, p, "grid.model.l0", "deg", ["m"])
        r = self.validate(with_line(SLIP_JOB, "grid", "analysis.xdot = 1, 2, 3 s"), "g2.ini")
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("analysis.xdot", r.stderr)
        ok = run(["validate", write(self.path("o.ini"), SLIP_JOB), "--set", "model.mass=80 s"])
        self.assertEqual(ok.returncode, 2)
        self.assertIn("model.mass", ok.stderr)
        self.assertIn("<command line>", ok.stderr)
        j = run(["validate", write(self.path("js.ini"),
                                   with_line(SLIP_JOB, "job", "snapshot_seconds = 2 m"))])
        self.assertEqual(j.returncode, 2)
        self.assertIn("job.snapshot_seconds", j.stderr)

    def test_conversions_of_the_right_dimension_are_unit_identities(self):
        base = self.validate(SLIP_JOB, "base.ini")
        self.assertEqual(base.returncode, 0, base.stderr)
        h = re.search(r"job hash (\w+)", base.stdout).group(1)
        for section, line in [("model", "l0 = 100 cm"), ("model", "l0 = 1000 mm"),
                              ("model", "mass = 80000 g"), ("analysis", "xdot = 300 cm/s")]:
            r = self.validate(with_line(SLIP_JOB, section, line), "c.ini")
            self.assertEqual(r.returncode, 0, line + ": " + r.stderr)
            self.assertIn("job hash " + h, r.stdout, line)

    def test_a_perturbation_is_in_the_unit_of_the_component_it_perturbs(self):
        # robustness' delta_start / delta_cap / threshold / resolution are in the unit of the
        # `perturb` component: degrees for the trunk angle phi, a length for the height y.
        job = textwrap.dedent("""\
            [job]
            name = rob
            analysis = robustness
            [model]
            include = {cfg}
            [analysis]
            y = 1
            phi = 90 deg
            xdot = 5
            phidot = 0
            perturb = {c}
            delta_start = {d}
            """)
        cfg = SOURCE_DIR + "/configs/tslip_human.ini"
        ok = self.validate(job.format(cfg=cfg, c="phi", d="5 deg"), "r1.ini")
        self.assertEqual(ok.returncode, 0, ok.stderr)
        ok = self.validate(job.format(cfg=cfg, c="y", d="5 cm"), "r2.ini")
        self.assertEqual(ok.returncode, 0, ok.stderr)
        p = self.path("r3.ini")
        bad = self.validate(job.format(cfg=cfg, c="y", d="5 deg"), p)
        self.assert_refused(bad, p, "analysis.delta_start", "deg", ["m", "cm"])
        self.assertIn("perturb component", bad.stderr)
        # Every paper job still loads (their degrees are right for phi).
        for name in ["tslip_fig3_phi.ini", "tslip_fig6_phi.ini", "tslip_fig8_phi.ini"]:
            r = run(["validate", SOURCE_DIR + "/jobs/" + name], cwd=SOURCE_DIR)
            self.assertEqual(r.returncode, 0, r.stderr)

    def test_inf_only_where_unlimited_is_documented(self):
        aslip = textwrap.dedent("""\
            [job]
            name = inf
            analysis = map
            [model]
            name = aslip
            gamma = 20
            l_act_max = inf
            v_act_max = inf m/s
            [analysis]
            y = 1.2
            xdot = 3
            """)
        r = self.validate(aslip, "aslip.ini")
        self.assertEqual(r.returncode, 0, r.stderr)
        r = self.validate(with_line(SLIP_JOB, "model", "mass = inf"), "minf.ini")
        self.assertEqual(r.returncode, 2)
        self.assertIn("model.mass", r.stderr)
        r = self.validate(with_line(SLIP_JOB, "analysis", "xdot = nan"), "nan.ini")
        self.assertEqual(r.returncode, 2)
        lst = run(["list", "aslip"]).stdout
        self.assertRegex(lst, r"l_act_max .*\(0, inf\] m")

    def test_negative_apex_height_is_refused_at_load(self):
        for y in ["-1e300", "-0.1", "-5 cm"]:
            r = self.validate(with_line(SLIP_JOB, "analysis", "y = " + y), "neg.ini")
            self.assertEqual(r.returncode, 2, y)
            self.assertIn("analysis.y", r.stderr)
            self.assertIn(">= 0", r.stderr.replace("[0, inf)", ">= 0"))
        r = self.validate(with_line(SLIP_JOB, "grid", "analysis.y = -1, 1.2"), "negaxis.ini")
        self.assertEqual(r.returncode, 2)
        self.assertIn("grid.analysis.y", r.stderr)
        # The trunk-SLIP's CoM height and the moving-mass body height are heights too.
        tslip = run(["list", "stability", "tslip"]).stdout
        self.assertRegex(tslip, r"(?m)^  y +m +default required +range \[0, inf\) m")
        mm = run(["list", "stability", "moving_mass"]).stdout
        self.assertRegex(mm, r"(?m)^  z_b +m +default required +range \[0, inf\) m")
        # A deflection is not a height: its sign means something (moving_mass y, delta).
        self.assertRegex(mm, r"(?m)^  delta +m +default required +range \(-inf, inf\) m")


if __name__ == "__main__":
    unittest.main()
