#!/usr/bin/env python3
"""Memory-bomb survey of job validation (docs/RELIABILITY.md, "Memory bombs").

    scripts/size_survey.py --binary build/apps/hopstab [--per-family 5] [--seed 18]

Generates job files (from the smoke jobs, with --set overrides) whose results cannot fit: each
input's size has a lower bound computed here from the job alone, independent of hopstab's own
estimate (every grid point stores at least one status byte and one double; a history of N
samples or apices stores at least N doubles per point), and every input's lower bound is above
8 GB (twice the default cap of 4 GB) or above twice this machine's memory (with the cap raised
to 1.8e19, so that only the machine check can refuse it). Runs `validate` and `run` on each
under a 2 GiB address-space limit and a timeout, and counts per command: refused (exit 2 with
one line naming the job file), crashed (killed by a signal), hung (timeout), silently accepted
(exit 0), other (any other exit, e.g. 3 "internal error: std::bad_alloc"). Prints one table;
exit 1 unless every input is refused by both commands.
"""

import argparse
import os
import random
import resource
import subprocess
import sys
import tempfile
import time

SRC = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
SMOKE = os.path.join(SRC, "jobs", "smoke")
ADDRESS_LIMIT = 2 << 30
GB = 1e9


def phys_memory():
    return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def families(rng, phys):
    """(family, job file, --set overrides, lower bound in bytes) for one seed of each family."""
    raised = ["job.max_points=1e12", "job.max_result_bytes=1.8e19"]
    out = []
    # Cartesian linspace: n values x 3 speeds; >= 9 bytes per point.
    n = rng.randint(7, 10) * 10**8
    out.append(("cartesian linspace", "slip_map.ini",
                ["job.max_points=1e12", "grid.model.theta_td=linspace(100, 125, %d) deg" % n,
                 "grid.analysis.xdot=1, 2, 3"], 9 * 3 * n))
    n = int(2 * phys / 9 / 3) + rng.randint(1, 10**6)
    n = min(n, 10**9)
    m = max(3, int(2 * phys / 9 / n) + 1)
    out.append(("cartesian, cap raised", "slip_map.ini",
                raised + ["grid.model.theta_td=linspace(100, 125, %d) deg" % n,
                          "grid.analysis.xdot=linspace(1, 6, %d)" % m], 9 * n * m))
    # Random samples.
    s = rng.randint(2, 1000) * 10**9
    out.append(("random samples", "slip_random.ini",
                ["job.max_points=1e12", "grid.samples=%d" % s], 9 * s))
    s = int(2 * phys / 9) + rng.randint(1, 10**9)
    out.append(("random, cap raised", "slip_random.ini", raised + ["grid.samples=%d" % s], 9 * s))
    # Zip: two lists of n values each.
    n = rng.randint(9, 10) * 10**8
    out.append(("zip linspace", "slip_map.ini",
                ["job.max_points=1e12", "grid.mode=zip",
                 "grid.model.theta_td=linspace(100, 125, %d) deg" % n,
                 "grid.analysis.xdot=linspace(1, 6, %d)" % n], 9 * n))
    # Response time histories: t_end / dt samples per point (hist_t alone, 8 bytes each).
    t_end, dt = rng.choice([(3000, 1e-6), (1e4, 1e-6), (100, 1e-8), (1e6, 1e-3), (30, 1e-9)])
    out.append(("response t_end/dt", "tslip_response.ini",
                ["analysis.t_end=%g" % t_end, "analysis.dt=%g" % dt], 2 * 8 * t_end / dt))
    # Apex histories: (n_apex + 1) doubles per point at least (apex_t), over a grid.
    na = rng.randint(5, 10) * 10**4
    pts = rng.randint(2, 5) * 10**4
    out.append(("response n_apex x grid", "tslip_response.ini",
                ["analysis.n_apex=%d" % na, "grid.model.k_tilde=linspace(15, 25, %d)" % (pts // 2)],
                8 * (na + 1) * pts))
    # Convergence / recovery step histories: n_steps doubles per point at least.
    ns = rng.randint(5, 10) * 10**4
    pts = rng.randint(3, 9) * 10**4
    out.append(("convergence n_steps x grid", "control_convergence.ini",
                ["analysis.n_steps=%d" % ns, "grid.analysis.xdot=linspace(1, 2.5, %d)" % (pts // 3),
                 "grid.analysis.y=1.2, 1.7, 2.2"], 8 * ns * pts))
    # Foothold terrain: (reach / spacing_min) footholds per point.
    sp = rng.choice([1e-9, 1e-12, 1e-300])
    out.append(("foothold spacing_min", "control_foothold.ini",
                ["analysis.spacing_min=%g" % sp, "analysis.spacing_max=1"], 8 * 2 * 10 / sp))
    return out


def classify(r, job):
    if r is None:
        return "hung"
    if r.returncode < 0:
        return "crashed"
    if r.returncode == 0:
        return "accepted"
    lines = r.stderr.strip().splitlines()
    if r.returncode == 2 and len(lines) == 1 and job in lines[0] and "internal error" not in lines[0]:
        return "refused"
    return "other"


def limit():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_LIMIT, ADDRESS_LIMIT))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--binary", required=True)
    ap.add_argument("--per-family", type=int, default=5)
    ap.add_argument("--seed", type=int, default=18)
    ap.add_argument("--timeout", type=float, default=20)
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    phys = phys_memory()
    inputs = []
    for _ in range(a.per_family):
        inputs += families(rng, phys)
    for fam, job, sets, bound in inputs:
        assert bound > 8 * GB or bound > 2 * phys, (fam, bound)
    counts = {c: {k: 0 for k in ("refused", "crashed", "hung", "accepted", "other")}
              for c in ("validate", "run")}
    slowest = {"validate": 0.0, "run": 0.0}
    with tempfile.TemporaryDirectory(prefix="hopstab-sizes-") as tmp:
        for i, (fam, job, sets, bound) in enumerate(inputs):
            path = os.path.join(SMOKE, job)
            for cmd in ("validate", "run"):
                args = [a.binary, cmd, path] + [x for s in sets for x in ("--set", s)]
                if cmd == "run":
                    args += ["--quiet", "--output", os.path.join(tmp, "o%d.h5" % i)]
                t0 = time.monotonic()
                try:
                    r = subprocess.run(args, capture_output=True, text=True, timeout=a.timeout,
                                       preexec_fn=limit, cwd=SRC)
                except subprocess.TimeoutExpired:
                    r = None
                slowest[cmd] = max(slowest[cmd], time.monotonic() - t0)
                k = classify(r, path)
                counts[cmd][k] += 1
                if a.verbose or k != "refused":
                    print("%-28s %-8s %-9s lower bound %.3g GB: %s" % (
                        fam, cmd, k, bound / GB,
                        "timeout" if r is None else (r.stderr.strip().splitlines() or ["exit 0"])[-1][:160]))
    print("\n%d inputs (%d families x %d), lower bounds above 8 GB or twice this machine's %.1f GB"
          % (len(inputs), len(inputs) // a.per_family, a.per_family, phys / GB))
    print("| command | refused (exit 2, one line naming the file) | crashed | hung | accepted silently (exit 0) | other exit | slowest |")
    print("|---|---|---|---|---|---|---|")
    for c in ("validate", "run"):
        k = counts[c]
        print("| %s | %d | %d | %d | %d | %d | %.2f s |" % (c, k["refused"], k["crashed"], k["hung"],
                                                           k["accepted"], k["other"], slowest[c]))
    bad = sum(k[x] for k in counts.values() for x in ("crashed", "hung", "accepted", "other"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
