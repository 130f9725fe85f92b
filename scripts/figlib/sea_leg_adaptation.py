"""Figures for the `sea_leg_adaptation` analysis (Hutter, Remy & Siegwart), chosen by the grid:

- update_k and mu axes (jobs/sea_leg_fig6.ini): Fig. 6, (a) jumps until the slip stops and until
  the apex height settles, (b) the largest slip speed while adapting, against k, one line per mu;
- an omega_knee axis (jobs/sea_leg_fig7.ini): Fig. 7, (a) horizontal foot motion and (b) hip
  motor angle from touch-down of the last recorded jump, one line per knee-thrust speed;
- a start_clearance axis (jobs/sea_leg_fig8.ini): Fig. 8, knee angle against knee rate over
  the consecutive recorded jumps, one panel per start;
- otherwise (jobs/sea_leg_fig5.ini, recovery, uneven ground, the smoke job), per point (at most
  8): Fig. 5, the foot point's horizontal motion from touch-down, one line per adaptation
  iteration, when the traces have more than one sample; else the apex height and slip per jump.

The histories keep what a failed point completed (`valid` jumps), so they are drawn from the raw
datasets up to `valid`. draw(h5file_or_File, out_png)."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402

MAX_PANELS = 8


def _kind(f):
    keys = hh.axis_keys(f)
    if hh.grid_mode(f) == "cartesian":
        if "update_k" in keys and "mu" in keys and len(keys) == 2:
            return "fig6"
        if keys == ["omega_knee"]:
            return "fig7"
        if keys == ["start_clearance"]:
            return "fig8"
    return "points"


def fits(f):
    if "foot_x" not in f["results"]:
        return "not a sea_leg_adaptation file (no foot_x)"
    if _kind(f) == "points":
        return hh.few_points(f, MAX_PANELS)
    return True


def _raw(f, name):
    return f["results"][name][()].astype(float)


def _sample_time(f):
    try:
        return float(f["options"]["model"].attrs.get("sample_time", 0.002))
    except (KeyError, TypeError, ValueError):
        return 0.002


def _points(f):
    """[(label, flat index)] of the grid points, labelled by their axis values."""
    ax = hh.grid_axes(f)
    shape = hh.status(f).shape
    out = []
    for flat in range(int(np.prod(shape))):
        idx = np.unravel_index(flat, shape) if shape else ()
        if hh.grid_mode(f) == "cartesian":
            parts = [f"{a['key'].split('.')[-1]} = {hh.axis_value_text(a, i)}"
                     for a, i in zip(ax, idx)]
        else:
            parts = [f"{a['key'].split('.')[-1]} = {hh.axis_value_text(a, flat)}" for a in ax]
        out.append((", ".join(parts) or "the point", flat))
    return out


def _per_point(f, name):
    """The field as [point, ...] (grid flattened)."""
    v = _raw(f, name)
    g = hh.status(f).ndim
    return v.reshape((-1,) + v.shape[g:])


def _fig6(f, out_png):
    ax = {a["key"].split(".")[-1]: a for a in hh.grid_axes(f)}
    k, mu = ax["update_k"]["values"], ax["mu"]["values"]
    order = [a["key"].split(".")[-1] for a in hh.grid_axes(f)]
    def grid(name):
        v = _raw(f, name)
        return v if order.index("update_k") == 0 else v.T
    conv, settle, vmax = grid("jumps_to_converge"), grid("settle_jumps"), grid("max_slip_speed")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    cmap = plt.get_cmap("viridis")
    for j, m in enumerate(mu):
        c = cmap(j / max(1, len(mu) - 1))
        a.plot(k, conv[:, j], "-o", ms=3, color=c, label=f"mu = {m:.2f}")
        a.plot(k, settle[:, j], "--", color=c, lw=1)
        b.plot(k, vmax[:, j], "-o", ms=3, color=c, label=f"mu = {m:.2f}")
    a.set_xlabel("update factor k")
    a.set_ylabel("jumps to converge")
    a.set_title("(a) slip stopped (solid; missing: never), apex settled (dashed)", fontsize=9)
    b.set_xlabel("update factor k")
    b.set_ylabel("largest slip speed while adapting [m/s]")
    b.set_yscale("log")
    b.set_title("(b) horizontal speed error during adaptation", fontsize=9)
    b.legend(fontsize=7, ncol=2)
    fig.suptitle(hh.title(f, "convergence against k (Fig. 6)", 11), fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def _last_valid(valid, n):
    return int(valid) - 1 if np.isfinite(valid) and valid >= 1 else n - 1


def _fig7(f, out_png):
    ts = _sample_time(f)
    xs, hm = _per_point(f, "foot_x"), _per_point(f, "hip_motor")
    valid, apex = _per_point(f, "valid").ravel(), _per_point(f, "apex_height")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.4))
    cmap = plt.get_cmap("plasma")
    pts = _points(f)
    for n, (lab, i) in enumerate(pts):
        j = _last_valid(valid[i], xs.shape[1])
        t = ts * np.arange(xs.shape[2])
        c = cmap(n / max(1, len(pts)))
        lab2 = f"{lab} (apex {apex[i, j]:.3f} m)"
        a.plot(t, 1e3 * xs[i, j], color=c, label=lab2)
        b.plot(t, np.degrees(hm[i, j]), color=c, label=lab2)
    a.set_xlabel("time from touch-down [s]")
    a.set_ylabel("horizontal foot motion [mm]")
    a.set_title("(a) foot point, last recorded jump", fontsize=9)
    a.legend(fontsize=7)
    b.set_xlabel("time from touch-down [s]")
    b.set_ylabel("hip motor angle [deg]")
    b.set_title("(b) hip motor trajectory", fontsize=9)
    fig.suptitle(hh.title(f, "three knee-thrust speeds (Fig. 7)", 11), fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def _fig8(f, out_png):
    gk, gkd = _per_point(f, "knee_angle"), _per_point(f, "knee_rate")
    valid = _per_point(f, "valid").ravel()
    pts = _points(f)
    fig, axs = plt.subplots(1, len(pts), figsize=(4.2 * len(pts) + 1, 4.2), squeeze=False)
    for a, (lab, i) in zip(axs[0], pts):
        nv = int(valid[i]) if np.isfinite(valid[i]) else gk.shape[1]
        cmap = plt.get_cmap("viridis")
        for j in range(nv):
            a.plot(np.degrees(gk[i, j]), np.degrees(gkd[i, j]), lw=1,
                   color=cmap(j / max(1, nv - 1)), label=f"jump {j}" if j in (0, nv - 1) else None)
        a.set_xlabel("knee angle gamma_K [deg]")
        a.set_ylabel("knee rate [deg/s]")
        a.set_title(lab, fontsize=9)
        a.legend(fontsize=7)
    fig.suptitle(hh.title(f, "knee limit cycle over consecutive jumps (Fig. 8)",
                          4.2 * len(pts) + 1), fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def _points_fig(f, out_png):
    ts = _sample_time(f)
    xs = _per_point(f, "foot_x")
    valid = _per_point(f, "valid").ravel()
    pts = _points(f)
    traces = xs.shape[2] > 1
    cols = min(4, len(pts))
    rows = (len(pts) + cols - 1) // cols
    fig, axs = plt.subplots(rows, cols, figsize=(3.6 * cols + 0.8, 3.4 * rows + 0.8),
                            squeeze=False)
    for a in axs.ravel()[len(pts):]:
        a.set_visible(False)
    apex, slip = _per_point(f, "apex_height"), _per_point(f, "slip")
    for a, (lab, i) in zip(axs.ravel(), pts):
        nv = int(valid[i]) if np.isfinite(valid[i]) else xs.shape[1]
        if traces:
            cmap = plt.get_cmap("viridis")
            t = ts * np.arange(xs.shape[2])
            for j in range(nv):
                a.plot(t, 1e3 * xs[i, j], lw=1, color=cmap(j / max(1, nv - 1)),
                       label=f"iteration {j}" if j < 4 or j == nv - 1 else None)
            a.set_xlabel("time from touch-down [s]")
            a.set_ylabel("horizontal foot motion [mm]")
            a.legend(fontsize=6)
        else:
            jumps = np.arange(nv)
            a.plot(jumps, apex[i, :nv], "-o", ms=3, label="apex height [m]")
            a.set_xlabel("jump")
            a.set_ylabel("apex height [m]")
            a2 = a.twinx()
            a2.plot(jumps, 1e3 * slip[i, :nv], "-s", ms=3, color="C3")
            a2.set_ylabel("slip [mm]", color="C3")
        a.set_title(lab, fontsize=8)
    what = ("foot point per adaptation iteration (Fig. 5)" if traces
            else "apex height and slip per jump")
    fig.suptitle(hh.title(f, what, 3.6 * cols + 0.8), fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def draw(h5file, out_png):
    f = hh.open_file(h5file)
    {"fig6": _fig6, "fig7": _fig7, "fig8": _fig8, "points": _points_fig}[_kind(f)](f, out_png)
