"""Progress on stderr and a bounded --dry-run (issue 15 "Long runs").

- Lines mode (the default when stderr is not a terminal, e.g. a SLURM log): a line every few
  seconds with done/total, failures, rate, elapsed and ETA in human units; nothing on stdout
  but the summary; -q and --progress none print none.
- Bar mode (the default on a terminal; here a pty from Python's `pty` module): one line
  redrawn with a carriage return and clear-to-end-of-line, so a terminal shows no stale
  characters (checked by replaying the bytes on a small terminal model), cut to the
  terminal's width.
- --dry-run takes a few seconds even when one point takes minutes (jobs/aslip_fig14.ini ran
  over 15 minutes before), says when the estimate is rough, and on an existing output
  estimates only the points still to do.
"""

import fcntl
import os
import pty
import re
import select
import signal
import struct
import subprocess
import termios
import time
import unittest

from hopstab_cli import (BINARY, SOURCE_DIR, SLIP_MAP_JOB, TempDirTest, binary_available, popen,
                         run, write)
from test_cancel import slow_job, wait_for_stored

LINE = re.compile(r"^slowpoint: (\d+)/3 points \((\d+\.\d) %\), (\d+) failed, ([\d.]+) points/s, "
                  r"elapsed ([\d.]+ s|\d+ min \d\d s), ETA (\?|[\d.]+ s|\d+ min \d\d s|\d+ h \d\d min)$")


def screen(data):
    """Replays terminal output (text, CR, LF, ESC[K) on a model terminal; returns its lines and
    the line shown after each carriage-return redraw."""
    lines, cur, col, shown = [], [], 0, []
    i = 0
    while i < len(data):
        c = data[i]
        if data.startswith("\x1b[K", i):
            del cur[col:]
            i += 3
            continue
        if c == "\r":
            if i > 0:
                shown.append("".join(cur))
            col = 0
        elif c == "\n":
            lines.append("".join(cur))
            cur, col = [], 0
        else:
            if col < len(cur):
                cur[col] = c
            else:
                cur.append(c)
            col += 1
        i += 1
    if cur:
        lines.append("".join(cur))
    return lines, shown


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class ProgressTest(TempDirTest):

    def stopped_run(self, args, seconds, **kw):
        p = popen(["run", slow_job(self.dir), "-j", "1", "-o", self.path("o.h5")] + args, **kw)
        time.sleep(seconds)
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=30)
        self.assertEqual(p.returncode, 143, err)
        return out, err

    def test_lines_mode_prints_a_line_every_few_seconds(self):
        # stderr is a pipe here: --progress auto is lines mode.
        out, err = self.stopped_run([], 6.5)  # lines at 2 s and 4 s of the sweep
        lines = [l for l in err.splitlines() if l.startswith("slowpoint: ")]
        self.assertGreaterEqual(len(lines), 2, err)
        for l in lines:
            m = LINE.match(l)
            self.assertTrue(m, "not a progress line: %r" % l)
        m = LINE.match(lines[-1])
        self.assertEqual(m.group(1), "2")  # the two fast points
        self.assertEqual(m.group(3), "2")  # both are failures (no touch-down)
        self.assertNotEqual(m.group(6), "?")  # a rate, so an ETA
        self.assertNotIn("points/s, elapsed", out)  # progress is on stderr only
        self.assertNotIn("\r", err)

    def test_quiet_and_none_print_no_progress(self):
        for args in (["-q"], ["--progress", "none"]):
            _out, err = self.stopped_run(args, 2.8)
            self.assertNotIn("points/s, elapsed", err, args)

    def test_bad_progress_value_is_exit_2(self):
        r = run(["run", slow_job(self.dir), "--progress", "sometimes"])
        self.assertEqual(r.returncode, 2)
        self.assertIn("--progress", r.stderr)
        self.assertIn("auto, bar, lines, none", r.stderr)

    def bar_run(self, columns):
        master, slave = pty.openpty()
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
        p = subprocess.Popen([BINARY, "run", slow_job(self.dir), "-j", "1", "-o",
                              self.path("bar.h5")], stdout=subprocess.DEVNULL, stderr=slave)
        os.close(slave)
        data = b""
        t_stop = time.monotonic() + 2.5
        stopped = False
        while True:
            if not stopped and time.monotonic() > t_stop:
                p.send_signal(signal.SIGTERM)
                stopped = True
            r, _, _ = select.select([master], [], [], 0.1)
            if r:
                try:
                    chunk = os.read(master, 4096)
                except OSError:
                    break
                if not chunk:
                    break
                data += chunk
            elif p.poll() is not None:
                break
        p.wait(timeout=30)
        os.close(master)
        self.assertEqual(p.returncode, 143)
        return data.decode()

    def test_bar_redraws_one_line_without_stale_characters(self):
        data = self.bar_run(200)
        redraws = data.count("\r")
        self.assertGreaterEqual(redraws, 5, repr(data))  # redrawn every 0.2 s
        # Every redraw clears to the end of the line before the next one.
        segments = [s for s in data.split("\r") if s.startswith("slowpoint: ")]
        for s in segments:
            self.assertIn("\x1b[K", s, repr(s))
            self.assertTrue(LINE.match(s.split("\x1b[K")[0]), repr(s))
        # What a terminal shows after each redraw is exactly the text just written.
        lines, shown = screen(data)
        written = [s.split("\x1b[K")[0] for s in segments]
        self.assertEqual(lines[0], written[-1])  # the last bar stays, ended by a newline
        for w, sh in zip(written, shown):
            self.assertEqual(sh, w)

    def test_bar_fits_the_terminal_width(self):
        data = self.bar_run(40)
        segments = [s.split("\x1b[K")[0] for s in data.split("\r") if s.startswith("slowpoint")]
        self.assertTrue(segments)
        for s in segments:
            self.assertLess(len(s), 40, repr(s))


