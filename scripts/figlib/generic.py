"""The figure for any result file, chosen from the grid's shape (scripts/figures.py uses it for
every analysis without a paper figure, for shard and unfinished files, and whenever a paper
module's fits() refuses the grid):

- no varying axis: the values as text;
- one varying axis: lines (one panel per field), failed points marked by reason along the
  bottom edge;
- two: heat maps, failed points filled by reason, with a legend;
- three or more: small multiples over the third (and fourth) axis with one colour scale per
  field across the panels;
- zip and random grids: scatter plots over the first two varying axes, never lines (up to
  MAX_LISTED points: one labelled column per point instead).

lambda-like fields (lambda_max, *_lmax) use a logarithmic diverging scale centred on 1 (blue
stable, red unstable) and the lambda = 1 contour where neighbouring computed points straddle 1;
a stability job with `boundaries = 1` also gets its located boundaries as markers by type on
heat maps whose x or y axis is the grid's fastest axis, and with `boundaries = 2` those along
the second-fastest axis too (figlib/boundaries.py).
Shard files draw the other shards' points as "not in this shard"; pending points are left
white and counted. Axes in the job's written units, enumerated axes by choice name.

draw(h5file_or_File, out_png, fields=None)."""
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import FuncFormatter, MaxNLocator  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402
import boundaries as bd  # noqa: E402

# The fields an analysis is about (first ones first); "name[-1]": the last finite entry of a
# per-point history. Analyses not listed: their scalar fields minus bookkeeping.
PRIMARY = {
    "stability": ["lambda_max"],
    "trajopt_stability": ["lambda_max"],
    "map": ["next_*"],
    "robustness": ["delta_max"],
    "recovery": ["steps_to_recover", "max_error"],
    "convergence": ["J_final"],
    "vpp_control": ["open_lmax", "cl_deadbeat_nominal_lmax", "cl_lqr_nominal_lmax"],
    "aslip_feasibility": ["feasible", "theta_td_sym"],
    "aslip_error": ["mean_pe_x", "mean_pe_y", "mean_pe_xdot"],
    "foothold": ["mean_error", "n_failures"],
    "response": ["apex_*[-1]"],
    "trajopt": ["cost", "f_max"],
}
BOOKKEEPING = re.compile(r"^(n_valid.*|newton_iterations|residual|evaluations|.*_cpu.*|"
                         r"riccati_residual|history_count|traj_count|ctrb_.*|opt_status)$")
MAX_FIELDS = 4
MAX_PANELS = 8
MAX_LISTED = 12  # zip / random grids this small: one labelled column per point

FAIL_COLOURS = ["0.35", "#a0522d", "#e377c2", "0.7", "#6a3d9a", "#bcbd22", "#000000", "#ff7f0e"]
FAIL_MARKERS = ["x", "v", "s", "D", "P", "*", "<", ">"]
NOT_IN_SHARD_COLOUR = "0.9"


def _lambda_like(name):
    return name == "lambda_max" or name.endswith("_lmax") or name.startswith("lambda_max")


def choose_fields(f, wanted=None):
    """[(label, values with the grid's shape, unit, name)] of the fields to draw."""
    names = hh.field_names(f)
    analysis = hh.attr(f, "analysis")
    st = hh.status(f)
    specs = wanted or PRIMARY.get(analysis)
    out = []

    def add(spec):
        last = spec.endswith("[-1]")
        base = spec[:-4] if last else spec
        pat = re.compile("^" + re.escape(base).replace(r"\*", ".*") + "$")
        for n in names:
            if not pat.match(n) or any(o[3] == n for o in out):
                continue
            v, unit, doc = hh.field(f, n)
            extra = v.shape[st.ndim:]
            if last and len(extra) == 1:
                v = _last_finite(v)
                label = f"{n} (last)"
            elif extra:
                continue
            else:
                label = n
            out.append((label, v.reshape(st.shape), unit, n))

    for s in (specs or []):
        add(s)
    if not out:  # any scalar field that is not bookkeeping
        for n in names:
            if not BOOKKEEPING.match(n):
                add(n)
    return out[:MAX_FIELDS]


