#!/usr/bin/python3
"""Compare two hopstab result files bit for bit, provenance and timings excepted.

usage: h5compare.py A.h5 B.h5 [--ignore PATH ...] [--quiet] [--max-diffs N]

Exit status 0 iff the two files hold the same tree of groups and datasets, and every
dataset (dtype, shape, raw bytes) and every attribute (name, dtype, shape, value) is
identical, except for everything at or below /provenance (timestamps, wall times, threads,
host, command) and /timings (run-dependent fields: timings, CPU times). Floating-point values are compared by their bit patterns, so NaN == NaN
when the patterns agree, and -0.0 != 0.0. Object references (the DIMENSION_LIST /
REFERENCE_LIST attributes of HDF5 dimension scales) are compared by the path of the object
they point to, not by file address, since addresses are not part of the file's meaning.

Exit status 1: the files differ (the differences are printed, one per line);
2: bad usage or a file cannot be opened.
"""

import python_env  # re-runs under /usr/bin/python3, or one line naming what is missing

python_env.require('h5py', 'numpy')

import argparse
import sys

import h5py
import numpy as np

PROVENANCE = "/provenance"
TIMINGS = "/timings"  # run-dependent fields: not part of a result's identity either


def _ignored(path, ignore):
    for p in ignore:
        if path == p or path.startswith(p.rstrip("/") + "/"):
            return True
    return False


def _deref(f, ref):
    if not ref:
        return "<null reference>"
    try:
        return f[ref].name
    except Exception as e:  # a dangling reference is a difference worth seeing
        return "<bad reference: %s>" % e


def _normalize(f, value):
    """Turns an attribute value into something comparable across files:
    references become target paths; numeric arrays become (dtype, shape, bytes)."""
    if isinstance(value, h5py.Reference):
        return ("ref", _deref(f, value))
    if isinstance(value, (bytes, str)):
        return ("str", value)
    if isinstance(value, np.ndarray):
        dt = value.dtype
        if dt.names:  # compound, e.g. REFERENCE_LIST = (dataset ref, dimension)
            rows = []
            for row in value.reshape(-1):
                rows.append(tuple(_normalize(f, row[n]) for n in dt.names))
            return ("compound", str(dt.names), value.shape, tuple(rows))
        if dt.kind == "O":
            return ("objarray", value.shape,
                    tuple(_normalize(f, v) for v in value.reshape(-1)))
        return ("array", dt.str, value.shape, np.ascontiguousarray(value).tobytes())
    if isinstance(value, np.generic):
        return ("scalar", value.dtype.str, value.tobytes())
    return ("other", repr(value))


def _show(value, limit=120):
    s = repr(value)
    return s if len(s) <= limit else s[:limit] + "..."


def _attr_dtype(obj, name):
    try:
        return str(obj.attrs.get_id(name).dtype)
    except Exception:
        return "?"


def _compare_attrs(fa, fb, oa, ob, path, diffs):
    na, nb = set(oa.attrs.keys()), set(ob.attrs.keys())
    for n in sorted(na - nb):
        diffs.append("%s: attribute %r only in A" % (path, n))
    for n in sorted(nb - na):
        diffs.append("%s: attribute %r only in B" % (path, n))
    for n in sorted(na & nb):
        da, db = _attr_dtype(oa, n), _attr_dtype(ob, n)
        if da != db:
            diffs.append("%s: attribute %r dtype %s vs %s" % (path, n, da, db))
            continue
        va, vb = _normalize(fa, oa.attrs[n]), _normalize(fb, ob.attrs[n])
        if va != vb:
            diffs.append("%s: attribute %r differs: %s vs %s" %
                         (path, n, _show(oa.attrs[n]), _show(ob.attrs[n])))


