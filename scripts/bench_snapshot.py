#!/usr/bin/python3
"""Sweep-phase rate with and without interval snapshots (issue 12: snapshots must not stall
the workers): jobs/bench_slip_sweep.ini on an N x N grid through `hopstab run`, for one or
more hopstab binaries (e.g. before and after a change), interleaved round by round so a
change in machine load hits every variant alike. The rate is the one the run summary prints
("points/s over the sweep": first point to the last one stored); medians (min-max).

usage: scripts/bench_snapshot.py [--rounds R] [--grid N] [--snapshot-seconds S ...]
                                 [--threads T ...] BINARY [BINARY ...]"""
import argparse
import os
import re
import statistics
import subprocess
import tempfile

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
JOB = os.path.join(ROOT, "jobs", "bench_slip_sweep.ini")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("binaries", nargs="+")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--grid", type=int, default=400)
    ap.add_argument("--snapshot-seconds", type=float, nargs="+", default=[60.0, 0.25])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    a = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="hopstab-bench-snap-")
    out = os.path.join(tmp, "out.h5")
    grid = ["--set", "grid.model.theta_td=linspace(100, 125, %d) deg" % a.grid,
            "--set", "grid.analysis.xdot=linspace(1, 6, %d)" % a.grid]
    rates = {}
    for _ in range(a.rounds):
        for s in a.snapshot_seconds:
            for t in a.threads:
                for b in a.binaries:
                    for suffix in ("", ".lock", ".progress", ".journal"):
                        if os.path.exists(out + suffix):
                            os.remove(out + suffix)
                    r = subprocess.run([b, "run", JOB, "--threads", str(t), "--quiet", "--output",
                                        out, "--set", "job.snapshot_seconds=%g" % s] + grid,
                                       check=True, capture_output=True, text=True).stdout
                    m = re.search(r"\(([0-9.e+]+) points/s over the sweep", r)
                    rates.setdefault((s, t, b), []).append(float(m.group(1)))
    print("grid %d x %d, %d rounds, sweep-phase rate in points/s, median (min-max); load %s" %
          (a.grid, a.grid, a.rounds, open("/proc/loadavg").read().split()[0]))
    for s in a.snapshot_seconds:
        for t in a.threads:
            for b in a.binaries:
                v = rates[(s, t, b)]
                print("  snapshot_seconds %-5g threads %d  %-40s %9.4g (%.4g-%.4g)" %
                      (s, t, b, statistics.median(v), min(v), max(v)))


if __name__ == "__main__":
    main()