def _last_finite(v):
    flat = v.reshape(-1, v.shape[-1])
    res = np.full(flat.shape[0], np.nan)
    for i, row in enumerate(flat):
        ok = np.flatnonzero(np.isfinite(row))
        if ok.size:
            res[i] = row[ok[-1]]
    return res.reshape(v.shape[:-1])


# ---- status categories ---------------------------------------------------------------------

def categories(f, st):
    """[(code, label, colour, marker)] for every non-ok code present: failures by reason, then
    not in this shard, then pending."""
    names = hh.reason_names(f)
    out = []
    fails = sorted(int(c) for c in np.unique(st) if c > 0)
    for i, c in enumerate(fails):
        n = int((st == c).sum())
        out.append((c, f"failed: {names.get(c, c)} ({n})", FAIL_COLOURS[i % len(FAIL_COLOURS)],
                    FAIL_MARKERS[i % len(FAIL_MARKERS)]))
    n = int((st == hh.NOT_IN_SHARD).sum())
    if n:
        out.append((hh.NOT_IN_SHARD, f"not in this shard ({n})", NOT_IN_SHARD_COLOUR, "."))
    n = int((st == hh.PENDING).sum())
    if n:
        out.append((hh.PENDING, f"pending ({n})", "white", "."))
    return out


# ---- colour scales -------------------------------------------------------------------------

def norm_for(name, values, unit=""):
    """(norm, cmap, colour-bar label suffix) shared by every panel of one field."""
    fin = values[np.isfinite(values)]
    if _lambda_like(name):
        return lambda_norm(fin), plt.get_cmap("RdBu_r").copy(), \
            " (log; blue < 1 stable, red > 1 unstable)"
    if not unit and fin.size and np.all(np.isin(fin, (0.0, 1.0))):  # a flag (stable, ...)
        cmap = mcolors.ListedColormap(["#fdae61", "#2b83ba"])
        return mcolors.BoundaryNorm([-0.5, 0.5, 1.5], 2), cmap, " (0 = no, 1 = yes)"
    lo, hi = (float(fin.min()), float(fin.max())) if fin.size else (0.0, 1.0)
    if hi <= lo:
        lo, hi = lo - 0.5 * max(abs(lo), 1e-12), hi + 0.5 * max(abs(hi), 1e-12)
    return mcolors.Normalize(lo, hi), plt.get_cmap("viridis").copy(), ""


FLOOR, CEIL = 1e-3, 1e3  # a dead-beat 1e-16 is "zero", not 16 decades of colour


def lambda_norm(fin):
    """Diverging about lambda = 1 on a log scale, each side stretched to its own data range, so
    that a stable region with lambda in [0.8, 1) is as blue as an unstable one is red: log10 of
    [vmin, 1] maps to the lower half of the colours, of [1, vmax] to the upper half."""
    pos = fin[fin > 0]
    lo = float(np.clip(pos.min(), FLOOR, 0.99)) if pos.size and pos.min() < 0.99 else 0.99
    hi = float(np.clip(pos.max(), 1.01, CEIL)) if pos.size and pos.max() > 1.01 else 1.01
    if fin.size and fin.min() <= 0:
        lo = FLOOR
    a, b = -np.log10(lo), np.log10(hi)

    def forward(x):
        t = np.log10(np.clip(np.asarray(x, float), lo, hi))
        return np.where(t < 0, t / a, t / b)

    def inverse(y):
        y = np.asarray(y, float)
        return np.where(y < 0, 10 ** (y * a), 10 ** (y * b))

    n = mcolors.FuncNorm((forward, inverse), vmin=lo, vmax=hi, clip=True)
    n.lambda_scale = True
    return n


def is_lambda_norm(n):
    return getattr(n, "lambda_scale", False)


def _cbar(fig, mappable, axs, label, norm, values=None):
    extend = "neither"
    if values is not None and is_lambda_norm(norm):
        fin = values[np.isfinite(values)]
        lo, hi = bool((fin < norm.vmin).any()), bool((fin > norm.vmax).any())
        extend = {(True, True): "both", (True, False): "min", (False, True): "max"}.get((lo, hi), "neither")
    cb = fig.colorbar(mappable, ax=axs, shrink=0.9, extend=extend)
    cb.set_label(label, fontsize=8)
    if isinstance(norm, mcolors.BoundaryNorm):
        cb.set_ticks([0, 1])
    elif is_lambda_norm(norm):
        # Plain numbers, 1 always among them (10^-1-style labels hide where 1 is).
        lo, hi = np.log10(norm.vmin), np.log10(norm.vmax)
        t = sorted({float(f"{x:.2g}") for x in np.concatenate(
            [10 ** np.linspace(lo, 0, 4), 10 ** np.linspace(0, hi, 4)])} | {1.0})
        t = [x for x in t if norm.vmin <= x <= norm.vmax]
        cb.set_ticks(t)
        cb.set_ticks([], minor=True)
        cb.set_ticklabels([f"{x:g}" for x in t])
    return cb