def _first_differences(a, b, k=3):
    """Describes the first k differing elements of two same-shape arrays (by bit pattern)."""
    ua = a.reshape(-1).view(np.uint8).reshape(a.size, -1) if a.size else a
    ub = b.reshape(-1).view(np.uint8).reshape(b.size, -1) if b.size else b
    bad = np.nonzero(np.any(ua != ub, axis=1))[0]
    out = []
    for i in bad[:k]:
        idx = np.unravel_index(i, a.shape)
        out.append("%s: %r vs %r" % (tuple(int(x) for x in idx), a.reshape(-1)[i],
                                     b.reshape(-1)[i]))
    return len(bad), out


def _compare_dataset(fa, fb, da, db, path, diffs):
    if da.dtype != db.dtype:
        diffs.append("%s: dtype %s vs %s" % (path, da.dtype, db.dtype))
        return
    if da.shape != db.shape:
        diffs.append("%s: shape %s vs %s" % (path, da.shape, db.shape))
        return
    a, b = da[()], db[()]
    if da.dtype.kind == "O" or da.dtype.names:
        if _normalize(fa, np.asarray(a)) != _normalize(fb, np.asarray(b)):
            diffs.append("%s: contents differ" % path)
        return
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    if a.tobytes() != b.tobytes():
        if a.ndim == 0:
            diffs.append("%s: value %r vs %r" % (path, a, b))
        else:
            n, first = _first_differences(a, b)
            diffs.append("%s: %d of %d elements differ (bit patterns); first: %s" %
                         (path, n, a.size, "; ".join(first)))


def _kind(obj):
    if isinstance(obj, h5py.Group):
        return "group"
    if isinstance(obj, h5py.Dataset):
        return "dataset"
    return type(obj).__name__


def compare(path_a, path_b, ignore=(PROVENANCE, TIMINGS)):
    """Returns the list of differences (empty when equal)."""
    diffs = []
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:

        def walk(ga, gb, path):
            if _ignored(path, ignore):
                return
            _compare_attrs(fa, fb, ga, gb, path, diffs)
            ka, kb = set(ga.keys()), set(gb.keys())
            for k in sorted(ka | kb):
                child = (path.rstrip("/") + "/" + k)
                if _ignored(child, ignore):
                    continue
                if k not in kb:
                    diffs.append("%s: only in A" % child)
                    continue
                if k not in ka:
                    diffs.append("%s: only in B" % child)
                    continue
                oa, ob = ga[k], gb[k]
                if _kind(oa) != _kind(ob):
                    diffs.append("%s: %s vs %s" % (child, _kind(oa), _kind(ob)))
                    continue
                if isinstance(oa, h5py.Group):
                    walk(oa, ob, child)
                else:
                    _compare_attrs(fa, fb, oa, ob, child, diffs)
                    _compare_dataset(fa, fb, oa, ob, child, diffs)

        walk(fa, fb, "/")
    return diffs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--ignore", action="append", default=[],
                    help="another group/dataset path to skip (besides /provenance, /timings)")
    ap.add_argument("--quiet", action="store_true", help="print nothing, just set the exit status")
    ap.add_argument("--max-diffs", type=int, default=50, help="print at most this many differences")
    args = ap.parse_args(argv)
    try:
        diffs = compare(args.a, args.b, ignore=[PROVENANCE, TIMINGS] + args.ignore)
    except (OSError, KeyError) as e:
        print("h5compare: %s" % e, file=sys.stderr)
        return 2
    if diffs:
        if not args.quiet:
            for d in diffs[:args.max_diffs]:
                print(d)
            if len(diffs) > args.max_diffs:
                print("... and %d more differences" % (len(diffs) - args.max_diffs))
            print("h5compare: %s and %s differ (%d differences outside %s)" %
                  (args.a, args.b, len(diffs), "/provenance and /timings"))
        return 1
    if not args.quiet:
        print("h5compare: %s and %s are identical outside /provenance and /timings" %
              (args.a, args.b))
    return 0


if __name__ == "__main__":
    sys.exit(main())
