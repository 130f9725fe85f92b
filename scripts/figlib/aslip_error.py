"""Active SLIP approximation error (Piovan & Byl Fig. 8, 9; eq. 13) from an `aslip_error`
job over model.gamma. For Fig. 8 the file aslip_fig8_pfl.h5 is drawn together with
aslip_fig8_passive.h5 when it sits next to it (and vice versa)."""
import os
import sys

import h5py
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from aslip_common import grid_axes, result  # noqa: E402
import os as _os  # noqa: E402
import sys as _sys  # noqa: E402
_sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


def _series(f):
    gam = grid_axes(f)["gamma"][1]
    d = {k: result(f, k) for k in ("mean_pe_x", "mean_pe_y", "mean_pe_xdot", "std_pe_x",
                                   "std_pe_y", "std_pe_xdot", "n_ok", "n_samples",
                                   "time_approx", "time_numerical", "speed_ratio")}
    return gam, d


def fits(f):
    return hh.needs_axes(f, ["gamma"], max_axes=1)


def draw(f, out_png):
    name = f.attrs["job_name"]
    name = name.decode() if isinstance(name, bytes) else str(name)
    sets = [(name, f, None)]
    path = f.filename
    other = None
    if name.endswith("_pfl"):
        other = path.replace("_pfl", "_passive")
    elif name.endswith("_passive"):
        other = path.replace("_passive", "_pfl")
    if other and other != path and os.path.exists(other):
        sets.append((os.path.splitext(os.path.basename(other))[0], h5py.File(other, "r"), None))
    fig, axs = plt.subplots(1, 3, figsize=(14, 4.2))
    styles = {"pfl": ("rD", "with nonlinearity cancellation"),
              "passive": ("b*", "passive SLIP approx. (stand-in for [19])")}
    for lab, g, _ in sets:
        gam, d = _series(g)
        kind = "passive" if lab.endswith("passive") else "pfl"
        st, desc = styles[kind]
        for a, c in zip(axs, ("x", "y", "xdot")):
            a.errorbar(gam, d[f"mean_pe_{c}"], yerr=d[f"std_pe_{c}"] if len(sets) == 1 else None,
                       fmt=st, capsize=3, label=desc if len(sets) > 1 else "mean +- std")
        if lab == name:
            timing = (f"time per map: approximate {np.nanmedian(d['time_approx'])*1e6:.2f} us, "
                      f"numerical {np.nanmedian(d['time_numerical'])*1e6:.2f} us, "
                      f"ratio {np.nanmedian(d['speed_ratio']):.1f}; "
                      f"ok samples {int(np.nansum(d['n_ok']))} of {int(np.nansum(d['n_samples']))}")
    for a, c in zip(axs, ("x", "y", "xdot")):
        a.set_xlabel("gamma")
        a.set_ylabel(f"PE_{c} [%]")
        a.set_xscale("log")
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(f"{name}: approximation error, eq. (13)\n{timing}", fontsize=10)
    fig.tight_layout()
    fig.savefig(out_png, dpi=130)