@unittest.skipUnless(binary_available(), "hopstab binary not built")
class DryRunTest(TempDirTest):

    def test_dry_run_of_a_slow_job_takes_seconds(self):
        # Each point of aslip_fig14 runs thousands of planner decisions (hours in all).
        t0 = time.monotonic()
        r = run(["run", "--dry-run", "jobs/aslip_fig14.ini", "-o", self.path("f14.h5")],
                cwd=SOURCE_DIR, timeout=60)
        dt = time.monotonic() - t0
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertLess(dt, 10.0, "dry run took %.1f s" % dt)
        self.assertIn("6 grid points", r.stdout)
        self.assertIn("estimated run time: at least", r.stdout)
        self.assertIn("the estimate is rough", r.stdout)
        self.assertFalse(os.path.exists(self.path("f14.h5")))

    def test_dry_run_estimates_only_the_points_left(self):
        out = self.path("o.h5")
        job = slow_job(self.dir)
        p = popen(["run", job, "-j", "1", "-o", out, "-q"])
        self.assertTrue(wait_for_stored(out, 2))
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=30)
        before = os.path.getmtime(out)
        t0 = time.monotonic()
        r = run(["run", "--dry-run", job, "-o", out, "-j", "1"], timeout=60)
        dt = time.monotonic() - t0
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertLess(dt, 10.0)
        self.assertIn("to do: 1 of 3 points", r.stdout)
        # The one point left takes over 10 s: the 3 s budget cuts it, so a lower bound.
        self.assertRegex(r.stdout, r"estimated run time: at least [\d.]+ s on 1 thread")
        self.assertIn("rough", r.stdout)
        self.assertEqual(os.path.getmtime(out), before)

    def test_dry_run_of_a_complete_output_has_nothing_to_do(self):
        job = write(self.path("j.ini"), SLIP_MAP_JOB)
        out = self.path("m.h5")
        self.assertEqual(run(["run", job, "-q", "-o", out]).returncode, 0)
        r = run(["run", "--dry-run", job, "-o", out])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("to do: 0 of 9 points", r.stdout)
        self.assertIn("nothing to compute", r.stdout)

    def test_dry_run_of_a_fast_job_is_not_rough(self):
        job = write(self.path("j.ini"), SLIP_MAP_JOB)
        r = run(["run", "--dry-run", job, "-o", self.path("m.h5"), "-j", "1"])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("9 of 9 points timed", r.stdout)
        self.assertNotIn("rough", r.stdout)
        self.assertNotIn("at least", r.stdout)


if __name__ == "__main__":
    unittest.main()
