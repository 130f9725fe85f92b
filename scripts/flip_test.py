#!/usr/bin/env python3
"""Byte-flip survey of the result-file reader (docs/RELIABILITY.md, "Damaged result files").

    scripts/flip_test.py --binary build/apps/hopstab --job JOB.ini --file GOOD.h5 --flips 300

Makes FLIPS damaged copies of GOOD.h5 (seeded: one random bit anywhere, a random byte in the
first 4 KiB, or a burst of 8 random bytes, in turn), and runs `inspect`, `status` and a
resuming `run JOB.ini --output COPY` on each, with a timeout. Counts per command: crashes
(killed by a signal), hangs (timeout), refusals (exit 3 for inspect / status, 4 for run, with
one line naming the file), silent acceptances (exit 0 although the bytes differ), other exit
codes, and for `run`: files changed although refused. Prints one table; exit 1 if any crash,
hang or changed file.
"""

import argparse
import os
import random
import shutil
import subprocess
import sys
import tempfile


def flips(data, n, seed):
    rng = random.Random(seed)
    for k in range(n):
        b = bytearray(data)
        kind = k % 3
        if kind == 0:
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        elif kind == 1:
            i = rng.randrange(min(len(b), 4096))
            b[i] = (b[i] + rng.randrange(1, 256)) % 256
        else:
            i = rng.randrange(len(b) - 8)
            b[i:i + 8] = bytes(rng.randrange(256) for _ in range(8))
        if bytes(b) != data:
            yield bytes(b)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--binary", required=True)
    ap.add_argument("--job", required=True)
    ap.add_argument("--file", required=True)
    ap.add_argument("--flips", type=int, default=300)
    ap.add_argument("--seed", type=int, default=18)
    ap.add_argument("--timeout", type=float, default=30)
    a = ap.parse_args()
    a.job = os.path.abspath(a.job)  # the commands run in a temporary folder
    data = open(a.file, "rb").read()
    tmp = tempfile.mkdtemp(prefix="hopstab-flip-")
    stats = {c: {"crash": 0, "hang": 0, "refused": 0, "silent": 0, "other": 0, "changed": 0}
             for c in ("inspect", "status", "run")}
    tried = 0
    try:
        for k, b in enumerate(flips(data, a.flips, a.seed)):
            tried += 1
            p = os.path.join(tmp, "f%04d.h5" % k)
            for cmd in ("inspect", "status", "run"):
                with open(p, "wb") as f:
                    f.write(b)
                args = [a.binary, cmd, p] if cmd != "run" else [a.binary, "run", a.job, "--quiet", "--output", p]
                want = 4 if cmd == "run" else 3
                try:
                    r = subprocess.run(args, capture_output=True, text=True, errors="replace", timeout=a.timeout, cwd=tmp)
                except subprocess.TimeoutExpired:
                    stats[cmd]["hang"] += 1
                    continue
                s = stats[cmd]
                if r.returncode < 0 or r.returncode >= 128:
                    s["crash"] += 1
                elif r.returncode == 0:
                    s["silent"] += 1
                elif r.returncode == want and len(r.stderr.strip().splitlines()) == 1 and p in r.stderr:
                    s["refused"] += 1
                else:
                    s["other"] += 1
                if cmd == "run" and r.returncode != 0 and open(p, "rb").read() != b:
                    s["changed"] += 1
            for side in (".lock", ".journal", ".progress"):
                if os.path.exists(p + side):
                    os.remove(p + side)
            os.remove(p)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print("%d damaged copies of %s (seed %d), %s" % (tried, a.file, a.seed, a.binary))
    print("| command | refused (exit 3/4, one line) | crashed | hung | accepted silently | other exit | changed by a refused run |")
    print("|---|---|---|---|---|---|---|")
    bad = 0
    for cmd, s in stats.items():
        print("| %s | %d | %d | %d | %d | %d | %d |" % (cmd, s["refused"], s["crash"], s["hang"], s["silent"], s["other"], s["changed"]))
        bad += s["crash"] + s["hang"] + s["changed"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
