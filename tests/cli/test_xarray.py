"""Every smoke job's result file opens in xarray (issue 12, docs/CONTRACTS.md "Result files"):
`xr.open_dataset(f, engine="h5netcdf", group="results", phony_dims="access")` gives one
dataset whose every variable has named dimensions (no phony ones), the grid axes as
coordinates with the values and units of /grid, each field's leading dimensions the grid's,
and a `units` attribute everywhere; /timings (run-dependent values) opens the same way.

The expectations come from the file's h5py view (/grid, dataset shapes), not from the
writer's code."""

import glob
import os
import unittest

import h5py
import numpy as np

from hopstab_cli import SOURCE_DIR, TempDirTest, binary_available, run
from test_smoke import expected_grid  # the axes in job-file order, from the job's own text

try:
    import xarray as xr
    import h5netcdf  # noqa: F401  (the engine)
except ImportError:  # scripts/setup.sh installs python3-xarray and python3-h5netcdf
    xr = None

SMOKE_JOBS = sorted(glob.glob(os.path.join(SOURCE_DIR, "jobs", "smoke", "*.ini")))


@unittest.skipUnless(binary_available(), "hopstab binary not built")
@unittest.skipIf(xr is None, "python3-xarray / python3-h5netcdf missing (scripts/setup.sh)")
class XarrayTest(TempDirTest):

    def check_group(self, out, group, grid_dims, axes):
        with h5py.File(out, "r") as f:
            g = f[group]
            fields = {n: g[n].shape for n in g if not h5py.h5ds.is_scale(g[n].id)
                      and n not in axes}
        ds = xr.open_dataset(out, engine="h5netcdf", group=group, phony_dims="access")
        try:
            self.assertEqual(set(ds.data_vars), set(fields), "%s variables" % group)
            for name, shape in fields.items():
                v = ds[name]
                self.assertEqual(v.shape, shape, name)
                self.assertEqual(v.dims[:len(grid_dims)], grid_dims, "%s leading dims" % name)
                for d in v.dims:
                    self.assertFalse(d.startswith("phony_dim"), "%s: unnamed dim %s" % (name, d))
                    self.assertIn(d, ds.coords, "%s: dim %s has no coordinate" % (name, d))
                self.assertIn("units", v.attrs, name)
                labels = [ds[d].attrs.get("labels") for d in v.dims[len(grid_dims):]]
                for d, lab in zip(v.dims[len(grid_dims):], labels):
                    if lab is not None:
                        self.assertEqual(len(lab), ds.sizes[d], "%s labels" % d)
            for a, (values, units) in axes.items():
                self.assertIn(a, ds.coords, "grid axis %s is not a coordinate" % a)
                np.testing.assert_array_equal(ds[a].values, values)
                self.assertEqual(ds[a].attrs.get("units"), units, a)
            if "status" in ds:
                self.assertEqual(ds["status"].dtype, np.int8)  # not masked to float
        finally:
            ds.close()

    def test_every_smoke_job_opens_as_one_dataset(self):
        self.assertTrue(SMOKE_JOBS)
        for job in SMOKE_JOBS:
            name = os.path.basename(job)
            with self.subTest(job=name):
                out = self.path(name.replace(".ini", ".h5"))
                r = run(["run", job, "--threads", "2", "--quiet", "--output", out], timeout=300)
                self.assertEqual(r.returncode, 0, r.stderr)
                with h5py.File(out, "r") as f:
                    mode = f.attrs["grid_mode"]
                    grid = f["grid"]
                    axes = {n: (grid[n][()], grid[n].attrs["units"]) for n in grid
                            if n != "index"}
                    by_key = {grid[n].attrs["key"]: n for n in axes}
                    order = [by_key[k] for k in expected_grid(job)[2]]
                    has_timings = "timings" in f
                grid_dims = tuple(order) if mode == "cartesian" else ("point",)
                self.check_group(out, "results", grid_dims, axes)
                if has_timings:
                    self.check_group(out, "timings", grid_dims, axes)


if __name__ == "__main__":
    unittest.main()