# ---- axis geometry -------------------------------------------------------------------------

def _is_log(v):
    v = np.sort(np.asarray(v, float))
    if v.size < 3 or v[0] <= 0 or v[-1] / v[0] < 5:  # geometric over at least a factor 5
        return False
    r = np.diff(np.log(v))
    return np.allclose(r, r[0], rtol=0.05)  # rounded written lists (10, 13.3, 17.8, ...) too


def _positions(a):
    """(positions to draw at, edges, log?) of an axis; enumerated axes at 0..n-1."""
    v = np.arange(len(a["values"]), dtype=float) if a["labels"] else np.asarray(a["values"])
    log = not a["labels"] and _is_log(v)
    w = np.log(v) if log else v
    if w.size == 1:
        e = np.array([w[0] - 0.5, w[0] + 0.5])
    else:
        mid = 0.5 * (w[1:] + w[:-1])
        e = np.concatenate([[w[0] - (mid[0] - w[0])], mid, [w[-1] + (w[-1] - mid[-1])]])
    return v, (np.exp(e) if log else e), log


def _label_axis(ax, a, which, log, small=False):
    setl = ax.set_xlabel if which == "x" else ax.set_ylabel
    setl(a["label"], fontsize=9)
    (ax.xaxis if which == "x" else ax.yaxis).set_major_locator(MaxNLocator(5 if small else 8))
    if log:
        (ax.set_xscale if which == "x" else ax.set_yscale)("log")
        (ax.xaxis if which == "x" else ax.yaxis).set_major_formatter(
            FuncFormatter(lambda v, _: f"{v:g}"))
    if not a["labels"] and not log and 1 < len(a["values"]) <= 10:
        # A short axis: ticks at the grid values themselves (uneven lists read right).
        t = list(a["values"])
        (ax.set_xticks if which == "x" else ax.set_yticks)(t)
        (ax.set_xticklabels if which == "x" else ax.set_yticklabels)(
            [f"{x:.4g}" for x in t], fontsize=8, rotation=30 if which == "x" and small else 0)
    if a["labels"]:
        n = len(a["values"])
        names = [hh.axis_value_text(a, i) for i in range(n)]
        if which == "x":
            ax.set_xticks(range(n))
            ax.set_xticklabels(names, rotation=30 if n > 3 else 0, fontsize=8)
        else:
            ax.set_yticks(range(n))
            ax.set_yticklabels(names, fontsize=8)


def _sorted_axes(axs, arrays, st):
    """Axes with increasing values (arrays and status reordered alike)."""
    for d, a in enumerate(axs):
        if a["labels"]:
            continue
        o = np.argsort(a["values"], kind="stable")
        if np.any(o != np.arange(o.size)):
            for k in ("values", "si"):
                a[k] = a[k][o]
            arrays = [np.take(x, o, axis=d) for x in arrays]
            st = np.take(st, o, axis=d)
    return axs, arrays, st


# ---- the drawings --------------------------------------------------------------------------

