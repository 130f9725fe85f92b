"""Active SLIP one-step reachable set and energy change (Piovan & Byl Fig. 5, 6, 10) from a
`map` job over model.l_c1 x model.l_c2 (and optionally model.theta_td)."""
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
    return hh.needs_axes(f, ["l_c1", "l_c2"], max_axes=3)


def draw(f, out_png):
    ax = grid_axes(f)
    if "l_c1" not in ax or "l_c2" not in ax:
        raise SystemExit("map_aslip.py: needs grid axes model.l_c1 and model.l_c2")
    c1 = ax["l_c1"][1]
    c2 = ax["l_c2"][1]
    y0 = float(f["options"]["analysis"].attrs["y"])
    xd0 = float(f["options"]["analysis"].attrs["xdot"])
    name = f.attrs["job_name"]
    name = name.decode() if isinstance(name, bytes) else str(name)
    if "theta_td" in ax:  # Fig. 10: 3-D scatter coloured by theta_td
        o = ordered(f, ["theta_td", "l_c1", "l_c2"])
        th = np.degrees(ax["theta_td"][1])
        x, y, xd = (result(f, k, o) for k in ("step_length", "next_y", "next_xdot"))
        T = np.broadcast_to(th[:, None, None], x.shape)
        fig = plt.figure(figsize=(7, 6))
        a = fig.add_subplot(projection="3d")
        m = np.isfinite(x)
        sc = a.scatter(x[m], y[m], xd[m], c=T[m], s=4, cmap="viridis")
        fig.colorbar(sc, label="theta_TD [deg]", shrink=0.7)
        a.set_xlabel("x [m]")
        a.set_ylabel("y [m]")
        a.set_zlabel("xdot [m/s]")
        a.set_title(f"{name}: reachable apex set from (0, {y0:g}, {xd0:g}), "
                    f"{m.sum()} of {m.size} ok")
        fig.savefig(out_png, dpi=130)
        return
    o = ordered(f, ["l_c1", "l_c2"])
    x, y, xd, de = (result(f, k, o) for k in ("step_length", "next_y", "next_xdot",
                                             "delta_energy"))
    sat = result(f, "saturated", o)
    fig = plt.figure(figsize=(15, 4.6))
    a = fig.add_subplot(1, 3, 1)
    for i in range(len(c1)):
        a.plot(xd[i, :], y[i, :], "-", color="k" if abs(c1[i]) < 1e-12 else "tab:blue", lw=1)
    for j in range(len(c2)):
        a.plot(xd[:, j], y[:, j], ":", color="k" if abs(c2[j]) < 1e-12 else "tab:red", lw=1)
    a.plot([xd0], [y0], "k*", ms=10, label="initial apex")
    a.set_xlabel("next apex xdot [m/s]")
    a.set_ylabel("next apex y [m]")
    a.set_title("(a) reachable {y, xdot}: l_c1 solid blue, l_c2 dotted red")
    a.legend(loc="best", fontsize=8)
    b = fig.add_subplot(1, 3, 2, projection="3d")
    for i in range(len(c1)):
        b.plot(x[i, :], y[i, :], xd[i, :], "-", color="tab:blue", lw=0.8)
    for j in range(len(c2)):
        b.plot(x[:, j], y[:, j], xd[:, j], ":", color="tab:red", lw=0.8)
    b.set_xlabel("x [m]")
    b.set_ylabel("y [m]")
    b.set_zlabel("xdot [m/s]")
    b.set_title("(b) reachable {x, y, xdot}")
    c = fig.add_subplot(1, 3, 3)
    pc = c.pcolormesh(c2 * 100, c1 * 100, de, shading="nearest", cmap="RdBu_r",
                      vmin=-np.nanmax(abs(de)), vmax=np.nanmax(abs(de)))
    fig.colorbar(pc, ax=c, label="Delta E = E_a,2 - E_a,1 [J]")
    if np.nanmax(sat) > 0:
        c.contour(c2 * 100, c1 * 100, np.nan_to_num(sat), levels=[0.5], colors="k",
                  linewidths=0.8)
    i, j = np.unravel_index(np.nanargmax(de), de.shape)
    k, l = np.unravel_index(np.nanargmin(de), de.shape)
    c.plot(c2[j] * 100, c1[i] * 100, "k^", label=f"max {de[i, j]:.1f} J")
    c.plot(c2[l] * 100, c1[k] * 100, "kv", label=f"min {de[k, l]:.1f} J")
    c.legend(loc="best", fontsize=8)
    c.set_xlabel("l_c2 [cm]")
    c.set_ylabel("l_c1 [cm]")
    c.set_title("(c) energy change (Fig. 6)")
    fig.suptitle(f"{name}: one step from y = {y0:g} m, xdot = {xd0:g} m/s")
    fig.tight_layout()
    fig.savefig(out_png, dpi=130)
