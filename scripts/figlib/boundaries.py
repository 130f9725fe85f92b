"""Stability boundaries of a `stability` job with `boundaries = 1` (issue 17, docs/SCHEMA.md):
per point, the crossing of lambda_max = 1 between it and its right neighbour along the fastest
(last) grid axis, as `boundary_offset` (fraction of the way) and `boundary_type` (1 fold,
-1 period doubling, 2 Neimark-Sacker, 0 jump).

points(f): {type code: (fast-axis values, index tuples of the other axes)} in SI;
draw(ax, xs, ys, kind): markers over a map; STYLE: marker, colour and label per type."""
import numpy as np

STYLE = {
    1: ("^", "#d62728", "fold (+1)"),
    -1: ("o", "#ff7f0e", "period doubling (-1)"),
    2: ("s", "#e377c2", "Neimark-Sacker (complex pair)"),
    0: ("x", "0.4", "jump (no continuous crossing)"),
}


def has_boundaries(f):
    return "boundary_offset" in f["results"] and "boundary_type" in f["results"]


def points(f, fast_values):
    """Boundaries as {type: (x, idx)}: x the fast-axis value of each crossing, idx the index
    arrays of the leading (slower) axes, one per crossing."""
    off = f["/results/boundary_offset"][()]
    kind = f["/results/boundary_type"][()]
    fast = np.asarray(fast_values, dtype=float)
    out = {}
    found = np.argwhere(np.isfinite(off) & np.isfinite(kind))
    for t in sorted(STYLE):
        sel = found[kind[tuple(found.T)] == t]
        if not len(sel):
            continue
        c = sel[:, -1]
        x = fast[c] + off[tuple(sel.T)] * (fast[c + 1] - fast[c])
        out[t] = (x, tuple(sel[:, :-1].T))
    return out


def draw(ax, xs, ys, kind, size=6):
    marker, colour, label = STYLE[kind]
    ax.scatter(xs, ys, s=size, marker=marker, c=colour, linewidths=0.6, label=label, zorder=3)
