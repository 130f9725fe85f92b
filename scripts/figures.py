#!/usr/bin/python3
"""Draw the figure that fits a hopstab result file.

usage: scripts/figures.py FILE.h5 [-o out.png] [--generic]

A paper figure when one fits: scripts/figlib/<analysis>_<model>.py if it exists, else
scripts/figlib/<analysis>.py, each defining draw(h5file, out_png) and optionally fits(f)
(True, or a string saying why the grid does not suit it). Otherwise, and always for shard
files, unfinished files and --generic, the generic drawing chosen from the grid's shape
(scripts/figlib/generic.py). Run with Debian's python3 (/usr/bin/python3), which has h5py,
numpy and matplotlib.

exit codes: 0 drawn, 2 bad usage / missing, unreadable or foreign file, 3 drawing failed.
"""
import python_env  # re-runs under /usr/bin/python3, or one line naming what is missing

python_env.require('h5py', 'numpy', 'matplotlib')

import argparse
import importlib.util
import os
import sys

HERE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "figlib")
sys.path.insert(0, HERE)

EXIT_USAGE = 2
EXIT_RUNTIME = 3


def load(name):
    path = os.path.join(HERE, name + ".py")
    if not os.path.exists(path):
        return None
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


class BadFile(Exception):
    """A file figures.py cannot draw: missing, not HDF5, or not a hopstab result."""


def open_result(path):
    """The result file opened read-only, or BadFile with one line saying why."""
    import h5py
    if not os.path.exists(path):
        raise BadFile(f"{path}: no such file")
    if os.path.isdir(path):
        raise BadFile(f"{path}: is a folder, not a result file")
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        why = str(e).splitlines()[0] if str(e) else e.__class__.__name__
        raise BadFile(f"{path}: not an HDF5 file, or not readable ({why})") from None
    fmt = f.attrs.get("format", b"")
    fmt = fmt.decode() if isinstance(fmt, bytes) else str(fmt)
    if fmt != "hopstab-result" or "results" not in f or "status" not in f["results"]:
        f.close()
        raise BadFile(f"{path}: not a hopstab result file (root attribute format = "
                      f"'{fmt}', expected 'hopstab-result')")
    return f


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def choose(f, generic=False):
    """(module, why): the figure module for an open result file and a note on the choice."""
    analysis, model = _s(f.attrs.get("analysis", "")), _s(f.attrs.get("model", ""))
    if generic:
        return load("generic"), "generic (asked for)"
    if int(f.attrs.get("shard_count", 0) or 0) > 0:
        return load("generic"), "generic (a shard file)"
    if (f["results"]["status"][()] == -1).any():
        return load("generic"), "generic (points still pending)"
    for name in (f"{analysis}_{model}", analysis):
        mod = load(name)
        if mod is None:
            continue
        ok = mod.fits(f) if hasattr(mod, "fits") else True
        if ok is True:
            return mod, name
        return load("generic"), f"generic ({name}.py: {ok})"
    return load("generic"), "generic"


def draw(path, out, generic=False):
    """Draws `path` into `out`; returns the note on which figure was drawn."""
    with open_result(path) as f:
        mod, why = choose(f, generic)
        mod.draw(f, out)
    return why


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file")
    ap.add_argument("-o", "--output", help="PNG to write (default: FILE with .png)")
    ap.add_argument("--generic", action="store_true", help="the generic drawing, not the paper figure")
    a = ap.parse_args()
    out = a.output or os.path.splitext(a.file)[0] + ".png"
    try:
        why = draw(a.file, out, a.generic)
    except BadFile as e:
        print(f"figures.py: {e}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as e:  # noqa: BLE001  (one line, not a traceback; --debug-free)
        if os.environ.get("HOPSTAB_FIGURES_DEBUG"):
            raise
        print(f"figures.py: {a.file}: drawing failed: {e.__class__.__name__}: {e} "
              f"(HOPSTAB_FIGURES_DEBUG=1 for the traceback)", file=sys.stderr)
        return EXIT_RUNTIME
    print(f"figures.py: wrote {out} ({why})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
