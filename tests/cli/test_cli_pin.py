"""Issue 15, "Fixed points that say what was solved": `pin` chooses which section components
the stability analysis holds at their [analysis] values (default: the model's neutral-direction
pin), the result file says which were pinned (/results/pinned, labelled by component), and a
pin the model's neutral direction does not allow is exit 2 naming the ones it does.

Expected values from the physics of the passive SLIP: its apex energy g y + xdot^2 / 2 is
conserved, so a fixed point is a one-parameter family; holding xdot = 5 m/s must give a fixed
point with xdot exactly 5 (the question asked), and holding that fixed point's height must
give back xdot = 5 (the same orbit, found from the other side). The trunk-SLIP's neutral
direction is its height (eq. 7 of Sharbafi et al.: w = e_y), so only y can be pinned; the
active SLIP has no neutral direction, so nothing can."""

import textwrap
import unittest

import h5py
import numpy as np

from hopstab_cli import SLIP_CONFIG, SOURCE_DIR, TempDirTest, binary_available, run, write

TSLIP_CONFIG = SOURCE_DIR + "/configs/tslip_human.ini"


# At a touch-down angle of 117.5 deg the slip of configs/slip_default.ini has a fixed point
# near 5 m/s at a height near 1.2 m (its stability smoke sweep), so Newton starts close.
SLIP_MODEL = "include = " + SLIP_CONFIG + "\ntheta_td = 117.5 deg"


def stability_job(extra, name="pin", model=SLIP_MODEL, state="y = 1.2\nxdot = 5"):
    return textwrap.dedent("""\
        [job]
        name = {name}
        analysis = stability
        [model]
        {model}
        [analysis]
        {state}
        """).format(name=name, model=model, state=state) + extra + "\n"


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class Pin(TempDirTest):
    def solve(self, extra, name, state="y = 1.2\nxdot = 5"):
        job = write(self.path(name + ".ini"), stability_job(extra, name=name, state=state))
        out = self.path(name + ".h5")
        r = run(["run", job, "-o", out, "-q", "-j", "1"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(out, "r") as f:
            res = f["results"]
            return {k: res[k][()] for k in res.keys()}, None

    def test_pin_xdot_answers_the_question_asked_and_is_stored(self):
        # The user's question: fixed points at 5 m/s. Pin xdot; the height is solved for.
        r, _ = self.solve("pin = xdot", "pin_xdot")
        self.assertEqual(int(r["status"]), 0)
        self.assertEqual(float(r["fp_xdot"]), 5.0)
        self.assertNotEqual(float(r["fp_y"]), 1.2)  # y was the guess, not the answer
        np.testing.assert_array_equal(r["pinned"].reshape(-1), [0.0, 1.0])  # y solved, xdot held
        y_star = float(r["fp_y"])
        # Same orbit from the other side: hold that height (the default pin), solve xdot.
        d, _ = self.solve("", "pin_default", state="y = %.17g\nxdot = 4.5" % y_star)
        self.assertEqual(int(d["status"]), 0)
        np.testing.assert_array_equal(d["pinned"].reshape(-1), [1.0, 0.0])
        self.assertEqual(float(d["fp_y"]), y_star)
        self.assertAlmostEqual(float(d["fp_xdot"]), 5.0, delta=1e-6)
        # The conserved energy per unit mass is the same (eq. of the passive SLIP).
        self.assertAlmostEqual(9.81 * y_star + 12.5,
                               9.81 * float(d["fp_y"]) + float(d["fp_xdot"]) ** 2 / 2, delta=1e-5)

    def test_pinned_is_stored_per_point_and_pin_can_be_an_axis(self):
        job = write(self.path("axis.ini"), stability_job("[grid]\nanalysis.pin = y, xdot",
                                                         name="axis"))
        out = self.path("axis.h5")
        r = run(["run", job, "-o", out, "-q", "-j", "1"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(out, "r") as f:
            p = f["results/pinned"][()]
            self.assertIn("analysis.pin", f["results/pinned"].attrs["doc"])
            self.assertEqual(p.shape, (2, 2))
            np.testing.assert_array_equal(p, [[1, 0], [0, 1]])
            self.assertEqual(f["results/fp_xdot"][1], 5.0)
            self.assertEqual(f["results/fp_y"][0], 1.2)

    def test_a_pin_the_neutral_direction_does_not_allow_is_exit_2(self):
        t = write(self.path("t.ini"), stability_job(
            "pin = phi", name="t", model="include = " + TSLIP_CONFIG,
            state="y = 1\nphi = 1.5707963267948966\nxdot = 5\nphidot = 0"))
        r = run(["validate", t])
        self.assertEqual(r.returncode, 2, r.stdout)
        self.assertIn("analysis.pin", r.stderr)
        self.assertIn("allowed: default, y", r.stderr)
        a = write(self.path("a.ini"), stability_job(
            "pin = y", name="a", model="name = aslip\ngamma = 20"))
        r = run(["validate", a])
        self.assertEqual(r.returncode, 2, r.stdout)
        self.assertIn("analysis.pin", r.stderr)
        self.assertIn("0 neutral directions", r.stderr)
        # At xdot = 0 the SLIP's energy gradient has no xdot part: xdot cannot fix the level.
        z = write(self.path("z.ini"), stability_job("pin = xdot", name="z",
                                                    state="y = 1.2\nxdot = 0"))
        r = run(["validate", z])
        self.assertEqual(r.returncode, 2, r.stdout)
        self.assertIn("allowed: default, y", r.stderr)
        w = write(self.path("w.ini"), stability_job("pin = nosuch", name="w"))
        r = run(["validate", w])
        self.assertEqual(r.returncode, 2)
        self.assertIn("one of {default, y, xdot}", r.stderr)


if __name__ == "__main__":
    unittest.main()
