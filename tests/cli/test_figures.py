"""Every figure module renders from a smoke result (scripts/figlib/*.py): a non-empty image with
the axis labels the figure must show (written units: deg, not rad; enumerated axes by choice
name). The generic drawing is checked per grid shape: lines (1-D trunk-SLIP stability, which
the paper module cannot draw), heat map with failures by reason, small multiples with one
colour scale, scatter (never lines) for random grids, shard files ("not in this shard"), the
lambda scale (logarithmic, symmetric about 1). A missing or foreign file gives one line on
stderr and exit 2, not a traceback.

The expected reason counts are read from the file's status dataset (what the legend must
report), the expected units from the job text (what the user wrote)."""

import importlib.util
import os
import subprocess
import sys
import textwrap
import unittest

import h5py
import numpy as np

from hopstab_cli import SLIP_CONFIG, SOURCE_DIR, TempDirTest, binary_available, run, write

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.image as mimage  # noqa: E402
from matplotlib.collections import QuadMesh  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

SCRIPTS = os.path.join(SOURCE_DIR, "scripts")
FIGLIB = os.path.join(SCRIPTS, "figlib")
FIGURES = os.path.join(SCRIPTS, "figures.py")
sys.path.insert(0, FIGLIB)
sys.path.insert(0, SCRIPTS)
SMOKE = ["aslip_error", "aslip_feasibility", "aslip_map", "control_convergence",
         "control_foothold", "control_recovery", "moving_mass_stability", "moving_mass_trajopt",
         "sea_leg_adaptation", "slip_map", "slip_random", "slip_stability", "tslip_response",
         "tslip_robustness", "tslip_stability", "tslip_vpp_control"]


