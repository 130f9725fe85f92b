"""Issue 15, "Many jobs and files": `status` and `inspect` take several files or a folder
(a missing or unreadable one is reported and the others still are); `hopstab export FILE.h5
--format csv|json` writes a tidy table, one row per point, grid coordinates in the units the
job wrote them in, scalar fields and the status name.

Expected values come from the job files (the axis values as written: 100, 110, 120 deg) and
from the result file itself read with h5py (the export must say what the file says), and
from geometry: an apex at y = 0.5 m is below the 1 m leg's touch-down height l0 sin(110 deg)
= 0.94 m, so that point fails and its fields are missing in the table."""

import csv
import io
import json
import math
import os
import textwrap
import unittest

import h5py

from hopstab_cli import TempDirTest, binary_available, run, write

JOB = textwrap.dedent("""\
    [job]
    name = {name}
    analysis = map
    [model]
    name = slip
    mass = 80
    l0 = 1
    g = 9.81
    gamma = 20
    theta_td = 110 deg
    [grid]
    model.theta_td = 100, 110, 120 deg
    analysis.y = 0.5, 1.2
    [analysis]
    xdot = 3
    """)


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class ManyFiles(TempDirTest):
    def setUp(self):
        super().setUp()
        os.mkdir(self.path("res"))
        self.files = []
        for name in ["alpha", "beta"]:
            job = write(self.path(name + ".ini"), JOB.format(name=name))
            out = self.path("res", name + ".h5")
            r = run(["run", job, "-o", out, "-q", "-j", "1"])
            self.assertEqual(r.returncode, 0, r.stderr)
            self.files.append(out)

    def test_status_and_inspect_take_several_files_and_a_folder(self):
        r = run(["status"] + self.files)
        self.assertEqual(r.returncode, 0, r.stderr)
        for f in self.files:
            self.assertIn(f + ": job ", r.stdout)
        # The summary: one aligned line per file.
        table = r.stdout.split("\n\nfile")[1].splitlines()[1:]
        self.assertEqual([l.split()[1] for l in table], ["alpha", "beta"])
        self.assertEqual([l.split()[-1] for l in table], ["complete", "complete"])
        d = run(["status", self.path("res")])
        self.assertEqual(d.returncode, 0, d.stderr)
        self.assertEqual(d.stdout, r.stdout)
        i = run(["inspect", self.path("res")])
        self.assertEqual(i.returncode, 0, i.stderr)
        self.assertEqual(i.stdout.count("job (canonical):"), 2)
        # A missing file among good ones: reported, exit 2, the good ones still shown.
        m = run(["status", self.files[0], self.path("nope.h5"), self.files[1]])
        self.assertEqual(m.returncode, 2)
        self.assertIn("nope.h5: no such file", m.stderr)
        self.assertIn(self.files[1] + ": job ", m.stdout)
        # Not a result file: exit 3 for it, the other still shown.
        bad = write(self.path("res", "junk.h5"), "not hdf5")
        b = run(["status", self.path("res")])
        self.assertEqual(b.returncode, 3)
        self.assertIn("junk.h5", b.stderr)
        self.assertIn("alpha", b.stdout)
        os.remove(bad)
        os.mkdir(self.path("empty"))
        e = run(["status", self.path("empty")])
        self.assertEqual(e.returncode, 2)
        self.assertIn("without .h5 files", e.stderr)

    def read_h5(self, path):
        with h5py.File(path, "r") as f:
            return {k: f["results"][k][()] for k in ["status", "step_time", "next_xdot"]}

    def test_export_csv_is_a_tidy_table_in_written_units(self):
        r = run(["export", self.files[0], "--format", "csv"])
        self.assertEqual(r.returncode, 0, r.stderr)
        rows = list(csv.DictReader(io.StringIO(r.stdout)))
        self.assertEqual(len(rows), 6)
        self.assertIn("theta_td_deg", rows[0])
        self.assertIn("y", rows[0])
        # Grid order row-major, last axis fastest; values as the job wrote them.
        self.assertEqual([float(x["theta_td_deg"]) for x in rows], [100, 100, 110, 110, 120, 120])
        self.assertEqual([float(x["y"]) for x in rows], [0.5, 1.2] * 3)
        h = self.read_h5(self.files[0])
        flat_status = h["status"].reshape(-1)
        for k, x in enumerate(rows):
            self.assertEqual(int(x["point"]), k)
            if x["y"] == "0.5":
                self.assertNotEqual(x["status"], "ok")  # below the touch-down height
                self.assertEqual(x["step_time"], "")
            else:
                self.assertEqual(x["status"], "ok")
                self.assertEqual(float(x["step_time"]), h["step_time"].reshape(-1)[k])
            self.assertEqual(flat_status[k] == 0, x["status"] == "ok")
        # No array field sneaks in as a column; every column is one value per row.
        for x in rows:
            self.assertEqual(len(x), len(rows[0]))

    def test_export_json_records_and_output_file(self):
        out = self.path("t.json")
        r = run(["export", self.files[1], "-f", "json", "-o", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out) as f:
            recs = json.load(f)
        self.assertEqual(len(recs), 6)
        failed = [x for x in recs if x["y"] == 0.5]
        self.assertTrue(all(x["step_time"] is None for x in failed))
        ok = [x for x in recs if x["status"] == "ok"]
        self.assertEqual(len(ok), 3)
        self.assertTrue(all(math.isfinite(x["step_time"]) and x["step_time"] > 0 for x in ok))
        # Never clobbers: the same output again is exit 4 and the file is unchanged.
        with open(out) as f:
            before = f.read()
        again = run(["export", self.files[1], "-f", "json", "-o", out])
        self.assertEqual(again.returncode, 4)
        with open(out) as f:
            self.assertEqual(f.read(), before)
        self.assertEqual(run(["export", self.files[1], "--format", "xml"]).returncode, 2)
        self.assertEqual(run(["export", self.path("nope.h5")]).returncode, 2)


if __name__ == "__main__":
    unittest.main()
