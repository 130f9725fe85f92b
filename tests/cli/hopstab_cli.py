"""Shared helpers of the CLI-level tests (tests/cli/test_*.py): find the hopstab binary, run
it, write job files into temporary folders, snapshot folders, and compare result files with
scripts/h5compare.py."""

import hashlib
import os
import struct
import subprocess
import sys
import tempfile
import textwrap
import time
import unittest
import zlib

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


def load_kill_test():
    """scripts/kill-test as a module (its independent journal reader, persisted_points)."""
    import importlib.machinery
    import importlib.util
    path = os.path.join(SOURCE_DIR, "scripts", "kill-test")
    loader = importlib.machinery.SourceFileLoader("kill_test", path)
    spec = importlib.util.spec_from_loader("kill_test", loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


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

    def mount_tmpfs(self, size):
        """A tmpfs of `size` (mount's syntax: "600k", "1m") at self.dir/small, unmounted after
        the test; None where mounting is not allowed."""
        mnt = self.path("small")
        os.makedirs(mnt, exist_ok=True)
        m = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=%s" % size, "tmpfs", mnt],
                           capture_output=True, text=True)
        if m.returncode != 0:
            return None
        self.addCleanup(lambda: subprocess.run(["umount", mnt], check=False))
        return mnt


def journal_header(path):
    """The header of the journal at `path` (lib/io/journal.hpp), or None if there is none: a
    dict of `magic`, `size` (its bytes: 64 for a journal of values, HOPJRNL1; more for one of
    references, HOPJRNL2, which adds the field offsets and the values file's name), `payload`
    (doubles per point) and `values_file` (a path beside the journal, or None)."""
    import struct
    if not os.path.exists(path):
        return None
    with open(path, "rb") as fh:
        data = fh.read(64 + 8 * 4096 + 1024)
    if len(data) < 64:
        return None
    h = {"magic": data[:8], "size": 64, "payload": struct.unpack_from("<I", data, 24)[0],
         "values_file": None}
    if data[:8] == b"HOPJRNL2":
        nf, nl = struct.unpack_from("<II", data, 36)
        h["size"] = 64 + 8 * nf + nl
        h["values_file"] = os.path.join(os.path.dirname(path),
                                        data[64 + 8 * nf:h["size"]].decode(errors="replace"))
    return h


def journal_records(path):
    """How many whole records the journal at `path` holds (0 if there is none): records of
    16 + 8 n bytes in a journal of values, 16 bytes in one of references."""
    h = journal_header(path)
    if h is None:
        return 0
    rs = 16 if h["values_file"] else 16 + 8 * h["payload"]
    return max(0, os.path.getsize(path) - h["size"]) // rs


def binary_available():
    return os.path.isfile(BINARY) and os.access(BINARY, os.X_OK)


class Timer:
    def __enter__(self):
        self.t0 = time.monotonic()
        return self

    def __exit__(self, *a):
        self.seconds = time.monotonic() - self.t0


# The seal of a result file (docs/SCHEMA.md, "Seal"), implemented here independently of
# lib/io/file_seal.cpp. Tests that edit a result file with h5py to build a situation re-seal
# it afterwards (an edited file is otherwise refused as damaged, which is the point of seals).
SEAL_BYTES = 512
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def seal(path):
    """(Re)writes the seal of `path` as docs/SCHEMA.md specifies it: the first 512 bytes hold
    'hopstab-seal 1\\nbytes N\\ncrc32 XXXXXXXX\\n' NUL-padded, the CRC-32 (zlib) covers the whole
    file with the 8 digits read as '0'."""
    with open(path, "r+b") as f:
        data = bytearray(f.read())
        assert data[SEAL_BYTES:SEAL_BYTES + 8] == HDF5_SIGNATURE, "no user block"
        head = b"hopstab-seal 1\nbytes %d\ncrc32 00000000\n" % len(data)
        data[:SEAL_BYTES] = head + b"\0" * (SEAL_BYTES - len(head))
        crc = zlib.crc32(bytes(data)) & 0xFFFFFFFF
        head = b"hopstab-seal 1\nbytes %d\ncrc32 %08x\n" % (len(data), crc)
        f.seek(0)
        f.write(head)


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def unseal(path, out):
    """Writes `path` without its user block, as hopstab wrote files before seals: the HDF5
    superblock (version 0) then sits at offset 0, so its base address (bytes 24-31) becomes 0
    and its end-of-file address (bytes 40-47) the new length."""
    b = bytearray(read_bytes(path)[SEAL_BYTES:])
    assert b[:8] == HDF5_SIGNATURE and b[8] == 0, "not a version-0 superblock"
    b[24:32] = struct.pack("<Q", 0)
    b[40:48] = struct.pack("<Q", len(b))
    write(out, bytes(b), "wb")
    return out


def check_seal(path):
    with open(path, "rb") as f:
        data = bytearray(f.read())
    text = data[:SEAL_BYTES].rstrip(b"\0").decode()
    lines = text.split("\n")
    assert lines[0] == "hopstab-seal 1", text
    assert lines[1] == "bytes %d" % len(data), text
    want = int(lines[2].split()[1], 16)
    at = data.index(b"crc32 ") + 6
    data[at:at + 8] = b"00000000"
    return (zlib.crc32(bytes(data)) & 0xFFFFFFFF) == want
