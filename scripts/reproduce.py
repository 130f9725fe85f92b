#!/usr/bin/env python3
"""Check the papers' results against ours: evaluate every entry of jobs/reproduction.toml on the
result files, write the generated tables of docs/REPRODUCTION.md and docs/reproduction/*.md, and
print the summary.

  /usr/bin/python3 scripts/reproduce.py                      # evaluate, print, exit 1 on a broken entry
  /usr/bin/python3 scripts/reproduce.py --run-missing        # first run the jobs whose results are missing
  /usr/bin/python3 scripts/reproduce.py --write-docs         # also rewrite the docs' generated blocks
  /usr/bin/python3 scripts/reproduce.py --fast --run-missing --results DIR   # what CI runs (fast runs)

Exit codes: 0 every evaluated entry holds; 1 an entry marked reproduced is outside its tolerance,
or the test behind an explained entry no longer holds, or an entry cannot be evaluated on its
result file; 2 bad usage or manifest (the message names the file, entry and key); 3 a job run
failed or a result file is missing (without --run-missing); 4 a doc lacks a generated block.
"""
import python_env  # re-runs under /usr/bin/python3, or one line naming what is missing

python_env.require('h5py', 'numpy', 'matplotlib')

import argparse
import os
import re
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "figlib"))
import repro_manifest as rm  # noqa: E402
from hopstab_h5 import lock_held  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LABEL = {"reproduced": "reproduced", "explained": "explained",
         "not_reproduced": "not reproduced", "not_implemented": "not implemented"}


def find_hopstab(arg):
    if arg:
        return arg
    if os.environ.get("HOPSTAB"):
        return os.environ["HOPSTAB"]
    for p in (os.path.join(ROOT, "build", "apps", "hopstab"),):
        if os.access(p, os.X_OK):
            return p
    return shutil.which("hopstab") or "hopstab"


def run_job(hopstab, run_name, run, results_dir, threads, log):
    out = os.path.join(results_dir, f"{run_name}.h5")
    cmd = [hopstab, "run", os.path.join(ROOT, run["job"]), "--output", out, "--quiet",
           "--threads", str(threads)]
    for s in run.get("set", []):
        cmd += ["--set", s]
    t0 = time.monotonic()
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    dt = time.monotonic() - t0
    print(f"  ran {run_name} ({dt:.1f} s): exit {p.returncode}", file=log)
    if p.returncode != 0:
        sys.stderr.write(p.stdout + p.stderr)
        raise RuntimeError(f"run '{run_name}' ({' '.join(cmd)}) exited {p.returncode}")
    return dt


def job_hash(hopstab, run):
    """The hash `hopstab validate` gives the run's job with its overrides (None if the CLI
    cannot say: then staleness is not checked)."""
    cmd = [hopstab, "validate", os.path.join(ROOT, run["job"])]
    for s in run.get("set", []):
        cmd += ["--set", s]
    try:
        p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired):
        return None
    m = re.search(r"job hash ([0-9a-f]{16})", p.stdout)
    return m.group(1) if p.returncode == 0 and m else None


def file_state(path):
    """(job_hash, complete) of a result file."""
    import h5py
    import numpy as np
    with h5py.File(path, "r") as f:
        h = f.attrs.get("job_hash", b"")
        h = h.decode() if isinstance(h, bytes) else str(h)
        st = f["results/status"][()]
        return h, bool(np.all(st >= 0))


# ------------------------------------------------------------------------------------------
# Tables
# ------------------------------------------------------------------------------------------
def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def paper_value_text(e):
    if "paper_text" in e:
        return e["paper_text"]
    v = e["paper_value"]
    if isinstance(v, list):
        if len(v) == 2 and all(isinstance(x, (int, float)) for x in v):
            return f"{v[0]:g} to {v[1]:g}"
        return " / ".join(f"{x:g}" for x in v)
    return f"{v:g}" if isinstance(v, (int, float)) else str(v)


def population_text(o):
    e = o.entry
    text = e.get("population", "")
    vals = list(o.values.values())
    main = o.values.get(e["verdict"].get("value")) if e["verdict"].get("value") else None
    main = main or next((v for v in vals if v.n_pop is not None), None)
    if main is not None and main.n_pop is not None:
        text += f" (n = {main.n_pop})"
    return text


def verdict_text(o, runs):
    v = o.entry["verdict"]
    st = v["status"]
    env = o.values
    if st == "not_implemented":
        return f"**not implemented**: will come from `{v['job']}`"
    if o.error:
        return f"**cannot evaluate**: {o.error}"
    head = f"**{LABEL[st]}**"
    if st == "reproduced":
        head += f" ({rm.tolerance_text(v)})"
        if o.passed is False:
            head = "**OUTSIDE TOLERANCE** (marked reproduced: " + rm.tolerance_text(v) + ")"
    expl = v.get("explanation", "")
    if expl:
        try:
            expl = expl.format(**env)
        except (KeyError, IndexError, ValueError) as err:
            expl += f" [format error: {err}]"
        head += ": " + expl
    if st == "explained":
        head += " Evidence: " + ", ".join(f"`{r}`" for r in v["evidence"])
        if o.passed is False:
            head += " **(the evidence check `" + v.get("check", "") + "` fails now)**"
        elif "check" in v:
            head += f" (checked: `{v['check']}`)"
    return head


