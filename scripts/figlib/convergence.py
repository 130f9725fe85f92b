"""Figure for the `convergence` analysis (Piovan & Byl, Figs. 11-12).

On a 2-D grid of initial apex states (e.g. xdot x y, jobs/aslip_fig11.ini): maps of J (eq. 14)
after n = 1, 3, 6, 9 steps (those within the stored history), failed points grey. Otherwise
(a list of points, jobs/aslip_fig12.ini, jobs/tslip_convergence.ini): per point, the apex
errors (eqs. 15-16) of every section-state component and J per step. draw(h5file_or_File, out_png)."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


_open = hh.open_file


def draw(h5file, out_png):
    f = _open(h5file)
    r = f["results"]
    st = r["status"][()]
    J = r["J"][()]
    ax_list = hh.axes(f)
    if st.ndim == 2 and len(ax_list) == 2 and min(st.shape) > 2:
        (l0, v0, _), (l1, v1, _) = ax_list
        steps = [n for n in (1, 3, 6, 9) if n < J.shape[-1]]
        fig, axs = plt.subplots(1, len(steps), figsize=(4.2 * len(steps), 3.8), squeeze=False)
        for a, n in zip(axs[0], steps):
            z = np.where(st == 0, J[..., n], np.nan).T
            a.set_facecolor("0.8")
            m = a.pcolormesh(v0, v1, z, shading="nearest", cmap="viridis")
            fig.colorbar(m, ax=a, label="J [%]")
            ok = np.isfinite(z)
            a.set_title(f"J after {n} steps (max {np.nanmax(z):.3g} %)" if ok.any() else f"n = {n}")
            a.set_xlabel(l0)
            a.set_ylabel(l1)
        fig.suptitle(hh.title(f, "J (eq. 14) after n steps; grey = failed"), fontsize=8)
    else:
        npts = st.size
        # One row per section-state component (error_<c>: y, xdot for the SLIPs; y, phi, xdot,
        # phidot for the TSLIP), then J.
        comps = sorted((k[6:] for k in hh.field_names(r) if k.startswith("error_")),
                       key=lambda c: (c != "y", c))
        Jf = J.reshape(npts, -1)
        nv = r["n_valid"][()].reshape(npts)
        rows = len(comps) + 1
        fig, axs = plt.subplots(rows, npts, figsize=(4 * npts, 2.3 * rows), squeeze=False,
                                sharex=True)
        for p in range(npts):
            k = np.arange(int(nv[p]))
            s0 = [r["apex_" + c][()].reshape(npts, -1)[p, 0] for c in comps if "apex_" + c in r]
            for i, (c, mk) in enumerate(zip(comps, "odsv^<>")):
                e = r["error_" + c][()].reshape(npts, -1)
                axs[i, p].plot(k, e[p, : len(k)], mk + "-")
                unit = r["error_" + c].attrs.get("units", "")
                if isinstance(unit, bytes):
                    unit = unit.decode()
                axs[i, p].set_ylabel(f"Delta {c} [{unit}]")
            axs[-1, p].plot(k, Jf[p, : len(k)], "s-")
            axs[0, p].set_title("s0 = {" + ", ".join(f"{v:.2f}" for v in s0) +
                                f"}}, status {int(st.reshape(-1)[p])}", fontsize=9)
            axs[-1, p].set_ylabel("J [%]")
            axs[-1, p].set_xlabel("step n")
            for a in axs[:, p]:
                a.grid(alpha=0.3)
        fig.suptitle(hh.title(f, "apex errors (eqs. 15-16) and J (eq. 14) per step"), fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    draw(sys.argv[1], sys.argv[2])
