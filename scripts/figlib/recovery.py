"""Figure for the `recovery` analysis (Piovan & Byl, Figs. 15-16).

With a grid containing two state axes (and optionally a terrain_step axis, jobs/aslip_fig15.ini):
one map of steps to recover per perturbation value; not recovered within the cap = white, failed
points grey. Otherwise (single points, jobs/aslip_fig16.ini): per point, the percentage errors of
every state component (eq. 13) per step with the tolerance line, and the apex states.
draw(h5file_or_File, out_png)."""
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
    steps = r["steps_to_recover"][()]
    ax_list = hh.axes(f)
    keys = [k.split(".")[-1] for _, _, k in ax_list]
    tol = f["options"]["analysis"].attrs.get("tolerance", 1.0) if "options" in f else 1.0
    if st.ndim >= 2 and min(st.shape[-2:]) > 2:
        if st.ndim == 3:
            pert = ax_list[0]
            (l0, v0, _), (l1, v1, _) = ax_list[1], ax_list[2]
            panels = [(f"{pert[0]} = {pert[1][i]:.3g}", st[i], steps[i]) for i in range(st.shape[0])]
        else:
            (l0, v0, _), (l1, v1, _) = ax_list[0], ax_list[1]
            panels = [("", st, steps)]
        fig, axs = plt.subplots(1, len(panels), figsize=(4.3 * len(panels), 3.8), squeeze=False)
        vmax = np.nanmax(steps) if np.isfinite(steps).any() else 1
        for a, (lab, s, n) in zip(axs[0], panels):
            a.set_facecolor("white")
            fail = np.where(s != 0, 1.0, np.nan)
            a.pcolormesh(v1, v0, fail, shading="nearest", cmap="Greys", vmin=0, vmax=2)
            z = np.where(s == 0, n, np.nan)
            m = a.pcolormesh(v1, v0, z, shading="nearest", cmap="viridis", vmin=1, vmax=vmax)
            fig.colorbar(m, ax=a, label="steps to recover")
            rec = np.isfinite(z).sum()
            a.set_title(f"{lab}\nrecovered {rec}/{z.size}, failed {(s != 0).sum()}", fontsize=9)
            a.set_xlabel(l1)
            a.set_ylabel(l0)
        fig.suptitle(hh.title(f, f"steps to within {tol:g} % (white: not recovered, grey: failed)"),
                     fontsize=8)
    else:
        npts = st.size
        comps = [k[3:] for k in hh.field_names(r) if k.startswith("pe_")]
        nv = r["n_valid"][()].reshape(npts)
        fig, axs = plt.subplots(2, npts, figsize=(5 * npts, 6), squeeze=False)
        for p in range(npts):
            k = np.arange(int(nv[p]))
            for c, mk in zip(comps, "od^s"):
                axs[0, p].plot(k, r["pe_" + c][()].reshape(npts, -1)[p, : len(k)], mk + "-", label="PE_" + c)
                axs[1, p].plot(k, r["apex_" + c][()].reshape(npts, -1)[p, : len(k)], mk + "-", label=c)
            axs[0, p].axhline(tol, color="k", ls=":", label=f"{tol:g} %")
            axs[0, p].set_yscale("symlog", linthresh=0.1)
            axs[0, p].set_ylabel("PE [%]")
            n = steps.reshape(-1)[p]
            axs[0, p].set_title(f"status {int(st.reshape(-1)[p])}, steps to recover "
                                f"{'-' if not np.isfinite(n) else int(n)}")
            axs[1, p].set_xlabel("apex k")
            axs[1, p].set_ylabel("apex state (from the current ground)")
            for a in axs[:, p]:
                a.grid(alpha=0.3)
                a.legend(fontsize=7)
        fig.suptitle(hh.title(f, "recovery after the perturbation"), fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    draw(sys.argv[1], sys.argv[2])
