"""Issue 15, "Discover": every subcommand answers --help and `hopstab help CMD` (the same
text, from the option descriptions the parser uses) with the usual short flags; `hopstab list
NAME` prints every key an analysis, model or controller accepts; the compatibility table's
columns line up; docs/JOBFILE.md is what `hopstab list --markdown` prints (generated, current);
`hopstab validate JOB --print` prints the resolved job, which loads to the same job.

Expected values come from the job files written here and from the issue's list of keys (the
stability keys a user needs: the initial state y, xdot, the Newton options, pin)."""

import os
import re
import unittest

import h5py

from hopstab_cli import SLIP_CONFIG, SOURCE_DIR, TempDirTest, binary_available, run, write

COMMANDS = ["run", "validate", "inspect", "status", "export", "merge", "list"]


def hash_of(validate_stdout):
    m = re.search(r"job hash ([0-9a-f]{16})", validate_stdout)
    return m.group(1) if m else None


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class Help(TempDirTest):
    def test_every_command_answers_help_both_ways(self):
        top = run(["help"])
        self.assertEqual(top.returncode, 0, top.stderr)
        for cmd in COMMANDS:
            self.assertIn("  " + cmd + " ", top.stdout, cmd)
            a = run([cmd, "--help"])
            b = run(["help", cmd])
            c = run([cmd, "-h"])
            self.assertEqual(a.returncode, 0, cmd + ": " + a.stderr)
            self.assertEqual(b.returncode, 0, cmd + ": " + b.stderr)
            self.assertEqual(a.stdout, b.stdout, cmd)
            self.assertEqual(a.stdout, c.stdout, cmd)
            self.assertTrue(a.stdout.startswith("usage: hopstab " + cmd + " "), a.stdout)

    def test_run_help_lists_the_options_the_parser_takes_with_short_flags(self):
        h = run(["run", "--help"]).stdout
        for flag in ["-j [ --threads ]", "-o [ --output ]", "-q [ --quiet ]", "--set",
                     "--dry-run", "--restart", "--retry-failed", "--shard"]:
            self.assertIn(flag, h)
        # Every long option the help names is accepted by the parser (not "unrecognised").
        job = write(self.path("j.ini"), "[job]\nname = h\nanalysis = map\n[model]\ninclude = "
                    + SLIP_CONFIG + "\n[analysis]\ny = 1.2\nxdot = 3\n")
        out = self.path("h.h5")
        r = run(["run", job, "-j", "1", "-o", out, "-q"], cwd=self.dir)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(out))
        self.assertEqual(run(["help", "nosuchcommand"]).returncode, 2)
        bad = run(["run", job, "--no-such-flag"])
        self.assertEqual(bad.returncode, 2)
        self.assertIn("hopstab help run", bad.stderr)

    def test_export_help_names_formats(self):
        self.assertIn("--format", run(["export", "--help"]).stdout)
        self.assertIn("-o [ --output ]", run(["export", "--help"]).stdout)


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class ListKeys(TempDirTest):
    def keys_of(self, text, header_start):
        """Keys of the block that starts at the line beginning with header_start."""
        lines = text.splitlines()
        i = next(k for k, l in enumerate(lines) if l.startswith(header_start))
        keys = []
        for l in lines[i + 1:]:
            if not l.startswith("  "):
                break
            keys.append(l.split()[0])
        return keys

    def test_list_stability_prints_every_accepted_key(self):
        r = run(["list", "stability"])
        self.assertEqual(r.returncode, 0, r.stderr)
        keys = self.keys_of(r.stdout, "[analysis] keys with model slip")
        for k in ["y", "xdot", "pin", "newton_tol", "newton_max_iter", "fd_step",
                  "stability_margin"]:
            self.assertIn(k, keys)
        self.assertIn("rtol", self.keys_of(r.stdout, "[integrator] keys"))
        self.assertIn("max_points", self.keys_of(r.stdout, "[job] keys"))
        # Every model the analysis works with has its block (stability: all four).
        for m in ["slip", "tslip", "aslip", "moving_mass"]:
            self.assertIn("[analysis] keys with model " + m, r.stdout)
        # Each key row says unit, default and range.
        row = next(l for l in r.stdout.splitlines() if l.split()[:1] == ["newton_max_iter"])
        self.assertIn("default", row)
        self.assertIn("range [1, 1000] integer", row)
        # And every key listed is one the job parser accepts (a typo's error names the same).
        job = write(self.path("s.ini"), "[job]\nanalysis = stability\n[model]\ninclude = "
                    + SLIP_CONFIG + "\n[analysis]\ny = 1.2\nxdot = 3\nnewton_tol = 1e-9\n"
                    "pin = y\nbogus = 1\n")
        bad = run(["validate", job])
        self.assertEqual(bad.returncode, 2)
        allowed = bad.stderr.split("allowed keys:")[1].strip().split(", ")
        self.assertEqual(sorted(allowed), sorted(keys))

    def test_list_one_model_of_an_analysis_a_model_and_a_controller(self):
        r = run(["list", "stability", "tslip"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("[analysis] keys with model tslip", r.stdout)
        self.assertNotIn("[analysis] keys with model slip", r.stdout)
        self.assertIn("phidot", self.keys_of(r.stdout, "[analysis] keys with model tslip"))
        m = run(["list", "aslip"])
        self.assertEqual(m.returncode, 0, m.stderr)
        mk = self.keys_of(m.stdout, "[model] keys")
        for k in ["mass", "l0", "l_act_max", "stance"]:
            self.assertIn(k, mk)
        self.assertIn("aslip_error", m.stdout.split("analyses:")[1].splitlines()[0])
        c = run(["list", "vpp_lqr"])
        self.assertEqual(c.returncode, 0, c.stderr)
        self.assertIn("[analysis] keys it adds with model tslip", c.stdout)
        self.assertNotIn("with model slip", c.stdout)
        self.assertEqual(run(["list", "nosuch"]).returncode, 2)
        self.assertEqual(run(["list", "vpp_control", "slip"]).returncode, 2)

    def test_compatibility_columns_line_up(self):
        lines = run(["list"]).stdout.splitlines()
        start = next(i for i, l in enumerate(lines) if l.startswith("compatibility"))
        header = lines[start + 1]
        cols = [m.start() for m in re.finditer(r"\S+", header)]
        body = []
        for l in lines[start + 2:]:
            if not l.startswith("  "):
                break
            body.append(l)
        self.assertGreater(len(body), 10)
        for l in body:
            marks = [m.start() for m in re.finditer(r"(?<=\s)[x.](?=\s|$)", l)]
            self.assertEqual(marks, cols, l)
        # Names in the overview's analysis list never run into their docs.
        for l in lines:
            self.assertNotIn("trajopt_stabilityoptimal", l)


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class Reference(TempDirTest):
    def test_jobfile_reference_is_generated_and_current(self):
        r = run(["list", "--markdown"])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(SOURCE_DIR, "docs", "JOBFILE.md")) as f:
            self.assertEqual(f.read(), r.stdout,
                             "docs/JOBFILE.md is stale: hopstab list --markdown > docs/JOBFILE.md")
        # It carries the same tables: a stability key, an aslip model key with its inf range,
        # and the units a length may be written in.
        self.assertIn("| `pin` |", r.stdout)
        self.assertRegex(r.stdout, r"\| `l_act_max` \| m \| 0.1 \| \(0, inf\] m \| m, cm, mm, km")


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class ValidatePrint(TempDirTest):
    def test_print_shows_the_resolved_job_in_written_units_and_reloads_identically(self):
        job = write(self.path("p.ini"),
                    "[job]\nname = printme\nanalysis = stability\n[model]\ninclude = "
                    + SLIP_CONFIG + "\nl0 = 100 cm\n[grid]\nmodel.theta_td = "
                    "linspace(105, 115, 3) deg\n[analysis]\ny = 1.2\nxdot = 3\n")
        sets = ["--set", "analysis.xdot=4 m/s", "--set", "model.mass=80000 g"]
        plain = run(["validate", job] + sets)
        self.assertEqual(plain.returncode, 0, plain.stderr)
        r = run(["validate", job, "--print"] + sets)
        self.assertEqual(r.returncode, 0, r.stderr)
        text = r.stdout
        # Written units as written (the job's cm, the override's g and m/s), the include's
        # values with their file, the defaults filled in (slip's l_min_frac), the axis.
        self.assertRegex(text, r"(?m)^l0 = 100 cm  # ")
        self.assertRegex(text, r"(?m)^mass = 80000 g  # <command line>")
        self.assertRegex(text, r"(?m)^xdot = 4 m/s  # <command line>")
        self.assertRegex(text, r"(?m)^g = 9.81  # .*slip_default.ini")
        self.assertRegex(text, r"(?m)^l_min_frac = 0.1  # default")
        self.assertRegex(text, r"(?m)^pin = default  # default")
        self.assertRegex(text, r"(?m)^rtol = .*# default")
        self.assertRegex(text, r"(?m)^model.theta_td = linspace\(105, 115, 3\) deg")
        # The printed job is a job file of the same job: same canonical text, same hash.
        again = write(self.path("again.ini"), text)
        v = run(["validate", again])
        self.assertEqual(v.returncode, 0, v.stderr + text)
        self.assertEqual(hash_of(v.stdout), hash_of(plain.stdout))
        self.assertIn("job hash " + hash_of(plain.stdout), text)


if __name__ == "__main__":
    unittest.main()
