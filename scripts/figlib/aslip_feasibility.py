"""Active SLIP feasibility of a symmetric jump (Piovan & Byl Fig. 7) from an
`aslip_feasibility` job over model.gamma x analysis.y x analysis.xdot."""
import os
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from aslip_common import grid_axes, ordered, result  # noqa: E402
import os as _os  # noqa: E402
import sys as _sys  # noqa: E402
_sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


def fits(f):
    return hh.needs_axes(f, ["gamma", "y", "xdot"], max_axes=3)


def draw(f, out_png):
    ax = grid_axes(f)
    o = ordered(f, ["gamma", "y", "xdot"])
    gam, y, xd = ax["gamma"][1], ax["y"][1], ax["xdot"][1]
    feas = np.nan_to_num(result(f, "feasible", o))
    name = f.attrs["job_name"]
    name = name.decode() if isinstance(name, bytes) else str(name)
    at = f["options"]["analysis"].attrs
    fig, a = plt.subplots(figsize=(8, 5.5))
    # Shade by the smallest gamma for which the apex is feasible (Fig. 7's "gamma >= ...").
    idx = np.argsort(gam)
    level = np.full(feas.shape[1:], np.nan)
    for k in idx[::-1]:
        level = np.where(feas[k] > 0, np.log10(gam[k]), level)
    pc = a.pcolormesh(xd, y, level, shading="nearest", cmap="inferno",
                      vmin=np.log10(gam.min()), vmax=np.log10(gam.max()))
    cb = fig.colorbar(pc, ax=a, ticks=np.log10(gam[idx]))
    cb.ax.set_yticklabels([f">= {g:g}" for g in gam[idx]])
    cb.set_label("feasible from gamma")
    counts = ", ".join(f"gamma {gam[k]:g}: {int(feas[k].sum())}" for k in idx)
    a.set_xlabel("apex xdot [m/s]")
    a.set_ylabel("apex y [m]")
    a.set_title(f"{name}: |l_nl| <= {at['l_nl_max']:g} m, |v_nl| <= {at['v_nl_max']:g} m/s\n"
                f"feasible of {feas[0].size}: {counts}", fontsize=9)
    fig.tight_layout()
    fig.savefig(out_png, dpi=130)
