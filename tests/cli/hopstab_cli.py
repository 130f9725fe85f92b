"""Shared helpers of the CLI-level tests (tests/cli/test_*.py): find the hopstab binary, run
it, write job files into temporary folders, snapshot folders, and compare result files with
scripts/h5compare.py."""

import hashlib
import os
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE_DIR = os.environ.get("HOPSTAB_SOURCE_DIR", os.path.normpath(os.path.join(HERE, "..", "..")))
BINARY = os.environ.get("HOPSTAB_BINARY", os.path.join(SOURCE_DIR, "build", "apps", "hopstab"))
SLIP_CONFIG = os.path.join(SOURCE_DIR, "configs", "slip_default.ini")

sys.path.insert(0, os.path.join(SOURCE_DIR, "scripts"))
import h5compare  # noqa: E402  (scripts/h5compare.py)


def run(args, timeout=120, cwd=None, **kw):
    """Runs `hopstab ARGS...` and returns the CompletedProcess (text mode)."""
    return subprocess.run([BINARY] + [str(a) for a in args], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd, **kw)


def popen(args, cwd=None, **kw):
    return subprocess.Popen([BINARY] + [str(a) for a in args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=cwd, **kw)


# A small, fast passive SLIP map job with every model value inline (no include).
SLIP_MAP_JOB = textwrap.dedent("""\
    [job]
    name = clitest
    analysis = map
    [model]
    name = slip
    mass = 80
    l0 = 1
    g = 9.81
    gamma = 20
    theta_td = 110 deg
    [grid]
    model.theta_td = linspace(100, 120, 3) deg
    analysis.xdot = 1, 2, 3
    [analysis]
    y = 1.2
    """)


def slip_map_job(theta_n=60, xdot_n=50, name="clitest_map", extra_job="", extra=""):
    """The smoke slip_map grid (theta_td x xdot) with a configurable size, model inline."""
    return textwrap.dedent("""\
        [job]
        name = {name}
        analysis = map
        {extra_job}
        [model]
        include = {cfg}
        [grid]
        model.theta_td = linspace(100, 125, {tn}) deg
        analysis.xdot = linspace(1, 6, {xn})
        [analysis]
        y = 1.2
        """).format(name=name, cfg=SLIP_CONFIG, tn=theta_n, xn=xdot_n,
                    extra_job=extra_job) + extra


def write(path, text, mode="w"):
    with open(path, mode) as f:
        f.write(text)
    return path


def file_digest(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def snapshot(folder):
    """{relative path: (sha256, size, mtime_ns)} of every file below `folder`."""
    out = {}
    for root, _dirs, files in os.walk(folder):
        for n in files:
            p = os.path.join(root, n)
            st = os.stat(p)
            out[os.path.relpath(p, folder)] = (file_digest(p), st.st_size, st.st_mtime_ns)
    return out


def compare(a, b):
    """Differences between two result files outside /provenance (empty list when equal)."""
    return h5compare.compare(a, b)


def status_counts(path):
    import h5py
    import numpy as np
    with h5py.File(path, "r") as f:
        st = f["results/status"][()]
    vals, counts = np.unique(st, return_counts=True)
    return {int(v): int(c) for v, c in zip(vals, counts)}


class TempDirTest(unittest.TestCase):
    """A test case with a fresh temporary folder `self.dir` (removed afterwards)."""

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="hopstab-cli-")
        self.dir = self._tmp.name
        # A cleanup, not tearDown: cleanups run last-in first-out, so mounts a test makes
        # inside the folder (registered later) are undone before the folder is removed.
        self.addCleanup(self._tmp.cleanup)

    def path(self, *parts):
        return os.path.join(self.dir, *parts)


def binary_available():
    return os.path.isfile(BINARY) and os.access(BINARY, os.X_OK)


class Timer:
    def __enter__(self):
        self.t0 = time.monotonic()
        return self

    def __exit__(self, *a):
        self.seconds = time.monotonic() - self.t0

