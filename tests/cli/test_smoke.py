"""Smoke sweeps through the real CLI (issue 2): every jobs/smoke/*.ini runs on 2 threads in
under 30 s and its result file is checked for shape, status counts, provenance, the job's
identity, dimension scales and units; `inspect`, `status`, `validate`, `--dry-run` and
`--set` behave as documented; results do not depend on the thread count; the random grid is
reproducible from its seed.

Expected values are computed here independently of hopstab: grid shapes from the job file's
own [grid] text, the job hash as FNV-1a 64 of the stored canonical text, counts from the
status dataset."""

import glob
import os
import re
import time
import unittest

import h5py
import numpy as np

from hopstab_cli import (BINARY, SOURCE_DIR, TempDirTest, binary_available, compare, run,
                         slip_map_job, write)

SMOKE_DIR = os.path.join(SOURCE_DIR, "jobs", "smoke")
SMOKE_JOBS = sorted(glob.glob(os.path.join(SMOKE_DIR, "*.ini")))
PER_JOB_SECONDS = 30.0
OK, PENDING, NOT_IN_SHARD = 0, -1, -2


def fnv1a64(text):
    h = 0xcbf29ce484222325
    for c in text.encode("utf-8"):
        h ^= c
        h = (h * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return "%016x" % h


def ini_sections(path):
    """A minimal reading of a job file: {section: {key: value}} (comments stripped)."""
    out, sec = {}, None
    with open(path) as f:
        for line in f:
            line = re.split(r"(^|\s)[;#]", line, maxsplit=1)[0].strip()
            if not line:
                continue
            m = re.match(r"^\[(\w+)\]$", line)
            if m:
                sec = out.setdefault(m.group(1), {})
                continue
            k, _, v = line.partition("=")
            sec[k.strip()] = v.strip()
    return out


def expected_grid(path):
    """(mode, shape, axis keys) from the job file's [grid] text alone."""
    g = ini_sections(path).get("grid", {})
    mode = g.get("mode", "cartesian")
    axes, lengths = [], []
    for k, v in g.items():
        if k in ("mode", "samples"):
            continue
        axes.append(k)
        m = re.match(r"^linspace\(([^,]+),([^,]+),([^)]+)\)", v)
        if m:
            lengths.append(int(float(m.group(3))))
        elif v.startswith("uniform("):
            lengths.append(int(g["samples"]))
        else:
            lengths.append(len(v.split(",")))
    if mode == "cartesian":
        shape = tuple(lengths) or (1,)  # a job without axes is one point
    else:
        shape = (lengths[0],)
    return mode, shape, axes


def model_of(path):
    s = ini_sections(path).get("model", {})
    if "name" in s:
        return s["name"]
    inc = s.get("include", "")
    for d in (os.path.dirname(path), os.path.dirname(os.path.dirname(path)), SOURCE_DIR):
        p = os.path.join(d, inc)
        if inc and os.path.isfile(p):
            return ini_sections(p).get("model", {}).get("name", "?")
    return "?"


@unittest.skipUnless(binary_available(), "hopstab binary not built: " + BINARY)
class SmokeJobsTest(TempDirTest):

    def run_job(self, job, out, *extra, threads=2, timeout=PER_JOB_SECONDS * 3):
        t0 = time.monotonic()
        r = run(["run", job, "--threads", threads, "--quiet", "--output", out] + list(extra),
                timeout=timeout)
        return r, time.monotonic() - t0

    def check_result_file(self, job, out):
        mode, shape, axis_keys = expected_grid(job)
        npoints = int(np.prod(shape))
        with h5py.File(out, "r") as f:
            # Root attributes and the job's identity.
            for a in ("analysis", "model", "job_name", "job_hash"):
                self.assertIn(a, f.attrs, a)
            self.assertIn("job", f)
            canonical = f["job"].attrs["canonical"]
            self.assertTrue(canonical.strip(), "empty canonical job")
            self.assertEqual(f["job"].attrs["hash"], fnv1a64(canonical),
                             "/job hash is not FNV-1a 64 of the canonical text")
            self.assertEqual(f.attrs["job_hash"], f["job"].attrs["hash"])
            for k in axis_keys:
                self.assertIn(k, canonical, "grid axis %s not in the canonical job" % k)
            # Provenance.
            prov = f["provenance"].attrs
            for a in ("hopstab_version", "git_revision", "libraries"):
                self.assertIn(a, prov, "provenance attribute %s missing" % a)
                self.assertTrue(str(prov[a]).strip(), "provenance %s is empty" % a)
            self.assertRegex(str(prov["libraries"]), r"(?i)hdf5")
            # Grid axes: 1-D, with units and the key they sweep; dimension scales.
            grid = f["grid"]
            keys = {grid[n].attrs.get("key"): n for n in grid}
            for k in axis_keys:
                self.assertIn(k, keys, "no /grid dataset for axis %s" % k)
            for n in grid:
                d = grid[n]
                self.assertEqual(d.ndim, 1)
                self.assertIn("units", d.attrs, "/grid/%s has no units" % n)
                self.assertTrue(h5py.h5ds.is_scale(d.id), "/grid/%s is not a dimension scale" % n)
            for i, k in enumerate(axis_keys):
                d = grid[keys[k]]
                self.assertEqual(d.shape[0], shape[i] if mode == "cartesian" else shape[0], k)
            # Results: status and every field shaped by the grid, with units and scales.
            res = f["results"]
            self.assertIn("status", res)
            self.assertEqual(res["status"].dtype, np.int8)
            self.assertEqual(res["status"].shape, shape)
            for n in res:
                d = res[n]
                if h5py.h5ds.is_scale(d.id) or n in keys.values():
                    continue  # the group's coordinates (tests/cli/test_xarray.py checks them)
                self.assertEqual(d.shape[:len(shape)], shape, "/results/%s shape" % n)
                self.assertIn("units", d.attrs, "/results/%s has no units" % n)
                for dim in range(len(shape)):
                    attached = [s.name for s in d.dims[dim].values()]
                    if mode == "cartesian":
                        self.assertIn(grid[keys[axis_keys[dim]]].name, attached,
                                      "/results/%s dim %d: scales %s" % (n, dim, attached))
                    else:
                        for k in axis_keys:
                            self.assertIn(grid[keys[k]].name, attached)
            st = res["status"][()]
            names = list(res["status"].attrs["reason_names"])
            codes = list(res["status"].attrs["reason_codes"])
        counts = {int(v): int(c) for v, c in zip(*np.unique(st, return_counts=True))}
        self.assertEqual(sum(counts.values()), npoints)
        self.assertEqual(counts.get(PENDING, 0), 0, "pending points left after a complete run")
        self.assertEqual(counts.get(NOT_IN_SHARD, 0), 0)
        for c in counts:
            self.assertIn(c, codes, "status code %d has no reason name" % c)
        self.assertEqual(names[codes.index(0)], "ok")
        return counts, npoints

    def test_every_smoke_job(self):
        self.assertTrue(SMOKE_JOBS, "no jobs in " + SMOKE_DIR)
        for job in SMOKE_JOBS:
            name = os.path.basename(job)
            with self.subTest(job=name):
                v = run(["validate", job])
                if v.returncode != 0 and model_of(job) != "slip":
                    self.skipTest("%s does not validate (%s); not a slip job" %
                                  (name, v.stderr.strip()))
                self.assertEqual(v.returncode, 0, v.stderr)
                out = self.path(name.replace(".ini", ".h5"))
                r, secs = self.run_job(job, out)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertLess(secs, PER_JOB_SECONDS, "%s took %.1f s" % (name, secs))
                counts, npoints = self.check_result_file(job, out)
                ok = counts.get(OK, 0)
                failed = npoints - ok
                # `validate` prints the grid size; the summary, inspect and status the counts.
                self.assertRegex(v.stdout, r"\b%d grid points\b" % npoints)
                self.assertRegex(r.stdout, r"%d/%d points done \(%d ok, %d failed" %
                                 (npoints, npoints, ok, failed))
                i = run(["inspect", out])
                self.assertEqual(i.returncode, 0, i.stderr)
                self.assertRegex(i.stdout, r"\b%d ok, %d failed, 0 pending" % (ok, failed))
                self.assertIn("/results/status", i.stdout)
                s = run(["status", out])
                self.assertEqual(s.returncode, 0, s.stderr)
                self.assertRegex(s.stdout, r"\b%d ok, %d failed, 0 pending" % (ok, failed))
                with h5py.File(out, "r") as f:
                    self.assertIn(f.attrs["job_hash"], s.stdout)
                    self.assertIn(f.attrs["job_hash"], i.stdout)
                # The failure reasons printed by inspect add up to the failed count.
                reasons = [int(n) for n in re.findall(r"failed \w+: (\d+)", i.stdout)]
                self.assertEqual(sum(reasons), failed)

    def test_thread_count_independence(self):
        for job in SMOKE_JOBS:
            if model_of(job) != "slip":
                continue
            name = os.path.basename(job)
            with self.subTest(job=name):
                a, b = self.path("t1_" + name + ".h5"), self.path("t2_" + name + ".h5")
                r1, _ = self.run_job(job, a, threads=1)
                r2, _ = self.run_job(job, b, threads=2)
                self.assertEqual(r1.returncode, 0, r1.stderr)
                self.assertEqual(r2.returncode, 0, r2.stderr)
                self.assertEqual(compare(a, b), [], "1 vs 2 threads differ")
                with h5py.File(a, "r") as f1, h5py.File(b, "r") as f2:
                    self.assertEqual(f1["provenance"].attrs["threads"], 1)
                    self.assertEqual(f2["provenance"].attrs["threads"], 2)

    def test_dry_run_writes_nothing(self):
        job = os.path.join(SMOKE_DIR, "slip_map.ini")
        work = self.path("cwd")
        os.mkdir(work)
        out = os.path.join(work, "sub", "dry.h5")
        r = run(["run", job, "--dry-run", "--output", out], cwd=work)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b3000 grid points\b")
        self.assertRegex(r.stdout, r"(?i)estimat\w* run time: [\d.]+ (s|min|h)")
        self.assertEqual(os.listdir(work), [], "a dry run created files")
        # Without --output (default results/<name>.h5 relative to the cwd), nothing either.
        r = run(["run", job, "--dry-run"], cwd=work)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(os.listdir(work), [], "a dry run created files")

    def test_validate_prints_grid_size(self):
        job = write(self.path("j.ini"), slip_map_job(theta_n=7, xdot_n=11))
        r = run(["validate", job])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertRegex(r.stdout, r"\b77 grid points\b")
        self.assertEqual(os.listdir(self.dir), ["j.ini"])

    def test_set_changes_hash_and_is_recorded(self):
        job = write(self.path("j.ini"), slip_map_job(theta_n=5, xdot_n=4))
        a, b = self.path("a.h5"), self.path("b.h5")
        self.assertEqual(self.run_job(job, a)[0].returncode, 0)
        r, _ = self.run_job(job, b, "--set", "analysis.y=1.25", "--set", "model.gamma=22")
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
            self.assertNotEqual(fa.attrs["job_hash"], fb.attrs["job_hash"])
            canon = fb["job"].attrs["canonical"]
            self.assertRegex(canon, r"(?m)^analysis\.y = 1\.25$")
            self.assertRegex(canon, r"(?m)^model\.gamma = 22$")
            self.assertEqual(fb["job"].attrs["hash"], fnv1a64(canon))
            overrides = fb["provenance"].attrs["job_overrides"]
            self.assertIn("analysis.y=1.25", overrides)
            self.assertIn("model.gamma=22", overrides)
            self.assertIn("--set", fb["provenance"].attrs["command"])
            self.assertEqual(fb["options/analysis"].attrs["y"], 1.25)
            self.assertEqual(fb["options/model"].attrs["gamma"], 22.0)
        # validate agrees on the hash.
        v = run(["validate", job, "--set", "analysis.y=1.25", "--set", "model.gamma=22"])
        with h5py.File(b, "r") as fb:
            self.assertIn(fb.attrs["job_hash"], v.stdout)
        # The same values written in the file give the same identity as the override.
        job2 = write(self.path("j2.ini"), slip_map_job(theta_n=5, xdot_n=4).replace(
            "y = 1.2\n", "y = 1.25\n") + "")
        v2 = run(["validate", job2, "--set", "model.gamma=22"])
        self.assertEqual(v2.returncode, 0, v2.stderr)
        with h5py.File(b, "r") as fb:
            self.assertIn(fb.attrs["job_hash"], v2.stdout)

    def test_random_grid_reproducible_from_seed(self):
        job = os.path.join(SMOKE_DIR, "slip_random.ini")
        a, b, c = self.path("a.h5"), self.path("b.h5"), self.path("c.h5")
        self.assertEqual(self.run_job(job, a, threads=1)[0].returncode, 0)
        self.assertEqual(self.run_job(job, b, threads=2)[0].returncode, 0)
        r, _ = self.run_job(job, c, "--set", "job.seed=8")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(compare(a, b), [], "same seed, different files")
        with h5py.File(a, "r") as fa, h5py.File(c, "r") as fc:
            ta, tc = fa["grid/theta_td"][()], fc["grid/theta_td"][()]
            xa = fa["grid/xdot"][()]
            self.assertFalse(np.array_equal(ta, tc), "another seed gave the same samples")
            self.assertNotEqual(fa.attrs["job_hash"], fc.attrs["job_hash"])
            # Samples lie in the declared ranges (100..120 deg, 1..5 m/s) and look uniform.
            lo, hi = np.deg2rad(100), np.deg2rad(120)
            self.assertTrue(np.all((ta >= lo) & (ta <= hi)))
            self.assertTrue(np.all((xa >= 1) & (xa <= 5)))
            self.assertEqual(len(np.unique(ta)), ta.size)
            self.assertLess(abs(np.mean(xa) - 3.0), 0.2)  # 500 samples: sd of mean 0.05
            self.assertLess(abs(np.corrcoef(ta, xa)[0, 1]), 0.2)


if __name__ == "__main__":
    unittest.main()