def load(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(FIGLIB, name + ".py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class Captured:
    """Records what each saved figure shows: axis labels, titles, legend and tick texts,
    the norms of its colour meshes and its data lines."""

    def __init__(self):
        self.figs = []

    def __enter__(self):
        self._orig = Figure.savefig
        cap = self

        def savefig(fig, *a, **kw):
            info = dict(xlabels=[], ylabels=[], titles=[], texts=[], norms=[], lines=[])
            for ax in fig.axes:
                info["xlabels"].append(ax.get_xlabel())
                info["ylabels"].append(ax.get_ylabel())
                info["titles"].append(ax.get_title())
                info["texts"] += [t.get_text() for t in ax.get_xticklabels() + ax.get_yticklabels()]
                for c in ax.collections:
                    if isinstance(c, QuadMesh) and not hasattr(ax, "_colorbar"):
                        info["norms"].append(c.norm)
                info["lines"] += [ln for ln in ax.get_lines()]
            for lg in fig.legends:
                info["texts"] += [t.get_text() for t in lg.get_texts()]
            if fig._suptitle is not None:
                info["titles"].append(fig._suptitle.get_text())
            cap.figs.append(info)
            return cap._orig(fig, *a, **kw)

        Figure.savefig = savefig
        return self

    def __exit__(self, *exc):
        Figure.savefig = self._orig

    @property
    def last(self):
        return self.figs[-1]


# Moved to /timings by to_xarray_layout (CPU and wall times; newton_iterations only to have one
# in the stability files).
RUN_DEPENDENT = {"cpu_time", "mean_cpu_time", "time_approx", "time_numerical", "speed_ratio",
                 "newton_iterations"}


def to_xarray_layout(src, dst):
    """A copy of a result file in the layout of docs/CONTRACTS.md: every dimension also has a
    scale inside /results (grid axes: their values, no key; trailing dims: 0..n-1), a
    run-dependent field under /timings, and every field of a failed point NaN."""
    import shutil
    shutil.copy(src, dst)
    with h5py.File(dst, "r+") as f:
        r = f["results"]
        if any(isinstance(r[n], h5py.Dataset) and h5py.h5ds.is_scale(r[n].id) for n in r):
            return  # hopstab already writes this layout (the copy is the file itself)
        st = r["status"][()]
        fields = [n for n in r if n != "status"]
        grid = [n for n in f["grid"] if n != "index"]
        scales = {}
        for n in grid:
            r.create_dataset(n, data=f["grid"][n][()])
            r[n].make_scale(n)
            scales[n] = r[n]
        for n in fields:
            d = r[n]
            a = d[()]
            a[st != 0] = np.nan
            d[...] = a
            for k, g in enumerate(grid[: st.ndim] if f.attrs["grid_mode"] == b"cartesian" or
                                  f.attrs["grid_mode"] == "cartesian" else []):
                d.dims[k].attach_scale(scales[g])
            for k in range(st.ndim, d.ndim):
                sn = f"{n}_dim{k}"
                r.create_dataset(sn, data=np.arange(d.shape[k], dtype=float))
                r[sn].make_scale(sn)
                d.dims[k].attach_scale(r[sn])
        moved = [n for n in fields if n in RUN_DEPENDENT]
        if moved:
            f.create_group("timings")
        for n in moved:
            f.move(f"results/{n}", f"timings/{n}")


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class FigureModulesTest(TempDirTest):
    @classmethod
    def setUpClass(cls):
        import tempfile
        cls._res = tempfile.TemporaryDirectory(prefix="hopstab-fig-")
        cls.res = cls._res.name
        for n in SMOKE:
            r = run(["run", os.path.join(SOURCE_DIR, "jobs", "smoke", n + ".ini"), "--threads", "2",
                     "--quiet", "--output", os.path.join(cls.res, n + ".h5")], cwd=SOURCE_DIR,
                    timeout=300)
            assert r.returncode == 0, (n, r.stderr)

    @classmethod
    def tearDownClass(cls):
        cls._res.cleanup()

    def h5(self, n):
        return os.path.join(self.res, n + ".h5")

    def render(self, module, smoke, **kw):
        """Draws `smoke` with figlib/`module`; returns what the figure showed."""
        mod = load(module)
        out = self.path(f"{module}_{smoke}.png")
        with h5py.File(kw.pop("path", None) or self.h5(smoke), "r") as f, Captured() as cap:
            if hasattr(mod, "fits") and module != "generic":
                self.assertIs(mod.fits(f), True, f"{module}.fits refuses {smoke}")
            mod.draw(f, out, **kw)
        self.assertNonEmptyImage(out)
        return cap.last

    def assertNonEmptyImage(self, png):
        self.assertTrue(os.path.getsize(png) > 5000, png)
        img = mimage.imread(png)
        self.assertGreater(min(img.shape[:2]), 200)
        self.assertGreater(float(np.std(img[..., :3])), 0.02, f"{png} is blank")

    def assertShows(self, info, *labels):
        shown = " | ".join(info["xlabels"] + info["ylabels"] + info["titles"] + info["texts"])
        for lab in labels:
            self.assertIn(lab, shown)

    # ---- the paper modules -----------------------------------------------------------------
    def test_map_aslip(self):
        self.assertShows(self.render("map_aslip", "aslip_map"), "l_c1", "l_c2")

    def test_aslip_error(self):
        self.assertShows(self.render("aslip_error", "aslip_error"), "PE_x [%]", "gamma")

    def test_aslip_feasibility(self):
        self.assertShows(self.render("aslip_feasibility", "aslip_feasibility"), "xdot", "y")

    def test_convergence(self):
        self.assertShows(self.render("convergence", "control_convergence"), "J [%]")

    def test_foothold(self):
        self.assertShows(self.render("foothold", "control_foothold"), "horizon N",
                         "mean foothold error [cm]")

    def test_recovery(self):
        self.assertShows(self.render("recovery", "control_recovery"), "steps to recover")

    def test_response(self):
        # phi is written in deg in the job, and drawn in deg.
        self.assertShows(self.render("response", "tslip_response"), "[deg]")

    def test_robustness(self):
        # perturb = xdot: the tolerated perturbation is a speed.
        self.assertShows(self.render("robustness", "tslip_robustness"),
                         "largest tolerated perturbation [m/s]", "mu")

    def test_stability_tslip(self):
        info = self.render("stability_tslip", "tslip_stability")
        self.assertShows(info, "r_VPP [m]", "k~ = 10", "k~ = 20")

    def test_trajopt(self):
        self.render("trajopt", "moving_mass_trajopt")

    def test_trajopt_stability(self):
        self.assertShows(self.render("trajopt_stability", "moving_mass_stability"), "lambda")

    def test_sea_leg_adaptation_fig5(self):
        # the smoke grid (phases two / three): the foot point per adaptation iteration
        self.assertShows(self.render("sea_leg_adaptation", "sea_leg_adaptation"),
                         "horizontal foot motion [mm]", "phases = two", "phases = three")

    def test_sea_leg_adaptation_fig6_fig7_fig8(self):
        """The grids of jobs/sea_leg_fig6/7/8.ini, shortened: each draws its paper figure."""
        cfg = os.path.join(SOURCE_DIR, "configs", "sea_leg.ini")
        cases = (("model.update_k = 0.3, 0.9\nmodel.mu = 0.4, 0.8", "n_trace = 1",
                  ["update factor k", "largest slip speed while adapting [m/s]"]),
                 ("model.omega_knee = 4, 6", "n_trace = 60",
                  ["hip motor angle [deg]", "(a) foot point, last recorded jump"]),
                 ("model.start_clearance = 0.05, 0.1", "n_trace = 200",
                  ["knee angle gamma_K [deg]", "knee rate [deg/s]"]))
        for n, (grid, trace, labels) in enumerate(cases):
            job = self.path(f"sea{n}.ini")
            write(job, f"[job]\nname = sea{n}\nanalysis = sea_leg_adaptation\n[model]\n"
                       f"include = {cfg}\nhip_d = 1.0\nphases = two\nadapt_jumps = 0\n"
                       f"[grid]\n{grid}\n[analysis]\nn_jumps = 3\n{trace}\n")
            out = self.path(f"sea{n}.h5")
            r = run(["run", job, "--threads", "2", "--quiet", "--output", out], cwd=SOURCE_DIR,
                    timeout=300)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertShows(self.render("sea_leg_adaptation", f"sea{n}", path=out), *labels)

    def test_vpp_control(self):
        self.assertShows(self.render("vpp_control", "tslip_vpp_control"), "r_vpp [m]")

    # ---- the generic drawing ---------------------------------------------------------------
    def test_generic_heat_map_units_and_failures(self):
        info = self.render("generic", "slip_map")
        self.assertShows(info, "theta_td [deg]", "xdot [m/s]", "next_y [m]")
        with h5py.File(self.h5("slip_map"), "r") as f:
            st = f["results/status"][()]
            names = dict(zip(f["results/status"].attrs["reason_codes"],
                             [s.decode() if isinstance(s, bytes) else s
                              for s in f["results/status"].attrs["reason_names"]]))
        for code in np.unique(st[st > 0]):
            self.assertShows(info, f"failed: {names[code]} ({int((st == code).sum())})")
        # The job wrote theta_td in deg: no radian value anywhere in the titles.
        self.assertNotIn("theta_td=1.9", " ".join(info["titles"]))

    def test_generic_lambda_scale_diverges_about_one(self):
        info = self.render("generic", "slip_stability")
        with h5py.File(self.h5("slip_stability"), "r") as f:
            st = f["results/status"][()]
            lam = f["results/lambda_max"][()][st == 0]
        self.assertTrue((lam < 1).any() and (lam > 1).any())  # the smoke grid has both
        norms = [n for n in info["norms"] if getattr(n, "lambda_scale", False)]
        self.assertTrue(norms, "lambda_max not on the lambda scale")
        for n in norms:
            self.assertAlmostEqual(float(n(1.0)), 0.5, places=9)  # lambda = 1: the middle colour
            # Every stable point on the lower (blue) half, every unstable one on the upper,
            # and the most stable one at the end of the scale (a linear 0..max scale would
            # squeeze the stable region into a few shades).
            self.assertTrue(np.all(np.asarray(n(lam[lam < 1])) < 0.5))
            self.assertTrue(np.all(np.asarray(n(lam[lam > 1])) > 0.5))
            self.assertAlmostEqual(float(n(lam.min())), 0.0, places=6)

    def test_generic_small_multiples_share_one_scale(self):
        info = self.render("generic", "tslip_stability")
        self.assertShows(info, "k_tilde = 10", "k_tilde = 20", "r_vpp [m]")
        data = [n for n in info["norms"] if getattr(n, "lambda_scale", False)]
        self.assertEqual(len(data), 2)  # one lambda panel per k_tilde
        self.assertEqual(len({(n.vmin, n.vmax) for n in data}), 1)
        with h5py.File(self.h5("tslip_stability"), "r") as f:
            lam = f["results/lambda_max"][()][f["results/status"][()] == 0]
        # One scale over both panels: it spans the data of both.
        self.assertLessEqual(data[0].vmin, lam.min())
        self.assertGreaterEqual(data[0].vmax, min(lam.max(), 1e3))

    def test_generic_random_grid_is_scatter(self):
        info = self.render("generic", "slip_random")
        self.assertShows(info, "theta_td [deg]", "xdot [m/s]")
        for ln in info["lines"]:  # markers only: no line through samples
            self.assertTrue(ln.get_linestyle() in ("None", "", " ") or len(ln.get_xdata()) <= 1)

    def test_one_axis_tslip_stability_draws_lines(self):
        job = textwrap.dedent("""\
            [job]
            name = fig_tslip_1d
            analysis = stability
            [model]
            name = tslip
            include = {cfg}
            r_vpp = 0.08 m
            [grid]
            model.mu = 0.45, 0.5, 0.55
            [analysis]
            y = 1.125 m
            phi = 90 deg
            xdot = 0
            phidot = 0
            """).format(cfg=os.path.join(SOURCE_DIR, "configs", "tslip_human.ini"))
        p = write(self.path("t1.ini"), job)
        out = self.path("t1.h5")
        r = run(["run", p, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        r = subprocess.run([sys.executable, FIGURES, out, "-o", self.path("t1.png")],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("generic", r.stdout)
        self.assertNonEmptyImage(self.path("t1.png"))
        with h5py.File(out, "r") as f, Captured() as cap:
            load("generic").draw(f, self.path("t1b.png"))
        self.assertShows(cap.last, "mu", "lambda_max", "r_vpp=0.08 m")

    def test_titles_never_show_newtons_guess_as_the_result(self):
        # Issue 15: "which touch-down angles are stable at 5 m/s" with xdot = 5 as a guess finds
        # fixed points at other speeds; the title must not read "xdot=5" as the job's value.
        for pin, held, guessed in (("default", "y=1.2 m (held)", "xdot=5 m/s"),
                                   ("xdot", "xdot=5 m/s (held)", "y=1.2 m")):
            with self.subTest(pin=pin):
                job = textwrap.dedent("""\
                    [job]
                    name = fig_guess
                    analysis = stability
                    [model]
                    include = {cfg}
                    [grid]
                    model.theta_td = 110, 115, 120 deg
                    [analysis]
                    y = 1.2 m
                    xdot = 5 m/s
                    pin = {pin}
                    """).format(cfg=SLIP_CONFIG, pin=pin)
                p = write(self.path(f"g_{pin}.ini"), job)
                out = self.path(f"g_{pin}.h5")
                r = run(["run", p, "--quiet", "--output", out])
                self.assertEqual(r.returncode, 0, r.stderr)
                with h5py.File(out, "r") as f, Captured() as cap:
                    load("generic").draw(f, self.path(f"g_{pin}.png"))
                title = " ".join(cap.last["titles"]).replace("\n", " ")
                self.assertIn(held, title)
                head, _, guess = title.partition("Newton's initial guess:")
                self.assertIn(guessed, guess)
                self.assertNotIn(guessed + ",", head + ",")

    def test_enumerated_axis_by_name(self):
        job = textwrap.dedent("""\
            [job]
            name = fig_enum
            analysis = map
            [model]
            include = {cfg}
            [grid]
            model.l_c2 = linspace(-0.04, 0.04, 5) m
            model.stance = numerical, approximate
            [analysis]
            y = 1.4
            xdot = 2.0
            """).format(cfg=os.path.join(SOURCE_DIR, "configs", "aslip_fig5.ini"))
        out = self.path("e.h5")
        r = run(["run", write(self.path("e.ini"), job), "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        info = self.render("generic", "e", path=out)
        self.assertShows(info, "numerical", "approximate", "l_c2 [m]")

    def test_shard_draws_other_points_as_not_in_shard(self):
        out = self.path("s.h5")
        r = run(["run", os.path.join(SOURCE_DIR, "jobs", "smoke", "slip_stability.ini"),
                 "--quiet", "--shard", "1/2", "--output", out], cwd=SOURCE_DIR)
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(out, "r") as f:
            n_other = int((f["results/status"][()] == -2).sum())
        self.assertGreater(n_other, 0)
        r = subprocess.run([sys.executable, FIGURES, out, "-o", self.path("s.png")],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        info = self.render("generic", "s", path=out)
        self.assertShows(info, f"not in this shard ({n_other})")
        self.assertFalse(any("failed: not_in_shard" in t for t in info["texts"]))

    def test_xarray_layout_draws_the_same(self):
        for module, smoke, labels in (("generic", "slip_stability", ["theta_td [deg]", "gamma"]),
                                      ("generic", "slip_map", ["next_y [m]"]),
                                      ("stability_tslip", "tslip_stability", ["r_VPP [m]"]),
                                      ("robustness", "tslip_robustness", ["mu"]),
                                      ("response", "tslip_response", ["[deg]"]),
                                      ("vpp_control", "tslip_vpp_control", ["r_vpp [m]"]),
                                      ("foothold", "control_foothold", ["horizon N"]),
                                      ("aslip_error", "aslip_error", ["PE_x [%]"])):
            new = self.path(smoke + "_x.h5")
            to_xarray_layout(self.h5(smoke), new)
            old_info = self.render(module, smoke)
            info = self.render(module, smoke + "_x", path=new)
            self.assertShows(info, *labels)
            self.assertEqual(info["xlabels"], old_info["xlabels"], (module, smoke))
            self.assertEqual(info["ylabels"], old_info["ylabels"], (module, smoke))
            with h5py.File(new, "r") as f:
                self.assertNotIn("theta_td", [fl[3] for fl in load("generic").choose_fields(f)])

    def test_missing_and_foreign_files_one_line_exit_2(self):
        foreign = write(self.path("foreign.h5"), "not hdf5\n")
        with h5py.File(self.path("other.h5"), "w") as f:
            f.attrs["format"] = "something-else"
        for p in (self.path("missing.h5"), foreign, self.path("other.h5"), self.dir):
            r = subprocess.run([sys.executable, FIGURES, p], capture_output=True, text=True,
                               timeout=60)
            self.assertEqual(r.returncode, 2, (p, r.stderr))
            self.assertNotIn("Traceback", r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertIn(p, r.stderr)


if __name__ == "__main__":
    unittest.main()