def draw(h5file, out_png, fields=None):
    f = hh.open_file(h5file)
    st = hh.status(f)
    flds = choose_fields(f, fields)
    axs = hh.grid_axes(f)
    mode = hh.grid_mode(f)
    what = f"{hh.attr(f, 'analysis')} of {hh.attr(f, 'model')}"
    shard = int(f.attrs.get("shard_count", 0) or 0)
    note = f" [shard {int(f.attrs.get('shard_index', 0))}/{shard}]" if shard else ""
    if not flds:
        return _text_only(f, out_png, "no drawable fields" + note, st)
    if mode != "cartesian":
        vary = [a for a in axs if np.unique(a["values"]).size > 1]
        if st.size <= MAX_LISTED:
            return _point_list(f, out_png, vary, flds, st, what + note)
        return _scatter(f, out_png, vary, flds, st, what + note)
    vary = [i for i, a in enumerate(axs) if len(a["values"]) > 1]
    # Drop single-valued axes (their value goes into the title).
    squeeze = tuple(i for i, a in enumerate(axs) if len(a["values"]) == 1)
    st2 = st.squeeze(axis=squeeze) if squeeze else st
    vals = [v.squeeze(axis=squeeze) if squeeze else v for _, v, _, _ in flds]
    vaxes = [dict(axs[i]) for i in vary]
    # Located boundaries (crossing positions along the fastest axis, and with boundaries = 2
    # the second-fastest, in the axis' written unit), squeezed and sorted with the fields.
    dirs = _boundary_arrays(f, axs, vary)
    extra = [v.squeeze(axis=squeeze) if squeeze else v for _, p, k in dirs for v in (p, k)]
    vaxes, vals, st2 = _sorted_axes(vaxes, vals + extra, st2)
    bnd = [(vary.index(g), vals[len(flds) + 2 * n], vals[len(flds) + 2 * n + 1])
           for n, (g, _, _) in enumerate(dirs)] or None
    vals = vals[:len(flds)]
    flds = [(l, v, u, n) for (l, _, u, n), v in zip(flds, vals)]
    if not vaxes:
        return _text_only(f, out_png, what + note, st, flds)
    if len(vaxes) == 1:
        return _lines(f, out_png, vaxes[0], flds, st2, what + note)
    return _maps(f, out_png, vaxes, flds, st2, what + note, bnd)


def _boundary_arrays(f, axs, vary):
    """Per located boundary direction (the fastest axis; with boundaries = 2 also the
    second-fastest): (grid axis, crossing position in that axis' written unit, type code),
    grid-shaped; none for an axis not drawn as an increasing axis."""
    out = []
    for g, prefix, present in ((len(axs) - 1, "boundary_", bd.has_boundaries(f)),
                               (len(axs) - 2, "boundary2_", bd.has_cross(f))):
        if not present or g < 0 or g not in vary:
            continue
        w = np.asarray(axs[g]["values"], float)
        if axs[g]["labels"] or w.size < 2 or not np.all(np.diff(w) > 0):
            continue
        off = f["/results/" + prefix + "offset"][()]
        kind = f["/results/" + prefix + "type"][()]
        c = np.arange(w.size)
        shape = [1] * off.ndim
        shape[g] = w.size
        lo = w[c].reshape(shape)
        hi = w[np.minimum(c + 1, w.size - 1)].reshape(shape)
        pos = lo + off * (hi - lo)  # broadcast along axis g
        out.append((g, np.where(np.isfinite(off), pos, np.nan),
                    np.where(np.isfinite(off), kind, np.nan)))
    return out


def _finish(fig, f, what, out_png, width):
    fig.suptitle(hh.title(f, what, width_inches=width, fontsize=9), fontsize=9)
    fig.savefig(out_png, dpi=110, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)


def _fail_legend(fig, cats, kind):
    if not cats:
        return
    if kind == "patch":
        h = [Patch(facecolor=c, edgecolor="0.5", label=lab) for _, lab, c, _ in cats]
    else:
        h = [Line2D([], [], ls="", marker=m, color=c if c != "white" else "0.6", label=lab)
             for _, lab, c, m in cats]
    # Below the axes (matplotlib 3.6 has no "outside" legends; savefig's tight bbox keeps it).
    fig.legend(handles=h, loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=min(4, len(h)),
               fontsize=8, frameon=False)


def _text_only(f, out_png, what, st, flds=()):
    fig = plt.figure(figsize=(6.5, 3), layout="constrained")
    lines = [f"{n}: " + ", ".join(f"{x:.6g}" for x in np.ravel(v)) + (f" {u}" if u else "")
             for n, v, u, _ in flds]
    counts = ", ".join(f"{n}: {c}" for _, n, c in hh.status_counts(f))
    fig.text(0.5, 0.5, "\n".join(lines + [f"status: {counts}"]), ha="center", va="center",
             fontsize=9)
    _finish(fig, f, what, out_png, 6.5)


