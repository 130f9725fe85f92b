"""Damaged, crafted and contended result files (issue 18).

- Crafted files (built here with h5py from a real result, then re-sealed with the seal format
  of docs/SCHEMA.md, implemented independently below with zlib): a field larger than the
  grid, a status smaller than it, a wrong rank or type, links that point elsewhere, a field
  that declares more data than the machine has memory. Every command must refuse them (exit
  3 for inspect / status / merge, exit 4 for a resuming run, which must leave the file
  untouched) with one line naming the file; on main these overflowed a heap buffer (exit 134).
- A deterministic byte-flip corpus over sealed files: every damaged file is refused (3 / 4),
  no command crashes (negative return code) or hangs (timeout).
- The same flips over an unsealed file (as hopstab wrote them before seals, made here by
  stripping the seal): no crash and no hang; a flip may go unnoticed there (no checksum to find it).
- Two merges into one output at once, looped: one writes, the other exits 4, the file is the
  single-machine file, no temporary is left behind.
- Side files planted as symlinks are not written through.
"""

import glob
import os
import random
import shutil
import struct
import subprocess
import threading
import unittest
import zlib

import hopstab_cli

from hopstab_cli import (HDF5_SIGNATURE, SEAL_BYTES, SLIP_MAP_JOB, TempDirTest, binary_available, check_seal,
                         compare, read_bytes, run, seal, unseal, write)

