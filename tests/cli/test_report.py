"""`hopstab report DIR` (scripts/report.py): a static HTML page with one card per result file and
an index by paper and figure from a reproduction manifest, checked in the file and in headless
Chromium (Debian's `chromium`, installed by scripts/setup.sh): the page loads from disk with no
console messages and every figure loaded.

Fixtures: smoke results, a partial file made from one (points set back to pending, a progress
file with a known rate: the ETA is pending / rate), a shard, a foreign file, and a manifest
written here (entries for Fig. 10 and Fig. 2 of one paper and one of another: the index must
list them paper by paper, Fig. 2 before Fig. 10)."""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import textwrap
import unittest

import h5py

from hopstab_cli import SOURCE_DIR, TempDirTest, binary_available, run, write

REPORT = os.path.join(SOURCE_DIR, "scripts", "report.py")
CHROMIUM = shutil.which("chromium")

MANIFEST = textwrap.dedent("""\
    format = "hopstab-reproduction"
    version = 1
    [papers.zeta]
    title = "Zeta et al., a later paper"
    [papers.alpha]
    title = "Alpha et al., an earlier paper"
    [runs.slip_stability]
    job = "jobs/smoke/slip_stability.ini"
    [runs.other_run]
    job = "jobs/smoke/slip_map.ini"
    [[entry]]
    id = "a.fig10"
    paper = "alpha"
    where = "Fig. 10"
    result = "RESULT-ALPHA-10"
    paper_value = 0.9
    q.x = { run = "slip_stability", field = "lambda_max" }
    verdict = { status = "reproduced" }
    [[entry]]
    id = "z.fig1"
    paper = "zeta"
    where = "Fig. 1"
    result = "RESULT-ZETA-1"
    paper_text = "stable somewhere"
    q.x = { run = "slip_stability", field = "stable" }
    verdict = { status = "not_reproduced", explanation = "window differs" }
    [[entry]]
    id = "a.fig2"
    paper = "alpha"
    where = "Fig. 2"
    result = "RESULT-ALPHA-2"
    paper_value = [1, 2]
    q.x = { run = "slip_stability", field = "fp_y" }
    verdict = { status = "explained" }
    [[entry]]
    id = "unrelated"
    paper = "alpha"
    where = "Fig. 3"
    result = "RESULT-UNRELATED"
    q.x = { run = "other_run", field = "next_y" }
    """)