def _lines(f, out_png, a, flds, st, what):
    n = len(flds)
    width = min(4.2 * n + 1.5, 16)
    fig, axs = plt.subplots(1, n, figsize=(width, 4.2), squeeze=False, layout="constrained")
    x, _, log = _positions(a)
    cats = categories(f, st)
    for ax, (label, v, unit, name) in zip(axs[0], flds):
        ax.plot(x, v, ".-", color="C0", lw=1.2, ms=5)
        if _lambda_like(name):
            ax.axhline(1.0, color="red", lw=0.8, ls="--")
            fin = v[np.isfinite(v) & (v > 0)]
            if fin.size and fin.max() / max(fin.min(), 1e-300) > 30:
                ax.set_yscale("log")
        for c, _, col, m in cats:
            sel = st == c
            if c == hh.PENDING or not sel.any():
                continue
            # Along the bottom edge: failures have no value to draw at.
            ax.plot(x[sel], np.full(sel.sum(), 0.03), ls="", marker=m, ms=6,
                    color=col if col != NOT_IN_SHARD_COLOUR else "0.6",
                    transform=ax.get_xaxis_transform(), clip_on=False)
        ax.set_ylabel(label + (f" [{unit}]" if unit else ""), fontsize=9)
        _label_axis(ax, a, "x", log)
        ax.grid(alpha=0.3)
    _fail_legend(fig, cats, "marker")
    _finish(fig, f, what, out_png, width)


def _maps(f, out_png, vaxes, flds, st, what, bnd=None):
    """Heat maps over the two longest varying axes; small multiples over the rest."""
    order = sorted(range(len(vaxes)), key=lambda i: -len(vaxes[i]["values"]))
    ix, iy = sorted(order[:2])  # keep grid order: earlier axis on x
    rest = [i for i in range(len(vaxes)) if i not in (ix, iy)]
    panel_axis = rest[0] if rest else None
    row_axis = rest[1] if len(rest) > 1 and len(flds) == 1 else None
    fixed = [i for i in rest if i not in (panel_axis, row_axis)]
    notes = []
    index = [slice(None)] * len(vaxes)
    for i in fixed:  # more axes than a page holds: a middle slice, said in the title
        k = len(vaxes[i]["values"]) // 2
        index[i] = k
        notes.append(f"{vaxes[i]['name']}={hh.axis_value_text(vaxes[i], k)}")

    def pick(n):
        return list(range(n)) if n <= MAX_PANELS else sorted(
            set(np.linspace(0, n - 1, MAX_PANELS).round().astype(int)))

    cols = pick(len(vaxes[panel_axis]["values"])) if panel_axis is not None else [None]
    rows_sel = pick(len(vaxes[row_axis]["values"])) if row_axis is not None else [None]
    if panel_axis is not None and len(cols) < len(vaxes[panel_axis]["values"]):
        notes.append(f"{len(cols)} of {len(vaxes[panel_axis]['values'])} {vaxes[panel_axis]['name']} values")
    panels = [(r, c) for r in rows_sel for c in cols]
    nrow = len(flds) * len(rows_sel)
    ncol = len(cols)
    ax_x, ax_y = vaxes[ix], vaxes[iy]
    xpos, xe, xlog = _positions(ax_x)
    ypos, ye, ylog = _positions(ax_y)
    pw = 3.6 if ncol > 1 else 5.2
    width = min(pw * ncol + 1.6, 22)
    height = min(3.2 * nrow + 1.6, 26)
    fig, axs = plt.subplots(nrow, ncol, figsize=(width, height), squeeze=False,
                            layout="constrained", sharex=True, sharey=True)
    cats = categories(f, st)
    fail_cmap = mcolors.ListedColormap([c for _, _, c, _ in cats] or ["white"])
    fail_code = {c: k for k, (c, _, _, _) in enumerate(cats)}

    def sl(arr, r, c):
        idx = list(index)
        if panel_axis is not None:
            idx[panel_axis] = c
        if row_axis is not None:
            idx[row_axis] = r
        sub = arr[tuple(idx)]
        # Remaining dims are (ix, iy) in grid order; draw x along columns.
        return sub.T if ix < iy else sub

    for fi, (label, v, unit, name) in enumerate(flds):
        norm, cmap, suffix = norm_for(name, v if not fixed else v[tuple(index)], unit)
        cmap.set_bad("white")
        row_axes = []
        for pi, (r, c) in enumerate(panels):
            ri = fi * len(rows_sel) + (rows_sel.index(r) if r is not None else 0)
            ax = axs[ri, cols.index(c) if c is not None else 0]
            row_axes.append(ax)
            z = sl(v, r, c)
            s = sl(st, r, c)
            plot_z = z
            if is_lambda_norm(norm):
                plot_z = np.where((s == hh.OK) & np.isfinite(z), np.maximum(z, norm.vmin), np.nan)
            m = ax.pcolormesh(xe, ye, np.ma.masked_invalid(plot_z), cmap=cmap, norm=norm,
                              shading="flat")
            if cats:
                code = np.full(s.shape, np.nan)
                for cc, k in fail_code.items():
                    code[s == cc] = k
                ax.pcolormesh(xe, ye, np.ma.masked_invalid(code), cmap=fail_cmap,
                              vmin=-0.5, vmax=len(cats) - 0.5, shading="flat",
                              edgecolors="face", linewidth=0)
            if _lambda_like(name):
                _contour1(ax, xpos, ypos, z, s)
                if bnd is not None and name == "lambda_max":
                    _boundary_markers(ax, [(d, sl(p, r, c), sl(k, r, c)) for d, p, k in bnd],
                                      xpos, ypos, ix, iy, legend=pi == 0)
            head = []
            if r is not None:
                head.append(f"{vaxes[row_axis]['name']} = {hh.axis_value_text(vaxes[row_axis], r)}")
            if c is not None:
                head.append(f"{vaxes[panel_axis]['name']} = {hh.axis_value_text(vaxes[panel_axis], c)}")
            ax.set_title((label + "\n" if len(flds) > 1 or not head else "") + ", ".join(head),
                         fontsize=9)
            if ri == nrow - 1:
                _label_axis(ax, ax_x, "x", xlog, small=ncol > 1)
            if cols.index(c) == 0 if c is not None else True:
                _label_axis(ax, ax_y, "y", ylog, small=nrow > 1)
        _cbar(fig, m, row_axes, label + (f" [{unit}]" if unit else "") + suffix, norm, v)
    _fail_legend(fig, cats, "patch")
    if notes:
        what = what + " (" + "; ".join(notes) + ")"
    _finish(fig, f, what, out_png, width)


