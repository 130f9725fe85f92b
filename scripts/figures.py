#!/usr/bin/python3
"""Draw the figure that fits a hopstab result file.

usage: scripts/figures.py FILE.h5 [-o out.png]

Dispatches on the file's root attributes: scripts/figlib/<analysis>_<model>.py if it exists,
else scripts/figlib/<analysis>.py; each module defines draw(h5file, out_png).
Run with Debian's python3 (/usr/bin/python3), which has h5py, numpy and matplotlib.
"""
import argparse
import importlib.util
import os
import sys

import h5py


def load(name):
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "figlib")
    path = os.path.join(here, name + ".py")
    if not os.path.exists(path):
        return None
    sys.path.insert(0, here)
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("file")
    ap.add_argument("-o", "--output", help="PNG to write (default: FILE with .png)")
    a = ap.parse_args()
    out = a.output or os.path.splitext(a.file)[0] + ".png"
    with h5py.File(a.file, "r") as f:
        if f.attrs.get("format") != "hopstab-result":
            sys.exit(f"figures.py: {a.file} is not a hopstab result file")
        analysis = f.attrs["analysis"]
        model = f.attrs["model"]
        mod = load(f"{analysis}_{model}") or load(analysis)
        if mod is None:
            sys.exit(f"figures.py: no figure for analysis '{analysis}' (model '{model}'): "
                     f"add scripts/figlib/{analysis}.py")
        mod.draw(f, out)
    print(f"figures.py: wrote {out}")


if __name__ == "__main__":
    main()
