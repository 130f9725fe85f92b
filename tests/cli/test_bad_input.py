"""Every bad-input case of issue 2, through the real `hopstab run` / `hopstab validate`.

Each case asserts: the exit code (2 for a bad job, 4 for the output conflicts), an error on
stderr that is one line naming the file, the key and what is allowed, and that the output
folder, which holds the result file of a valid earlier run, is untouched afterwards (same
files, same bytes, same modification times; nothing created).
"""

import os
import shutil
import subprocess
import tempfile
import unittest

from hopstab_cli import (BINARY, SLIP_MAP_JOB, TempDirTest, binary_available, run, snapshot,
                         write)


def edit(old, new, text=SLIP_MAP_JOB):
    assert old in text, old
    return text.replace(old, new, 1)


# name: (job text, extra args, exit code, key that must be named, regex of what is allowed)
CASES = {
    "unknown_section": (SLIP_MAP_JOB + "[solver]\nfoo = 1\n", [], 2, "solver",
                        r"allowed.*\[job\].*\[model\]"),
    "unknown_key": (edit("mass = 80\n", "mass = 80\nmasss = 3\n"), [], 2, "model.masss",
                    r"allowed keys:.*\bmass\b"),
    "unknown_job_key": (edit("analysis = map\n", "analysis = map\nthreads = 4\n"), [], 2,
                        "job.threads", r"allowed keys:.*\bname\b"),
    "missing_required_key": (edit("y = 1.2\n", ""), [], 2, "analysis.y", r"missing required"),
    "missing_analysis": (edit("analysis = map\n", ""), [], 2, "job.analysis",
                         r"missing required"),
    "missing_model_name": (edit("name = slip\n", ""), [], 2, "model.name", r"missing required"),
    "wrong_type": (edit("mass = 80\n", "mass = heavy\n"), [], 2, "model.mass",
                   r"not a number.*\(0, inf\) kg"),
    "wrong_type_integer": (edit("analysis = map\n", "analysis = map\nseed = 1.5\n"), [], 2,
                           "job.seed", r"integer"),
    "unknown_analysis": (edit("analysis = map\n", "analysis = mapp\n"), [], 2, "job.analysis",
                         r"one of .*\bmap\b.*\bstability\b|\bstability\b.*\bmap\b"),
    "negative_mass": (edit("mass = 80\n", "mass = -80\n"), [], 2, "model.mass",
                      r"\(0, inf\)"),
    "gamma_zero": (edit("gamma = 20\n", "gamma = 0\n"), [], 2, "model.gamma", r"\(0, inf\)"),
    "gamma_negative": (edit("gamma = 20\n", "gamma = -5\n"), [], 2, "model.gamma",
                       r"\(0, inf\)"),
    "theta_td_zero": (edit("theta_td = 110 deg\n", "theta_td = 0 deg\n"), [], 2,
                      "model.theta_td", r"\(0, (180\)|3\.14159\d*\) rad)"),
    "theta_td_180": (edit("theta_td = 110 deg\n", "theta_td = 180 deg\n"), [], 2,
                     "model.theta_td", r"\(0, (180\)|3\.14159\d*\) rad)"),
    "theta_td_190": (edit("theta_td = 110 deg\n", "theta_td = 190 deg\n"), [], 2,
                     "model.theta_td", r"\(0, (180\)|3\.14159\d*\) rad)"),
    "theta_td_axis_out_of_range": (edit("linspace(100, 120, 3) deg", "linspace(100, 190, 3) deg"),
                                   [], 2, "theta_td", r"\(0, (180\)|3\.14159\d*\) rad)"),
    "tolerance_zero": (SLIP_MAP_JOB + "[integrator]\nrtol = 0\n", [], 2, "integrator.rtol",
                       r"\(0, 1\)"),
    "tolerance_negative": (SLIP_MAP_JOB + "[integrator]\natol = -1e-9\n", [], 2,
                           "integrator.atol", r"\(0, inf\)"),
    "linspace_two_args": (edit("linspace(100, 120, 3) deg", "linspace(100, 120) deg"), [], 2,
                          "theta_td", r"linspace\(a, b, n\)"),
    "linspace_unclosed": (edit("linspace(100, 120, 3) deg", "linspace(100, 120, 3 deg"), [], 2,
                          "theta_td", r"missing '\)'"),
    "linspace_fractional_n": (edit("linspace(100, 120, 3) deg", "linspace(100, 120, 2.5) deg"),
                              [], 2, "theta_td", r"n must be an integer >= 1"),
    "linspace_not_a_number": (edit("linspace(100, 120, 3) deg", "linspace(100, abc, 3) deg"),
                              [], 2, "theta_td", r"number"),
    "empty_grid_linspace_0": (edit("linspace(100, 120, 3) deg", "linspace(100, 120, 0) deg"),
                              [], 2, "theta_td", r">= 1|empty"),
    "empty_grid_list": (edit("analysis.xdot = 1, 2, 3\n", "analysis.xdot =\n"), [], 2,
                        "xdot", r"empty"),
    "grid_over_cap": (edit("analysis = map\n", "analysis = map\nmax_points = 5\n"), [], 2,
                      "max_points", r"9 points.*5"),
    "include_missing": (edit("name = slip\n", "name = slip\ninclude = no_such_config.ini\n"), [],
                        2, "model.include", r"not found"),
    "include_itself": (edit("name = slip\n", "name = slip\ninclude = job.ini\n"), [], 2,
                       "model.include", r"includes itself"),
    "duplicate_key": (edit("mass = 80\n", "mass = 80\nmass = 81\n"), [], 2, "model.mass",
                      r"duplicate"),
    "non_finite_nan": (edit("mass = 80\n", "mass = nan\n"), [], 2, "model.mass",
                       r"finite.*\(0, inf\) kg"),
    "non_finite_inf": (edit("gamma = 20\n", "gamma = inf\n"), [], 2, "model.gamma",
                       r"finite"),
    "non_finite_overflow": (edit("y = 1.2\n", "y = 1e999\n"), [], 2, "analysis.y", r"finite"),
    "non_finite_axis": (edit("analysis.xdot = 1, 2, 3\n", "analysis.xdot = 1, nan, 3\n"), [], 2,
                        "xdot", r"finite"),
    "not_ini_binary": ("\x89PNG\r\n\x1a\n\x00\x00garbage", [], 2, None, r"not .*INI"),
    "not_ini_text": ("hello world, this is not a job file\njust prose\n", [], 2, None,
                     r"not .*INI.*\[section\]"),
    "not_ini_json": ('{"job": {"analysis": "map"}}\n', [], 2, None, r"not .*INI"),
    "set_unknown_key": (SLIP_MAP_JOB, ["--set", "model.foo=1"], 2, "model.foo",
                        r"allowed keys:.*\bmass\b"),
    "set_out_of_range": (SLIP_MAP_JOB, ["--set", "model.mass=-1"], 2, "model.mass",
                         r"\(0, inf\)"),
}


