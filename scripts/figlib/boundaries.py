"""Stability boundaries of a `stability` job with `boundaries = 1` (issue 17, docs/SCHEMA.md):
per point, the crossing of lambda_max = 1 between it and its right neighbour along the fastest
(last) grid axis, as `boundary_offset` (fraction of the way) and `boundary_type` (1 fold,
-1 period doubling, 2 Neimark-Sacker, 0 jump); with `boundaries = 2` also between it and its
neighbour along the second-fastest axis, as `boundary2_offset` and `boundary2_type`.

points(f, fast): {type code: (fast-axis values, index tuples of the other axes)} in SI;
points_across(f, cross): the same along the second-fastest axis;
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


def has_cross(f):
    return "boundary2_offset" in f["results"] and "boundary2_type" in f["results"]


def _crossings(f, prefix, values, axis):
    off = f["/results/" + prefix + "offset"][()]
    kind = f["/results/" + prefix + "type"][()]
    values = np.asarray(values, dtype=float)
    out = {}
    found = np.argwhere(np.isfinite(off) & np.isfinite(kind))
    axis = axis % off.ndim
    for t in sorted(STYLE):
        sel = found[kind[tuple(found.T)] == t]
        if not len(sel):
            continue
        c = sel[:, axis]
        v = values[c] + off[tuple(sel.T)] * (values[c + 1] - values[c])
        out[t] = (v, tuple(np.delete(sel, axis, axis=1).T))
    return out


def points(f, fast_values):
    """Boundaries as {type: (x, idx)}: x the fast-axis value of each crossing, idx the index
    arrays of the leading (slower) axes, one per crossing."""
    return _crossings(f, "boundary_", fast_values, -1)


def points_across(f, cross_values):
    """Boundaries along the second-fastest axis as {type: (y, idx)}: y that axis' value at each
    crossing, idx the index arrays of the other axes (the fastest one last)."""
    return _crossings(f, "boundary2_", cross_values, -2)


def draw(ax, xs, ys, kind, size=6, labelled=True):
    marker, colour, label = STYLE[kind]
    ax.scatter(xs, ys, s=size, marker=marker, c=colour, linewidths=0.6,
               label=label if labelled else None, zorder=3)
