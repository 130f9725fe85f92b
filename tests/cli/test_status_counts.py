"""`status` / `inspect` while a run writes (issue 18, small items).

- Counts went backwards between two calls: LoadSweep read the snapshot, then the journal; a
  run that wrote a new snapshot and dropped the journal records it holds in between left the
  reader with the old snapshot and the shortened journal, so the points of the dropped records
  vanished from that call's counts. The interleaving is forced here, not waited for: strace
  delays the reader's open of the journal (`-P OUT.h5.journal -e inject=open,openat:
  delay_enter=...`) while the test puts the run's next state in place (new snapshot, journal
  gone), exactly what a run's interval snapshot does. Now the journal is read first and the
  snapshot after it, so the second call counts at least what the first did.
- Two journal-header mismatches (same job hash, other record size) printed the same hash
  twice ("belongs to another job (hash X, this job X)"); a header declaring 2^32 doubles per
  record made the reader allocate 2^47 bytes.
"""

import os
import re
import shutil
import struct
import subprocess
import time
import unittest
import zlib

from hopstab_cli import (BINARY, SLIP_MAP_JOB, TempDirTest, binary_available, journal_header, run,
                         write)

STRACE = shutil.which("strace")


def done_points(text):
    m = re.search(r"points: (\d+) ok, (\d+) failed", text)
    return int(m.group(1)) + int(m.group(2))


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class StatusCounts(TempDirTest):
    def setUp(self):
        super().setUp()
        self.job = write(self.path("job.ini"), SLIP_MAP_JOB)

    def killed_run(self, out, after):
        """A run SIGKILLed once `after` points are stored: the first snapshot (no point) and
        a journal of `after` records (snapshots every 60 s: none in between)."""
        env = dict(os.environ, HOPSTAB_TEST_KILL_AFTER_POINTS=str(after))
        subprocess.run([BINARY, "run", self.job, "--quiet", "--threads", "1", "--output", out],
                       capture_output=True, env=env, timeout=60)
        self.assertTrue(os.path.exists(out + ".journal"))

    @unittest.skipUnless(STRACE, "strace not installed (scripts/setup.sh installs it)")
    def test_counts_never_go_backwards_across_a_snapshot(self):
        out = self.path("o.h5")
        self.killed_run(out, 4)
        first = run(["status", out])
        self.assertEqual(first.returncode, 0, first.stderr)
        before = done_points(first.stdout)
        self.assertGreaterEqual(before, 4)
        # The run's next state: a snapshot holding every point, no journal.
        later = self.path("later.h5")
        shutil.copy(out, later)
        shutil.copy(out + ".journal", later + ".journal")
        r = run(["run", self.job, "--quiet", "--output", later])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertFalse(os.path.exists(later + ".journal"))
        delay_us = 4_000_000
        p = subprocess.Popen([STRACE, "-f", "-qq", "-o", os.devnull, "-P", out + ".journal",
                              "-e", "trace=open,openat",
                              "-e", "inject=open,openat:delay_enter=%d" % delay_us,
                              BINARY, "status", out],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # Well inside the delay, and after the reader (on main) has read the old snapshot.
        time.sleep(1.5)
        shutil.copy(later, out + ".new")
        os.replace(out + ".new", out)
        os.remove(out + ".journal")
        stdout, stderr = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 0, stderr)
        after = done_points(stdout)
        self.assertGreaterEqual(after, before,
                                "status counted %d points done after %d" % (after, before))

    def test_journal_of_another_record_size_names_both_sizes(self):
        out = self.path("o.h5")
        self.killed_run(out, 2)
        with open(out + ".journal", "rb") as f:
            data = bytearray(f.read())
        job_hash = bytes(data[8:24]).decode()
        payload, points = struct.unpack_from("<IQ", data, 24)
        # A journal of references (HOPJRNL2) has the field offsets and the values file's name
        # after the 64 bytes, under the same CRC.
        hsize = journal_header(out + ".journal")["size"]
        for new_payload in (payload + 1, 0xFFFFFFFF):
            hdr = bytearray(data[:hsize])
            struct.pack_into("<I", hdr, 24, new_payload)
            struct.pack_into("<I", hdr, 60, zlib.crc32(bytes(hdr[64:]), zlib.crc32(bytes(hdr[:60]))))
            write(out + ".journal", bytes(hdr) + bytes(data[hsize:]), "wb")
            r = run(["run", self.job, "--quiet", "--output", out], timeout=60)
            self.assertEqual(r.returncode, 4, r.stderr)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            self.assertEqual(r.stderr.count(job_hash), 1, "the hash printed twice: " + r.stderr)
            self.assertIn("%d doubles for %d points" % (new_payload, points), r.stderr)
            self.assertIn("this run %d doubles" % payload, r.stderr)
            # status / inspect ignore a journal they cannot apply (no huge allocation).
            for cmd in ("status", "inspect"):
                s = run([cmd, out], timeout=60)
                self.assertEqual(s.returncode, 0, s.stderr)
                self.assertNotIn("error", s.stderr)


if __name__ == "__main__":
    unittest.main()
