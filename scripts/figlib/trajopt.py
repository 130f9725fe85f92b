"""Ambrose & Ames Fig. 4 panels and Table I from a `trajopt` result (grid over model.springs).

(a) body height over the 0.3 m double-spring hop with the ground-contact threshold,
(b) double-spring force over the actuated ground phase D3 for every clearance,
(c) spring deflections y and delta of the 0.3 m double-spring hop,
(d) single vs double force at 0.3 m (time from touch-down),
(e) Table I, paper beside ours.
"""
import contextlib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hopstab_h5 import axes

# Table I of the paper: H_f -> (single F_max, eta_mech, eta_elec, double F_max, ...).
PAPER = {
    0.1: (95.2, 0.25, 0.17, 50.9, 0.78, 0.58),
    0.2: (183.4, 0.26, 0.16, 98.3, 0.77, 0.55),
    0.3: (250.1, 0.29, 0.16, 132.6, 0.76, 0.54),
    0.4: (303.0, 0.30, 0.15, 165.2, 0.76, 0.52),
    0.5: (348.1, 0.30, 0.15, 196.4, 0.76, 0.51),
}


def _variant_index(f):
    """{springs: grid index} from the springs axis (the only axis of the job)."""
    for label, vals, key in axes(f):
        if "springs" in key or "springs" in label:
            return {int(round(v)): i for i, v in enumerate(vals)}
    return {2: 0}


def _hop(r, v, c):
    n = int(r["traj_count"][v, c]) if np.isfinite(r["traj_count"][v, c]) else 0
    t = r["traj_t"][v, c, :n]
    q = r["traj_q"][v, c, :n, :]
    u = r["traj_u"][v, c, :n]
    d = r["traj_domain"][v, c, :n]
    return t, q, u, d


def _touchdown_time(t, d):
    ground = np.where((d == 3) | (d == 4))[0]
    return t[ground[0]] if len(ground) else 0.0


def draw(h5file, out_png):
    opened = h5file if isinstance(h5file, h5py.File) else None
    with (contextlib.nullcontext(opened) if opened else h5py.File(h5file, "r")) as f:
        # Fields of /results and /timings alike (the xarray layout moves timings there).
        r = {k: g[k][()] for name in ("timings", "results") if name in f
             for g in [f[name]] for k in g.keys()}
        idx = _variant_index(f)
        name = f.attrs["job_name"]
        name = name.decode() if isinstance(name, bytes) else str(name)
    hf = r["h_f"][0]
    c03 = int(np.argmin(np.abs(hf - 0.3)))
    fig, axs = plt.subplots(2, 3, figsize=(16, 9))
    vd = idx.get(2)
    vs = idx.get(1)
    if vd is not None:
        t, q, u, d = _hop(r, vd, c03)
        ax = axs[0, 0]
        ax.plot(t, q[:, 0], "k-", label="z_b")
        g = np.where((d == 3) | (d == 4))[0]
        if len(g):
            thr = q[g[0], 0] + q[g[0], 2]  # z_b + delta at the ground: foot height zero
            ax.axhline(thr, color="r", ls="--", label="ground contact threshold")
            ax.axvspan(t[g[0]], t[g[-1]], color="0.9")
        ax.set_xlabel("time from apex [s]")
        ax.set_ylabel("z_b [m]")
        ax.set_title(f"(a) body height, double spring, H_f = {hf[c03]:.1f} m")
        ax.legend(fontsize=8)
        ax = axs[0, 1]
        for c in range(len(hf)):
            t, q, u, d = _hop(r, vd, c)
            m = d == 3
            if m.any():
                ax.plot(1e3 * (t[m] - t[m][0]), u[m], label=f"H_f = {hf[c]:.1f} m")
        ax.set_xlabel("time in D3 [ms]")
        ax.set_ylabel("u [N]")
        ax.set_title("(b) double-spring force over D3")
        ax.legend(fontsize=8)
        ax = axs[0, 2]
        t, q, u, d = _hop(r, vd, c03)
        ax.plot(t, 1e3 * q[:, 1], label="y (parallel)")
        ax.plot(t, 1e3 * q[:, 2], label="delta (series)")
        ax.set_xlabel("time from apex [s]")
        ax.set_ylabel("deflection [mm]")
        ax.set_title(f"(c) spring deflections, H_f = {hf[c03]:.1f} m")
        ax.legend(fontsize=8)
    ax = axs[1, 0]
    for v, lab in ((vs, "single spring"), (vd, "double spring")):
        if v is None:
            continue
        t, q, u, d = _hop(r, v, c03)
        ttd = _touchdown_time(t, d)
        ground = (d == 3) | (d == 4)
        sel = ground | (t >= ttd)
        ax.plot(1e3 * (t[sel] - ttd), u[sel], label=lab)
    ax.set_xlim(-20, 150)
    ax.set_xlabel("time from touch-down [ms]")
    ax.set_ylabel("u [N]")
    ax.set_title(f"(d) force, single vs double, H_f = {hf[c03]:.1f} m")
    ax.legend(fontsize=8)
    # (e) Table I.
    ax = axs[1, 1]
    ax.axis("off")
    axs[1, 2].axis("off")
    head = ["H_f [m]", "1 spring: F_max [N]", "eta_MECH", "eta_ELEC", "2 springs: F_max [N]",
            "eta_MECH", "eta_ELEC"]
    rows = []
    for c in range(len(hf)):
        p = PAPER.get(round(float(hf[c]), 1))
        cells = [f"{hf[c]:.1f}"]
        for v, off in ((vs, 0), (vd, 3)):
            if v is None:
                cells += ["-"] * 3
                continue
            ours = (r["f_max"][v, c], r["eta_mech"][v, c], r["eta_elec"][v, c])
            fmt = ("{:.0f}", "{:.0%}", "{:.0%}")
            for k in range(3):
                o = fmt[k].format(ours[k]) if np.isfinite(ours[k]) else "fail"
                cells.append(o + (" (" + fmt[k].format(p[off + k]) + ")" if p else ""))
        rows.append(cells)
    tab = ax.table(cellText=rows, colLabels=head, loc="center", cellLoc="center")
    tab.auto_set_font_size(False)
    tab.set_fontsize(9)
    tab.scale(2.2, 1.6)
    ax.set_title("(e) Table I: ours (paper); PROPOSED stand-in parameters", pad=20)
    fig.suptitle(f"{name}: optimal hops (min int u^2), Ambrose & Ames Fig. 4 / Table I")
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