@unittest.skipUnless(binary_available(), "hopstab binary not built")
class DamagedFiles(TempDirTest):
    def setUp(self):
        super().setUp()
        self.job = write(self.path("job.ini"), SLIP_MAP_JOB)
        self.good = self.path("good.h5")
        r = run(["run", self.job, "--quiet", "--output", self.good])
        self.assertEqual(r.returncode, 0, r.stderr)

    def shard(self, i, n, name=None):
        out = self.path(name or "s%d.h5" % i)
        r = run(["run", self.job, "--quiet", "--shard", "%d/%d" % (i, n), "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        return out

    def assert_refused(self, path, code, r, what):
        self.assertGreaterEqual(r.returncode, 0, "%s crashed (signal %d): %s" % (what, -r.returncode, r.stderr))
        self.assertEqual(r.returncode, code, "%s: exit %d, want %d: %s %s" % (what, r.returncode, code, r.stdout, r.stderr))
        lines = r.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, "%s: not one line: %r" % (what, r.stderr))
        self.assertIn(path, lines[0], "%s: the file is not named: %r" % (what, r.stderr))

    def assert_every_command_refuses(self, path, shard_file=False):
        for cmd in ("inspect", "status"):
            self.assert_refused(path, 3, run([cmd, path], timeout=60), cmd)
        if shard_file:
            out = self.path("merged_%d.h5" % random.getrandbits(32))
            r = run(["merge", out, path], timeout=60)
            self.assert_refused(path, 3, r, "merge")
            self.assertFalse(os.path.exists(out), "merge wrote its output from a damaged shard")
        # A resume must refuse to overwrite it, and leave it as it was.
        before = read_bytes(path)
        r = run(["run", self.job, "--quiet", "--output", path], timeout=60)
        self.assert_refused(path, 4, r, "run")
        self.assertIn("refusing to overwrite", r.stderr)
        self.assertEqual(read_bytes(path), before, "run changed the damaged file")

    # --- the seal ----------------------------------------------------------------------------

    def test_written_files_are_sealed(self):
        self.assertTrue(check_seal(self.good), "the seal written by hopstab does not check out")
        r = run(["inspect", self.good])
        self.assertEqual(r.returncode, 0, r.stderr)

    def test_reseal_round_trip_reads(self):
        # The Python seal of this test is the documented format: re-sealing changes nothing.
        before = read_bytes(self.good)
        seal(self.good)
        self.assertEqual(read_bytes(self.good), before)

    def test_truncated_and_extended(self):
        for name, change in (("truncated", lambda b: b[:len(b) // 2]), ("extended", lambda b: b + b"\0" * 100),
                             ("empty", lambda b: b""), ("seal_only", lambda b: b[:SEAL_BYTES])):
            p = self.path(name + ".h5")
            write(p, change(read_bytes(self.good)), "wb")
            self.assert_every_command_refuses(p)

    def test_modified_after_writing_is_refused(self):
        import h5py
        p = self.path("edited.h5")
        shutil.copy(self.good, p)
        with h5py.File(p, "a") as f:
            f["results/next_y"][0, 0] = 1.0
        self.assert_every_command_refuses(p)
        r = run(["inspect", p])
        self.assertIn("do not match its seal", r.stderr)

    # --- crafted files (valid seal, hostile contents) -------------------------------------------

    def crafted(self, name, edit, source=None):
        import h5py
        p = self.path(name + ".h5")
        shutil.copy(source or self.good, p)
        with h5py.File(p, "a") as f:
            edit(f)
        seal(p)
        return p

    @staticmethod
    def replace(f, name, data):
        attrs = dict(f[name].attrs)
        del f[name]
        f.create_dataset(name, data=data)
        for k, v in attrs.items():
            if k not in ("DIMENSION_LIST",):
                f[name].attrs[k] = v

    def test_field_larger_than_grid(self):
        import numpy as np
        p = self.crafted("big_field", lambda f: self.replace(f, "results/next_y", np.zeros((40, 30))))
        self.assert_every_command_refuses(p)
        self.assertIn("next_y", run(["inspect", p]).stderr)

    def test_status_smaller_than_grid(self):
        import numpy as np
        p = self.crafted("small_status", lambda f: self.replace(f, "results/status", np.zeros((1, 1), np.int8)))
        self.assert_every_command_refuses(p)

    def test_status_of_wrong_rank_and_type(self):
        import numpy as np
        p = self.crafted("flat_status", lambda f: self.replace(f, "results/status", np.zeros(9, np.int8)))
        self.assert_every_command_refuses(p)
        p = self.crafted("float_status", lambda f: self.replace(f, "results/status", np.zeros((3, 3))))
        self.assert_every_command_refuses(p)
        p = self.crafted("scalar_field", lambda f: self.replace(f, "results/next_y", np.float64(1)))
        self.assert_every_command_refuses(p)

    def test_axis_longer_than_status(self):
        import numpy as np
        p = self.crafted("long_axis", lambda f: self.replace(f, "grid/theta_td", np.zeros(1000)))
        self.assert_every_command_refuses(p)

    def test_links_elsewhere(self):
        import h5py
        other = self.path("other.h5")
        shutil.copy(self.good, other)

        def soft(f):
            f.move("results", "results_real")
            f["results"] = h5py.SoftLink("/results_real")

        def external(f):
            del f["results"]
            f["results"] = h5py.ExternalLink(other, "/results")

        self.assert_every_command_refuses(self.crafted("soft", soft))
        self.assert_every_command_refuses(self.crafted("external", external))

    def test_field_declaring_more_than_memory(self):
        def huge(f):
            attrs = dict(f["results/next_y"].attrs)
            del f["results/next_y"]
            d = f.create_dataset("results/next_y", shape=(3, 3, 2 ** 40), dtype="f8", fillvalue=float("nan"))
            d.attrs["units"] = attrs["units"]

        p = self.crafted("huge", huge)
        self.assert_every_command_refuses(p)
        self.assertIn("memory", run(["status", p]).stderr)

    def test_attributes_of_the_wrong_kind(self):
        import numpy as np

        def edit(f):
            f.attrs["format_version"] = np.array([1, 2, 3])
        self.assert_every_command_refuses(self.crafted("bad_version", edit))

        def edit2(f):
            f.attrs["grid_mode"] = "spiral"
        self.assert_every_command_refuses(self.crafted("bad_mode", edit2))

        def edit3(f):
            f.attrs["shard_index"] = 5
        self.assert_every_command_refuses(self.crafted("bad_shard", edit3))

    def test_crafted_shard_is_refused_by_merge(self):
        import numpy as np
        s1 = self.shard(1, 2)
        p = self.crafted("bad_shard_field", lambda f: self.replace(f, "results/next_y", np.zeros((3, 2))), source=s1)
        self.assert_every_command_refuses(p, shard_file=True)

    def test_text_that_is_not_utf8_or_has_control_characters_is_escaped(self):
        # A crafted (sealed) file whose axis spec holds an invalid UTF-8 byte and a terminal
        # escape: inspect shows both as \xNN and prints only valid UTF-8.
        import h5py

        def edit(f):
            ax = f["grid"][list(f["grid"].keys())[-1]]
            if "spec" in ax.attrs:
                del ax.attrs["spec"]
            ax.attrs.create("spec", b"li\x93space\x1b[31m(1, 2, 3)",
                            dtype=h5py.string_dtype("ascii"))
        p = self.crafted("bad_text", edit)
        r = subprocess.run([hopstab_cli.BINARY, "inspect", p], capture_output=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        out = r.stdout.decode("utf-8")  # raises if anything invalid got through
        self.assertIn("li\\x93space\\x1b[31m(1, 2, 3)", out)
        self.assertNotIn("\x1b", out)

    def test_unsealed_file_is_still_read(self):
        # A file as hopstab wrote them before seals (no user block): read, not refused.
        old = unseal(self.good, self.path("old.h5"))
        self.assertEqual(run(["inspect", old]).returncode, 0)
        self.assertEqual(compare(self.good, old), [])
        r = run(["run", self.job, "--quiet", "--output", old])
        self.assertEqual(r.returncode, 0, r.stderr)

    # --- byte flips ---------------------------------------------------------------------------

    def flip_corpus(self, source, n, seed):
        rng = random.Random(seed)
        data = read_bytes(source)
        for k in range(n):
            b = bytearray(data)
            kind = k % 3
            if kind == 0:  # one bit anywhere
                i = rng.randrange(len(b))
                b[i] ^= 1 << rng.randrange(8)
            elif kind == 1:  # a random byte in the metadata (superblock, headers near the start)
                i = rng.randrange(min(len(b), 4096))
                b[i] = (b[i] + rng.randrange(1, 256)) % 256
            else:  # a burst of 8 random bytes anywhere
                i = rng.randrange(len(b) - 8)
                b[i:i + 8] = bytes(rng.randrange(256) for _ in range(8))
            if bytes(b) == data:
                continue
            p = self.path("flip_%03d.h5" % k)
            write(p, bytes(b), "wb")
            yield p

    def test_byte_flips_in_sealed_files_are_all_refused(self):
        s1 = self.shard(1, 2)
        s2 = self.shard(2, 2)
        tried = 0
        for p in self.flip_corpus(s1, 24, seed=20261216):
            tried += 1
            self.assert_every_command_refuses(p, shard_file=True)
            # and merge with a good second shard
            out = self.path("m.h5")
            r = run(["merge", out, p, s2], timeout=60)
            self.assert_refused(p, 3, r, "merge")
            self.assertFalse(os.path.exists(out))
            os.remove(p)
        self.assertGreater(tried, 20)

    def test_byte_flips_in_unsealed_files_never_crash_or_hang(self):
        old = unseal(self.good, self.path("old.h5"))
        outcomes = {}
        for p in self.flip_corpus(old, 45, seed=18):
            for cmd in (["inspect", p], ["status", p]):
                try:
                    r = run(cmd, timeout=30)
                except subprocess.TimeoutExpired:
                    self.fail("%s hung on %s" % (cmd[0], p))
                self.assertGreaterEqual(r.returncode, 0, "%s crashed on %s: %s" % (cmd[0], p, r.stderr))
                self.assertIn(r.returncode, (0, 3), r.stderr)
                if r.returncode:
                    self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
                    self.assertIn(p, r.stderr)
                outcomes[r.returncode] = outcomes.get(r.returncode, 0) + 1
            os.remove(p)
        print("unsealed flips: exit codes %s" % outcomes)

    def test_journal_of_another_record_size_is_ignored(self):
        # Same job hash, but records of 1 double where the file's fields need 14: applying a
        # record read past its payload (inspect / status / merge on main).
        import h5py
        out = self.path("j.h5")
        shutil.copy(self.good, out)
        with h5py.File(out, "r") as f:
            job_hash = f.attrs["job_hash"]
            points = f["results/status"].size
        job_hash = job_hash.encode() if isinstance(job_hash, str) else bytes(job_hash)
        head = bytearray(64)
        head[0:8] = b"HOPJRNL1"
        head[8:24] = job_hash[:16].ljust(16, b"\0")
        head[24:28] = struct.pack("<I", 1)
        head[28:36] = struct.pack("<Q", points)
        head[60:64] = struct.pack("<I", zlib.crc32(bytes(head[:60])) & 0xFFFFFFFF)
        rec = struct.pack("<Qi", 0, 0) + struct.pack("<d", 7.0)
        rec += struct.pack("<I", zlib.crc32(rec) & 0xFFFFFFFF)
        write(out + ".journal", bytes(head) + rec, "wb")
        for cmd in ("inspect", "status"):
            r = run([cmd, out])
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertNotIn("from the journal", r.stdout)

    # --- two writers ------------------------------------------------------------------------------

    def test_concurrent_merges_one_wins_the_other_exits_4(self):
        s1, s2 = self.shard(1, 2), self.shard(2, 2)
        for k in range(10):
            out = self.path("merged_%d.h5" % k)
            results = [None, None]

            def go(i):
                results[i] = run(["merge", out, s1, s2], timeout=60)

            threads = [threading.Thread(target=go, args=(i,)) for i in range(2)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()
            codes = sorted(r.returncode for r in results)
            self.assertEqual(codes, [0, 4], [(r.returncode, r.stderr) for r in results])
            loser = [r for r in results if r.returncode == 4][0]
            self.assertEqual(len(loser.stderr.strip().splitlines()), 1, loser.stderr)
            self.assertIn(out, loser.stderr)
            self.assertEqual(run(["inspect", out]).returncode, 0)
            self.assertEqual(compare(self.good, out), [])
            self.assertEqual(glob.glob(out + ".tmp*"), [], "a temporary was left behind")

    def test_merge_while_output_locked_exits_4(self):
        import fcntl
        s1, s2 = self.shard(1, 2), self.shard(2, 2)
        out = self.path("locked.h5")
        with open(out + ".lock", "w") as lk:
            fcntl.flock(lk, fcntl.LOCK_EX)
            lk.write("4242\n")
            lk.flush()
            r = run(["merge", out, s1, s2])
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertIn("4242", r.stderr)
        self.assertFalse(os.path.exists(out))

    # --- side files planted as symlinks --------------------------------------------------------------

    def test_planted_temporary_symlink_is_not_written_through(self):
        victim = write(self.path("victim.txt"), "precious\n")
        out = self.path("planted.h5")
        os.symlink(victim, out + ".tmp")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(read_bytes(victim), b"precious\n")
        self.assertEqual(compare(self.good, out), [])
        s1, s2 = self.shard(1, 2), self.shard(2, 2)
        m = self.path("planted_merge.h5")
        os.symlink(victim, m + ".tmp")
        self.assertEqual(run(["merge", m, s1, s2]).returncode, 0)
        self.assertEqual(read_bytes(victim), b"precious\n")

    def test_planted_lock_symlink_is_refused(self):
        victim = write(self.path("victim.txt"), "precious\n")
        out = self.path("planted.h5")
        os.symlink(victim, out + ".lock")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertIn("symbolic link", r.stderr)
        self.assertEqual(read_bytes(victim), b"precious\n")
        s1, s2 = self.shard(1, 2), self.shard(2, 2)
        r = run(["merge", out, s1, s2])
        self.assertEqual(r.returncode, 4, r.stderr)
        self.assertEqual(read_bytes(victim), b"precious\n")

    def test_planted_journal_and_progress_symlinks_are_not_written_through(self):
        victim = write(self.path("victim.txt"), "precious\n")
        out = self.path("planted_j.h5")
        os.symlink(victim, out + ".journal")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertIn(r.returncode, (3, 4), r.stderr)
        self.assertIn("symbolic link", r.stderr)
        self.assertEqual(read_bytes(victim), b"precious\n")
        out = self.path("planted_p.h5")
        os.symlink(victim, out + ".progress.tmp")
        r = run(["run", self.job, "--quiet", "--output", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(read_bytes(victim), b"precious\n")
        self.assertEqual(glob.glob(out + ".progress.tmp.*"), [])

    def test_garbled_progress_file_is_ignored_by_status(self):
        out = self.path("g.h5")
        shutil.copy(self.good, out)
        write(out + ".progress", "rate_points_per_second = fast\nthreads = x\n")
        r = run(["status", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotIn("internal error", r.stderr)

    def test_symlinked_output_shares_the_lock(self):
        import fcntl
        real = self.path("real.h5")
        shutil.copy(self.good, real)
        link = self.path("link.h5")
        os.symlink(real, link)
        with open(real + ".lock", "w") as lk:
            fcntl.flock(lk, fcntl.LOCK_EX)
            r = run(["run", self.job, "--quiet", "--output", link])
        self.assertEqual(r.returncode, 4, r.stderr)


if __name__ == "__main__":
    unittest.main()