@unittest.skipUnless(binary_available(), "hopstab binary not built: " + BINARY)
class BadInputTest(TempDirTest):
    """One test per bad-input case (generated below from CASES)."""

    @classmethod
    def setUpClass(cls):
        # One valid result file, copied into each test's output folder.
        cls._ref = tempfile.TemporaryDirectory(prefix="hopstab-cli-ref-")
        job = write(os.path.join(cls._ref.name, "job.ini"), SLIP_MAP_JOB)
        r = run(["run", job, "--threads", "2", "--quiet", "--output",
                 os.path.join(cls._ref.name, "out", "out.h5")])
        assert r.returncode == 0, r.stderr
        cls.ref_out = os.path.join(cls._ref.name, "out")

    @classmethod
    def tearDownClass(cls):
        cls._ref.cleanup()

    def setUp(self):
        super().setUp()
        self.out_dir = self.path("out")
        shutil.copytree(self.ref_out, self.out_dir)
        self.output = os.path.join(self.out_dir, "out.h5")
        self.before = snapshot(self.out_dir)

    def assert_one_line_error(self, r, code, files, key, allowed):
        err = r.stderr.strip()
        self.assertEqual(r.returncode, code,
                         "exit code %d, expected %d; stderr: %s" % (r.returncode, code, err))
        lines = err.splitlines()
        self.assertEqual(len(lines), 1, "stderr is not one line:\n" + err)
        line = lines[0]
        self.assertTrue(any(f in line for f in files), "error names none of %s: %s" % (files, line))
        if key:
            self.assertIn(key, line, "error does not name the key")
        if allowed:
            self.assertRegex(line, allowed, "error does not say what is allowed")

    def assert_untouched(self, ignore_lock=False):
        """The output folder is as before. With `ignore_lock`, the content of OUT.h5.lock may
        change: a run that reached the output records its pid there before it refuses."""
        def strip(snap):
            return {k: (v if not (ignore_lock and k.endswith(".lock")) else None)
                    for k, v in snap.items()}
        self.assertEqual(strip(snapshot(self.out_dir)), strip(self.before),
                         "the output folder changed (file rewritten, touched or created)")

    def check_case(self, text, extra, code, key, allowed, binary_text=False):
        job = self.path("job.ini")
        with open(job, "w", encoding="latin-1" if binary_text else "utf-8") as f:
            f.write(text)
        r = run(["run", job, "--threads", "2", "--quiet", "--output", self.output] + extra)
        # An override's error names the command line instead of the job file.
        files = [job, "<command line>"] if "--set" in extra else [job]
        self.assert_one_line_error(r, code, files, key, allowed)
        self.assert_untouched()
        # `validate` rejects it in the same way (it writes nothing anyway).
        v = run(["validate", job] + [a for a in extra if a != "--quiet"])
        self.assert_one_line_error(v, code, files, key, allowed)

    # ---- the output conflicts and an unwritable output ----

    def test_output_holds_different_job(self):
        job = write(self.path("job.ini"),
                    edit("y = 1.2\n", "y = 1.3\n", edit("gamma = 20\n", "gamma = 25\n")))
        r = run(["run", job, "--threads", "2", "--quiet", "--output", self.output])
        err = r.stderr.strip()
        self.assertEqual(r.returncode, 4, err)
        lines = err.splitlines()
        # The first line is the error; the differing keys may follow on indented lines.
        self.assertIn(self.output, lines[0])
        self.assertRegex(lines[0], r"different job")
        self.assertTrue(all(l.startswith((" ", "\t")) for l in lines[1:]),
                        "stderr has more than one unindented line:\n" + err)
        for k in ("model.gamma", "analysis.y"):
            self.assertIn(k, err, "differing key %s not listed" % k)
        self.assertNotIn("model.mass", err, "a key that does not differ is listed")
        self.assert_untouched(ignore_lock=True)
        # The same refusal for an override on the command line.
        job0 = write(self.path("job0.ini"), SLIP_MAP_JOB)
        r = run(["run", job0, "--quiet", "--output", self.output, "--set", "model.gamma=30"])
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertIn("model.gamma", r.stderr)
        self.assert_untouched(ignore_lock=True)

    def test_output_is_not_a_result_file(self):
        os.remove(self.output)
        write(self.output, "precious text, not HDF5\n")
        self.before = snapshot(self.out_dir)
        job = write(self.path("job.ini"), SLIP_MAP_JOB)
        r = run(["run", job, "--quiet", "--output", self.output])
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn(self.output, r.stderr)
        self.assert_untouched(ignore_lock=True)

    def _unwritable(self, output, expect_key=True):
        job = write(self.path("job.ini"), SLIP_MAP_JOB)
        r = run(["run", job, "--quiet", "--output", output])
        # Issue 2: "output directory not writable" is one of "the two output conflicts at the
        # end" of the list, exit code 4.
        self.assert_one_line_error(r, 4, [job, output, os.path.dirname(output)],
                                   "output" if expect_key else None, r"not writable")
        self.assertFalse(os.path.exists(output))

    def test_output_parent_is_a_regular_file(self):
        notdir = write(self.path("not_a_folder"), "x\n")
        self._unwritable(os.path.join(notdir, "out.h5"))
        self._unwritable(os.path.join(notdir, "sub", "out.h5"))
        with open(notdir) as f:
            self.assertEqual(f.read(), "x\n")
        self.assert_untouched()

    def test_output_dir_read_only_mount(self):
        mnt = self.path("ro")
        os.mkdir(mnt)
        m = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=1m", "tmpfs", mnt],
                           capture_output=True, text=True)
        if m.returncode != 0:
            self.skipTest("cannot mount a read-only tmpfs here: " + m.stderr.strip())
        try:
            self._unwritable(os.path.join(mnt, "out.h5"))
        finally:
            subprocess.run(["umount", mnt], check=False)

    def test_output_dir_proc(self):
        # /proc passes access(W_OK) for root but refuses to create files.
        if not os.path.isdir("/proc/self"):
            self.skipTest("no /proc")
        self._unwritable("/proc/hopstab_out.h5")


def _make(name, case):
    text, extra, code, key, allowed = case

    def test(self):
        self.check_case(text, extra, code, key, allowed, binary_text="\x00" in text)
    test.__name__ = "test_" + name
    test.__doc__ = "bad input: " + name
    return test


for _n, _c in CASES.items():
    setattr(BadInputTest, "test_" + _n, _make(_n, _c))

if __name__ == "__main__":
    unittest.main()