def run_text(runs, names):
    out = []
    for n in names:
        r = runs[n]
        s = f"`{r['job']}`"
        if r.get("set"):
            s += " " + " ".join(f"`--set {x}`" for x in r["set"])
        out.append(s if n == os.path.splitext(os.path.basename(r["job"]))[0] and not r.get("set")
                   else f"{n}: {s}")
    return "; ".join(out)


def entry_table(outcomes, runs):
    lines = ["| result | paper | ours | statistic over | verdict | job |",
             "|---|---|---|---|---|---|"]
    for o in outcomes:
        e = o.entry
        ours = o.ours if not o.error and o.status != "not_implemented" else "-"
        lines.append("| " + " | ".join(_cell(x) for x in (
            f"{e['where']}: {e['result']}", paper_value_text(e), ours,
            population_text(o) if o.status != "not_implemented" else "-",
            verdict_text(o, runs),
            run_text(runs, rm.runs_of(e)) if o.status != "not_implemented"
            else f"`{e['verdict']['job']}`")) + " |")
    return "\n".join(lines)


def counts(outcomes):
    c = {s: 0 for s in rm.STATUSES}
    for o in outcomes:
        c[o.status] += 1
    return c


def summary_text(outcomes, m):
    c = counts(outcomes)
    total = sum(c.values())
    line = (f"{total} paper results: **{c['reproduced']} reproduced, {c['explained']} explained, "
            f"{c['not_reproduced']} not reproduced, {c['not_implemented']} not implemented**")
    rows = ["| paper | reproduced | explained | not reproduced | not implemented |",
            "|---|---|---|---|---|"]
    for key, p in m["papers"].items():
        cc = counts([o for o in outcomes if o.entry["paper"] == key])
        rows.append(f"| {p['title']} | {cc['reproduced']} | {cc['explained']} | "
                    f"{cc['not_reproduced']} | {cc['not_implemented']} |")
    return line, "\n".join(rows)


def runs_table(m, outcomes):
    used = {}
    for o in outcomes:
        for r in rm.runs_of(o.entry):
            used.setdefault(r, []).append(o.entry["id"])
        for r in o.entry["verdict"].get("evidence", []):
            used.setdefault(r, [])
    lines = ["| run | job | overrides | CI (fast) | entries |", "|---|---|---|---|---|"]
    for name, r in m["runs"].items():
        lines.append(f"| `{name}` | `{r['job']}` | "
                     f"{' '.join('`--set ' + s + '`' for s in r.get('set', [])) or '-'} | "
                     f"{'yes' if r.get('fast') else 'no'} | {len(used.get(name, []))} |")
    return "\n".join(lines)


def replace_block(text, name, body, path):
    start = f"<!-- generated:{name} -->"
    end = f"<!-- /generated:{name} -->"
    i = text.find(start)
    j = text.find(end)
    if i < 0 or j < i:
        raise KeyError(f"{path}: no block '{start}' ... '{end}'")
    return text[:i + len(start)] + "\n" + body.rstrip() + "\n" + text[j:]


def write_docs(m, outcomes, stamp):
    by_block = {}
    for o in outcomes:
        by_block.setdefault(o.entry["doc"], []).append(o)
    files = {}

    def text_of(path):
        if path not in files:
            with open(os.path.join(ROOT, path)) as fh:
                files[path] = fh.read()
        return files[path]

    for block, outs in by_block.items():
        doc = m["docs"][block.split("/")[0]]["path"]
        body = ("<!-- written by scripts/reproduce.py from jobs/reproduction.toml and the "
                "result files; do not edit by hand -->\n" + entry_table(outs, m["runs"]))
        files[doc] = replace_block(text_of(doc), block, body, doc)
    line, per_paper = summary_text(outcomes, m)
    main = m["docs"]["main"]["path"]
    files[main] = replace_block(text_of(main), "summary", line + "\n\n" + per_paper + "\n\n" +
                                stamp, main)
    files[main] = replace_block(text_of(main), "runs", runs_table(m, outcomes), main)
    readme = "README.md"
    files[readme] = replace_block(text_of(readme), "summary", "  " + line, readme)
    for path, text in files.items():
        with open(os.path.join(ROOT, path), "w") as fh:
            fh.write(text)
    return sorted(files)


