"""Figure for the `response` analysis (Sharbafi et al., Figs. 4, 5, 7): time histories of the
section-state components after the perturbation, one line per grid point, apex states marked
with *. Angles in degrees. Components that do not change (e.g. a constant apex height) are
still drawn; the trunk angle and forward speed come first when present.

draw(h5file_or_File, out_png)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


import hopstab_h5 as hh  # noqa: E402
from hopstab_h5 import open_file as _open  # noqa: E402
import os as _os  # noqa: E402
import sys as _sys  # noqa: E402
_sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


def _point_labels(f, npts):
    """A label per flattened grid point from the /grid dimension scales of /results/status
    (several scales share dimension 0 in zip and random modes)."""
    ds = f["results"]["status"]
    shape = ds.shape if ds.shape else (1,)
    labels = []
    for p in range(npts):
        idx = np.unravel_index(p, shape)
        lab = []
        for d, scales in enumerate(hh.dim_scales(ds)):
            for key, values, u in scales:
                key = key.split(".")[-1]
                if key == "index":
                    continue
                v = values[idx[d]]
                if u == "rad":
                    v, u = np.degrees(v), "deg"
                lab.append("%s=%g%s" % (key, v, "" if u in ("", "1") else " " + u))
        labels.append(", ".join(lab))
    return labels


def fits(f):
    """One line per point: readable for a handful."""
    return hh.few_points(f, 8)


def draw(h5file, out_png):
    f = _open(h5file)
    res = f["results"]
    comps = [k[5:] for k in hh.field_names(f) if k.startswith("hist_") and k != "hist_t"]
    order = [c for c in ("phi", "xdot") if c in comps] + [c for c in comps if c not in ("phi", "xdot")]
    gshape = res["n_valid_time"].shape
    npts = int(np.prod(gshape)) if gshape else 1
    t = res["hist_t"][()].reshape(npts, -1)
    nv = res["n_valid_time"][()].reshape(npts)
    na = res["n_valid_apex"][()].reshape(npts)
    at = res["apex_t"][()].reshape(npts, -1)
    labels = _point_labels(f, npts)
    fig, axs = plt.subplots(len(order), 1, figsize=(8, 2.4 * len(order)), sharex=True,
                            squeeze=False)
    for r, c in enumerate(order):
        ax = axs[r, 0]
        h = res["hist_" + c][()].reshape(npts, -1)
        a = res["apex_" + c][()].reshape(npts, -1) if "apex_" + c in res else None
        unit = _s(res["hist_" + c].attrs.get("units", ""))
        conv = np.degrees if unit == "rad" else (lambda x: x)
        shown = "deg" if unit == "rad" else unit
        for p in range(npts):
            n = int(nv[p]) if np.isfinite(nv[p]) else 0
            ls = "-" if p == npts - 1 else "--"
            line, = ax.plot(t[p, :n], conv(h[p, :n]), ls, lw=1.0, label=labels[p])
            if a is not None:
                k = int(na[p]) if np.isfinite(na[p]) else 0
                keep = at[p, :k] <= (t[p, n - 1] if n else 0.0)  # markers within the history
                ax.plot(at[p, :k][keep], conv(a[p, :k][keep]), "*", ms=4, color=line.get_color())
        ax.set_ylabel("%s [%s]" % (c, shown))
        ax.grid(alpha=0.3)
    axs[0, 0].legend(fontsize=8)
    axs[-1, 0].set_xlabel("t [s]")
    axs[0, 0].set_title("%s (* apex events)" % _s(f.attrs.get("job_name", "")), fontsize=10)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    import sys

    draw(sys.argv[1], sys.argv[2])