def chromium(args, timeout=120):
    """Headless Chromium with a fresh profile and no network side-channels."""
    prof = tempfile.mkdtemp(prefix="hopstab-chromium-")
    try:
        return subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={prof}", "--virtual-time-budget=15000"] + args,
            capture_output=True, text=True, timeout=timeout)
    finally:
        shutil.rmtree(prof, ignore_errors=True)


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class ReportTest(TempDirTest):
    @classmethod
    def setUpClass(cls):
        cls._res = tempfile.TemporaryDirectory(prefix="hopstab-report-")
        d = cls.res = cls._res.name
        for n in ("slip_stability", "slip_random", "tslip_robustness"):
            r = run(["run", os.path.join("jobs", "smoke", n + ".ini"), "--quiet", "--output",
                     os.path.join(d, n + ".h5")], cwd=SOURCE_DIR)
            assert r.returncode == 0, r.stderr
        os.makedirs(os.path.join(d, "shards"))
        r = run(["run", os.path.join("jobs", "smoke", "slip_stability.ini"), "--quiet", "--shard",
                 "2/2", "--output", os.path.join(d, "shards", "s2.h5")], cwd=SOURCE_DIR)
        assert r.returncode == 0, r.stderr
        # A partial run: 10 points back to pending, the last run's rate 2 points/s.
        part = os.path.join(d, "partial.h5")
        shutil.copy(os.path.join(d, "slip_stability.h5"), part)
        with h5py.File(part, "r+") as f:
            st = f["results/status"]
            a = st[()]
            a.reshape(-1)[:10] = -1
            st[...] = a
            f["provenance"].attrs["state"] = "stopped"
        write(part + ".progress", "state = stopped\nrate_points_per_second = 2\ntotal = 33\n")
        # A run that stopped on an error (state "error", points left pending).
        failed = os.path.join(d, "failed.h5")
        shutil.copy(part, failed)
        with h5py.File(failed, "r+") as f:
            f["provenance"].attrs["state"] = "error"
        write(os.path.join(d, "foreign.h5"), "not a result\n")
        cls.manifest = write(os.path.join(d, "reproduction.toml"), MANIFEST)

    @classmethod
    def tearDownClass(cls):
        cls._res.cleanup()

    def make(self, *extra, manifest=None):
        out = self.path("report.html")
        r = subprocess.run([sys.executable, REPORT, self.res, "-o", out, "--manifest",
                            manifest or self.manifest] + list(extra),
                           capture_output=True, text=True, timeout=600)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out, encoding="utf-8") as fh:
            return out, fh.read()

    def test_cards_index_and_states(self):
        out, page = self.make()
        cards = re.findall(r'<div class="card"', page)
        self.assertEqual(len(cards), 7)  # 5 result files + shard + foreign
        self.assertIn('<span class="state failed">failed', page)
        for job in ("smoke_slip_stability", "smoke_slip_random", "smoke_tslip_robustness"):
            self.assertIn(job, page)
        # Index: papers in order (Alpha before Zeta), figures in natural order.
        i2, i10, iz = (page.index(s) for s in ("RESULT-ALPHA-2", "RESULT-ALPHA-10", "RESULT-ZETA-1"))
        self.assertLess(i2, i10)
        self.assertLess(i10, iz)
        self.assertNotIn("RESULT-UNRELATED", page)  # another run's entry
        # The partial file: 10 of 33 pending, ETA 10 / 2 = 5 s.
        self.assertRegex(page, r"partial \(stopped\): 10 of 33 points pending, ETA 5(\.0)? s")
        # Status counts by reason (the smoke stability grid has went_backwards failures).
        with h5py.File(os.path.join(self.res, "slip_stability.h5"), "r") as f:
            n_wb = int((f["results/status"][()] == 2).sum())
        self.assertRegex(page, rf'went_backwards</td><td>{n_wb}</td>')
        self.assertIn("shard 2 of 2", page)
        self.assertIn("foreign.h5", page)
        self.assertIn("not an HDF5 file", page)
        # Links to the files are relative (the page opens from disk anywhere).
        self.assertIn('href="' + os.path.relpath(os.path.join(self.res, "slip_random.h5"),
                                                 self.dir) + '"', page)
        self.assertIn('src="report_files/shards_s2.png"', page)
        for src in re.findall(r'<img src="([^"]+)"', page):
            self.assertTrue(os.path.getsize(os.path.join(self.dir, src)) > 5000, src)

    def test_running_file(self):
        # A run holds the output's lock (as hopstab run does): the card says running.
        import fcntl
        lock = os.path.join(self.res, "tslip_robustness.h5.lock")
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            _, page = self.make("--no-figures")
        finally:
            os.close(fd)
            os.remove(lock)
        self.assertIn('<span class="state partial">running', page)

    def test_missing_or_broken_manifest_only_drops_comparisons(self):
        _, page = self.make(manifest=self.path("none.toml"))
        self.assertNotIn("RESULT-ALPHA", page)
        self.assertIn("smoke_slip_stability", page)
        bad = write(self.path("bad.toml"), "[[entry]\nthis is not toml")
        _, page = self.make("--no-figures", manifest=bad)
        self.assertIn("not read", page)

    def test_refuses_foreign_html_and_bad_folder(self):
        out = write(self.path("report.html"), "<html>mine</html>")
        r = subprocess.run([sys.executable, REPORT, self.res, "-o", out], capture_output=True,
                           text=True, timeout=120)
        self.assertEqual(r.returncode, 4, r.stderr)
        with open(out) as fh:
            self.assertEqual(fh.read(), "<html>mine</html>")
        r = run(["report", self.path("nope")])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("no such folder", r.stderr)
        os.makedirs(self.path("empty"))
        r = run(["report", self.path("empty")])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertNotIn("Traceback", r.stderr)

    def test_hopstab_report_command(self):
        d = self.path("one")
        os.makedirs(d)
        shutil.copy(os.path.join(self.res, "tslip_robustness.h5"), d)
        r = run(["report", d], timeout=300)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(os.path.exists(os.path.join(d, "report.html")))
        self.assertTrue(os.path.exists(os.path.join(d, "report_files", "tslip_robustness.png")))

    @unittest.skipUnless(CHROMIUM, "chromium not installed (scripts/setup.sh installs it)")
    def test_page_loads_in_chromium(self):
        out, page = self.make()
        n_img = len(re.findall(r"<img ", page))
        self.assertEqual(n_img, 6)  # every readable file has a figure
        url = "file://" + os.path.abspath(out)
        r = chromium(["--enable-logging=stderr", "--v=0", "--dump-dom", url])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        # The page's load handler records the images in <body>.
        m = re.search(r'<body data-images="(\d+)" data-images-broken="(\d+)"', r.stdout)
        self.assertIsNotNone(m, r.stdout[:2000])
        self.assertEqual(int(m.group(1)), n_img)
        self.assertEqual(int(m.group(2)), 0)
        console = [ln for ln in r.stderr.splitlines() if ":CONSOLE" in ln]
        self.assertEqual(console, [])
        shot = self.path("shot.png")
        r = chromium(["--hide-scrollbars", "--window-size=1280,2000", f"--screenshot={shot}", url])
        self.assertEqual(r.returncode, 0, r.stderr[-2000:])
        self.assertGreater(os.path.getsize(shot), 20000)

    @unittest.skipUnless(CHROMIUM, "chromium not installed (scripts/setup.sh installs it)")
    def test_browser_check_sees_a_missing_image(self):
        # The check above must be able to fail: remove one figure and load again.
        out, page = self.make()
        src = re.findall(r'<img src="([^"]+)"', page)[0]
        os.remove(os.path.join(self.dir, src))
        r = chromium(["--dump-dom", "file://" + os.path.abspath(out)])
        m = re.search(r'data-images-broken="(\d+)"', r.stdout)
        self.assertIsNotNone(m)
        self.assertEqual(int(m.group(1)), 1)


if __name__ == "__main__":
    unittest.main()