def _boundary_markers(ax, dirs, xpos, ypos, ix, iy, legend):
    """Markers at the located boundaries of one panel: per direction (the drawn axis it runs
    along, positions, types; [y, x] like the map)."""
    shown = set()
    for d, bx, bt in dirs:
        if d not in (ix, iy):
            continue
        for t in sorted(bd.STYLE):
            rows, cols = np.nonzero(bt == t)
            if not rows.size:
                continue
            xs = xpos[cols] if d == iy else bx[rows, cols]
            ys = bx[rows, cols] if d == iy else ypos[rows]
            bd.draw(ax, xs, ys, t, size=14 if rows.size < 200 else 5, labelled=t not in shown)
            shown.add(t)
    if legend and shown:
        ax.legend(loc="best", fontsize=7, framealpha=0.8)


def _contour1(ax, x, y, z, s):
    """The lambda = 1 line, only where the grid resolves it: at least 4 x 4 points and computed
    neighbours on both sides of 1 (masked cells end the line instead of bridging a gap)."""
    if len(x) < 4 or len(y) < 4:
        return
    zz = np.where((s == hh.OK) & np.isfinite(z), z, np.nan)
    if not (np.nanmin(zz) < 1 < np.nanmax(zz)) if np.isfinite(zz).any() else True:
        return
    ax.contour(x, y, np.ma.masked_invalid(zz), levels=[1.0], colors="k", linewidths=1.0)