# ------------------------------------------------------------------------------------------
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--manifest", default=os.path.join(ROOT, "jobs", "reproduction.toml"))
    ap.add_argument("--results", default=os.path.join(ROOT, "results"),
                    help="folder of the result files, one RUN.h5 per [runs] entry")
    ap.add_argument("--run-missing", action="store_true",
                    help="run the jobs whose result file is missing (hopstab run)")
    ap.add_argument("--hopstab", help="the CLI (default: $HOPSTAB, build/apps/hopstab, PATH)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--no-hash-check", action="store_true",
                    help="do not compare the result files' job hash with the jobs (no CLI needed)")
    ap.add_argument("--fast", action="store_true",
                    help="only the entries whose runs are all marked fast (what CI checks)")
    ap.add_argument("--only", action="append", default=[],
                    help="only entries whose id starts with this prefix (repeatable)")
    ap.add_argument("--write-docs", action="store_true",
                    help="rewrite the generated blocks of the docs (needs every entry)")
    ap.add_argument("--verbose", "-v", action="store_true", help="print every entry")
    a = ap.parse_args(argv)
    try:
        m = rm.load(a.manifest)
    except rm.ManifestError as e:
        print(f"reproduce: {e}", file=sys.stderr)
        return rm.EXIT_BAD_MANIFEST
    if a.write_docs and (a.fast or a.only):
        print("reproduce: --write-docs needs every entry (drop --fast / --only)", file=sys.stderr)
        return 2
    entries = m["entry"]
    if a.fast:
        entries = [e for e in entries if rm.runs_of(e) and
                   all(m["runs"][r].get("fast") for r in rm.runs_of(e))]
    if a.only:
        entries = [e for e in entries if any(e["id"].startswith(p) for p in a.only)]
    if not entries:
        print("reproduce: no entry selected", file=sys.stderr)
        return 2
    os.makedirs(a.results, exist_ok=True)
    needed = []
    for e in entries:
        for r in rm.runs_of(e) + (e["verdict"].get("evidence", []) if not a.fast else []):
            if r not in needed:
                needed.append(r)
    missing = [r for r in needed if not os.path.exists(os.path.join(a.results, f"{r}.h5"))]
    hopstab = find_hopstab(a.hopstab)
    # a result of an older version of its job (or a partial one) is not evidence of the
    # current job: say so, and with --run-missing move it aside (never overwritten) and rerun
    stale = []
    for r in needed:
        path = os.path.join(a.results, f"{r}.h5")
        if r in missing:
            continue
        if lock_held(path):
            # A run is writing it (its partial state is not evidence, and moving the file
            # under a live run would let a second run start on the same output).
            print(f"reproduce: {path}: a hopstab run holds its lock; wait for it or stop it",
                  file=sys.stderr)
            return 4
        try:
            h, complete = file_state(path)
        except (OSError, KeyError) as err:
            print(f"reproduce: {path}: not a readable result file ({err})", file=sys.stderr)
            return 3
        want = job_hash(hopstab, m["runs"][r]) if not a.no_hash_check else None
        if not complete or (want and h != want):
            stale.append((r, h, "incomplete" if not complete else f"job hash {h}, job now {want}"))
    if stale and not a.run_missing:
        print("reproduce: stale result files (rerun with --run-missing): " + "; ".join(
            f"{os.path.join(a.results, r + '.h5')} ({why})" for r, _, why in stale),
            file=sys.stderr)
        return 3
    for r, h, why in stale:
        path = os.path.join(a.results, f"{r}.h5")
        aside = os.path.join(a.results, f"{r}.{h or 'old'}.h5")
        k = 1
        while os.path.exists(aside):  # never overwrite an earlier one
            aside = os.path.join(a.results, f"{r}.{h or 'old'}.{k}.h5")
            k += 1
        print(f"  {path}: {why}: moved to {aside}")
        os.replace(path, aside)
        for side in (".journal", ".lock", ".progress"):
            if os.path.exists(path + side):
                os.replace(path + side, aside + side)
        missing.append(r)
    if missing and a.run_missing:
        print(f"running {len(missing)} missing job(s) with {hopstab}:")
        for r in missing:
            try:
                run_job(hopstab, r, m["runs"][r], a.results, a.threads, sys.stdout)
            except (RuntimeError, OSError) as err:
                print(f"reproduce: {err}", file=sys.stderr)
                return 3
    elif missing:
        print("reproduce: missing result files (rerun with --run-missing): " +
              ", ".join(os.path.join(a.results, r + ".h5") for r in missing), file=sys.stderr)
        return 3
    ev = rm.Evaluator(m, a.results)
    outcomes = [rm.evaluate(ev, e, ROOT) for e in entries]
    bad = [o for o in outcomes if o.failed]
    for o in outcomes:
        flag = "FAIL" if o.failed else ("ok  " if o.passed else "    ")
        if a.verbose or o.failed or o.note:
            print(f"{flag} {o.entry['id']:<40} [{LABEL[o.status]}] "
                  f"{o.error or o.ours}{'  (' + o.note + ')' if o.note else ''}")
    line, per_paper = summary_text(outcomes, m)
    print(line.replace("**", ""))
    if a.write_docs:
        stamp = ("Generated by `/usr/bin/python3 scripts/reproduce.py --write-docs` from the result files "
                 "of the runs below.")
        try:
            written = write_docs(m, outcomes, stamp)
        except KeyError as err:
            print(f"reproduce: {err.args[0]}", file=sys.stderr)
            return 4
        print("wrote " + ", ".join(written))
    if bad:
        print(f"reproduce: {len(bad)} entr{'y' if len(bad) == 1 else 'ies'} broken: " +
              ", ".join(o.entry["id"] for o in bad), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
