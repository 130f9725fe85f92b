"""Figure for the `foothold` analysis (Piovan & Byl, Figs. 13, 14, 18).

Several points (e.g. a horizon axis, jobs/aslip_fig14.ini): mean foothold error and mean planner
evaluations per decision against the point. One point (jobs/aslip_fig18.ini): the foot
placements against the allowed footholds, and per step the foothold error, forward speed and
apex height. draw(h5file_or_File, out_png)."""
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


def _open(h5file):
    return h5file if isinstance(h5file, h5py.File) else h5py.File(h5file, "r")


def draw(h5file, out_png):
    f = _open(h5file)
    r = f["results"]
    st = r["status"][()].reshape(-1)
    npts = st.size
    if npts > 1:
        ax_list = hh.axes(f)
        label, vals = (ax_list[0][0], ax_list[0][1]) if ax_list else ("point", np.arange(npts))
        mean = r["mean_error"][()].reshape(-1) * 100
        ev = np.nanmean(r["evaluations"][()].reshape(npts, -1), axis=1)
        fig, axs = plt.subplots(1, 2, figsize=(9, 3.6))
        axs[0].bar(np.arange(npts), mean, color=["C0" if s == 0 else "0.6" for s in st])
        axs[0].set_ylabel("mean foothold error [cm]")
        axs[1].bar(np.arange(npts), ev, color="C1")
        axs[1].set_ylabel("horizon evaluations / decision")
        for a in axs:
            a.set_xticks(np.arange(npts))
            a.set_xticklabels([f"{v:g}" for v in vals])
            a.set_xlabel(label)
        fig.suptitle(hh.title(f, "foothold error and planner cost (grey: failed before the end)"),
                     fontsize=8)
    else:
        nv = int(r["n_valid"][()].reshape(-1)[0])
        k = np.arange(nv - 1)
        err = r["foothold_error"][()].reshape(-1)[: nv - 1] * 100
        fx = r["foot_x"][()].reshape(-1)[: nv - 1]
        feet = r["footholds"][()].reshape(-1)
        fig, axs = plt.subplots(4, 1, figsize=(9, 8))
        feet = feet[feet <= (fx.max() + 1 if fx.size else 5)]
        axs[0].plot(feet, np.zeros_like(feet), "o", mfc="white", mec="k", label="footholds")
        axs[0].plot(fx, np.zeros_like(fx), "rx", label="foot")
        axs[0].set_xlabel("x [m]")
        axs[0].legend(fontsize=7)
        axs[1].bar(k, err, color="r")
        axs[1].set_ylabel("foothold error [cm]")
        axs[1].set_title(f"mean {np.mean(err):.3g} cm over {len(err)} steps, status {int(st[0])}")
        axs[2].bar(np.arange(nv), r["apex_xdot"][()].reshape(-1)[:nv], color="y")
        axs[2].set_ylabel("xdot [m/s]")
        axs[3].bar(np.arange(nv), r["apex_y"][()].reshape(-1)[:nv], color="g")
        axs[3].set_ylabel("apex y [m]")
        axs[3].set_xlabel("step")
        fig.suptitle(hh.title(f, "foothold placement"), fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    draw(sys.argv[1], sys.argv[2])