def _point_list(f, out_png, vary, flds, st, what):
    """A short list of points (zip grid): each point a labelled column, values as markers."""
    n = len(flds)
    width = min(3.2 * n + 2.0, 16)
    fig, axs = plt.subplots(1, n, figsize=(width, 4.2), squeeze=False, layout="constrained")
    st = st.reshape(-1)
    cats = categories(f, st)
    names = [", ".join(f"{a['name']}={hh.axis_value_text(a, i)}" for a in vary) or f"point {i}"
             for i in range(st.size)]
    x = np.arange(st.size)
    for ax, (label, v, unit, name) in zip(axs[0], flds):
        v = v.reshape(-1)
        ax.plot(x, v, "o", ls="", color="C0")
        for c, _, col, m in cats:
            sel = st == c
            if c != hh.PENDING and sel.any():
                ax.plot(x[sel], np.full(sel.sum(), 0.03), ls="", marker=m, color=col,
                        transform=ax.get_xaxis_transform(), clip_on=False)
        if _lambda_like(name):
            ax.axhline(1.0, color="red", lw=0.8, ls="--")
        ax.set_xticks(x)
        ax.set_xticklabels(names, rotation=30 if st.size > 2 or len(names[0]) > 14 else 0,
                           ha="right" if st.size > 2 or len(names[0]) > 14 else "center",
                           fontsize=8)
        ax.set_xlim(-0.5, st.size - 0.5)
        ax.set_ylabel(label + (f" [{unit}]" if unit else ""), fontsize=9)
        ax.grid(alpha=0.3, axis="y")
    _fail_legend(fig, cats, "marker")
    _finish(fig, f, what + f", {hh.grid_mode(f)} grid of {st.size} points", out_png, width)


def _scatter(f, out_png, vary, flds, st, what):
    """Zip / random grids: points, never lines through samples."""
    n = len(flds)
    width = min(4.6 * n + 1.5, 18)
    fig, axs = plt.subplots(1, n, figsize=(width, 4.4), squeeze=False, layout="constrained")
    cats = categories(f, st)
    st = st.reshape(-1)
    notes = []
    for ax, (label, v, unit, name) in zip(axs[0], flds):
        v = v.reshape(-1)
        lab = label + (f" [{unit}]" if unit else "")
        if len(vary) >= 2:
            ax_x, ax_y = vary[0], vary[1]
            xv, yv = (np.asarray(a["values"]).reshape(-1) for a in (ax_x, ax_y))
            norm, cmap, suffix = norm_for(name, v, unit)
            ok = (st == hh.OK) & np.isfinite(v)
            cv = np.maximum(v[ok], norm.vmin) if is_lambda_norm(norm) else v[ok]
            sc = ax.scatter(xv[ok], yv[ok], c=cv, cmap=cmap, norm=norm, s=14, edgecolors="none")
            _cbar(fig, sc, ax, lab + suffix, norm, v[ok])
            for c, _, col, m in cats:
                sel = st == c
                if c != hh.PENDING and sel.any():
                    ax.scatter(xv[sel], yv[sel], marker=m, s=14, linewidths=0.8,
                               color=col if col != NOT_IN_SHARD_COLOUR else "0.75")
            _label_axis(ax, ax_x, "x", _is_log(xv))
            _label_axis(ax, ax_y, "y", _is_log(yv))
            if len(vary) > 2:
                notes = [f"{', '.join(a['name'] for a in vary[2:])} not shown"]
        elif len(vary) == 1:
            xv = np.asarray(vary[0]["values"]).reshape(-1)
            ok = st == hh.OK
            ax.plot(xv[ok], v[ok], ".", ms=5, ls="")
            for c, _, col, m in cats:
                sel = st == c
                if c != hh.PENDING and sel.any():
                    ax.plot(xv[sel], np.full(sel.sum(), 0.03), ls="", marker=m, color=col,
                            transform=ax.get_xaxis_transform(), clip_on=False)
            if _lambda_like(name):
                ax.axhline(1.0, color="red", lw=0.8, ls="--")
            ax.set_ylabel(lab, fontsize=9)
            _label_axis(ax, vary[0], "x", _is_log(xv))
        else:
            ax.plot(np.arange(v.size), v, ".", ls="")
            ax.set_xlabel("point")
            ax.set_ylabel(lab, fontsize=9)
        ax.set_title(label, fontsize=9)
        ax.grid(alpha=0.3)
    _fail_legend(fig, cats, "marker")
    if notes:
        what += " (" + "; ".join(notes) + ")"
    _finish(fig, f, what + f", {hh.grid_mode(f)} grid of {st.size} points", out_png, width)


if __name__ == "__main__":
    draw(sys.argv[1], sys.argv[2])
