#!/usr/bin/python3
"""Issue 2's sweep benchmark: jobs/bench_slip_sweep.ini (200 x 200 passive SLIP maps) through
`hopstab run` on 1 and 2 threads, against the maps themselves (bench/sweep_bench: the same
analysis calls in a TBB loop, nothing stored, timed inside the process).

Rounds are interleaved (maps 1T, run 1T, maps 2T, run 2T, ...) so that a change in machine
load hits every variant alike; medians are reported. Also: the process start-up alone
(`hopstab --version`) and peak memory against grid size.

usage: scripts/bench_sweep.py [--rounds N] [--build DIR] [--job JOB.ini] [--no-memory]
                              [--set section.key=value ...]
Run on an otherwise idle machine; the figures go to docs/PERFORMANCE.md."""
import argparse
import os
import re
import statistics
import subprocess
import tempfile
import time

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
JOB = os.path.join(ROOT, "jobs", "bench_slip_sweep.ini")


def wall(cmd):
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--job", default=JOB, help="another sweep (e.g. jobs/bench_slip_sweep_1000.ini)")
    ap.add_argument("--no-memory", action="store_true", help="skip the peak-memory runs")
    a = ap.parse_args()
    job = a.job
    hopstab = os.path.join(a.build, "apps", "hopstab")
    bench = os.path.join(a.build, "bench", "sweep_bench")
    sets = [x for s in a.set for x in ("--set", s)]
    tmp = tempfile.mkdtemp(prefix="hopstab-bench-")
    maps = {1: [], 2: []}
    runs = {1: [], 2: []}
    start = []
    for _ in range(a.rounds):
        for t in (1, 2):
            out = subprocess.run([bench, job, str(t), os.path.join(tmp, "once.h5")] + a.set,
                                 check=True, capture_output=True, text=True).stdout
            maps[t].append(float(re.search(r"maps_only_s ([0-9.]+)", out).group(1)))
            res = os.path.join(tmp, "run%d.h5" % t)
            for suffix in ("", ".lock", ".progress", ".journal"):
                if os.path.exists(res + suffix):
                    os.remove(res + suffix)
            runs[t].append(wall([hopstab, "run", job, "--threads", str(t), "--quiet",
                                 "--output", res] + sets))
        start.append(wall([hopstab, "--version"]))
    med = {k: statistics.median(v) for k, v in maps.items()}
    mr = {k: statistics.median(v) for k, v in runs.items()}
    print("rounds %d, medians (min-max):" % a.rounds)
    for t in (1, 2):
        print("  %d thread%s: maps %.3f s (%.3f-%.3f), hopstab run %.3f s (%.3f-%.3f), "
              "overhead beyond the maps %.0f %%" %
              (t, "s" if t > 1 else " ", med[t], min(maps[t]), max(maps[t]), mr[t],
               min(runs[t]), max(runs[t]), 100 * (mr[t] - med[t]) / med[t]))
    print("  2 threads vs 1: maps %.2fx, hopstab run %.2fx" % (med[1] / med[2], mr[1] / mr[2]))
    # Paired per round (each run against the maps measured just before it): less moved by
    # the machine's drift between rounds than the ratio of medians above.
    for t in (1, 2):
        over = [100 * (r - m) / m for r, m in zip(runs[t], maps[t])]
        print("  paired per round, %d thread%s: overhead median %.0f %% (%.0f to %.0f %%)" %
              (t, "s" if t > 1 else " ", statistics.median(over), min(over), max(over)))
    ratio = [a / b for a, b in zip(runs[1], runs[2])]
    print("  paired per round, hopstab run 2 threads vs 1: median %.2fx (%.2f-%.2fx)" %
          (statistics.median(ratio), min(ratio), max(ratio)))
    print("  process start-up (hopstab --version): %.1f ms" % (1e3 * statistics.median(start)))
    for n in () if a.no_memory else (50, 100, 200, 400):
        res = os.path.join(tmp, "mem%d.h5" % n)
        r = subprocess.run(["/usr/bin/time", "-f", "%M", hopstab, "run", JOB, "--threads", "2",
                            "--quiet", "--output", res, "--set",
                            "grid.model.theta_td=linspace(100, 125, %d) deg" % n, "--set",
                            "grid.analysis.xdot=linspace(1, 6, %d)" % n],
                           check=True, capture_output=True, text=True)
        print("  peak memory %dx%d: %.1f MB" % (n, n, int(r.stderr.strip().splitlines()[-1]) / 1024))


if __name__ == "__main__":
    main()
