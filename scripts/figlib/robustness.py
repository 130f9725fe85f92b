"""Figure for the `robustness` analysis (Sharbafi et al., Figs. 3, 6, 8): the largest
tolerable perturbation delta_max against the last grid axis, one line per value of the other
axes. Angles are drawn in degrees; capped points (delta_cap itself tolerated) are marked ^.

draw(h5file_or_File, out_png)."""
import itertools

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def _axes(ds):
    return hh.first_scales(ds)


from hopstab_h5 import open_file as _open  # noqa: E402
import os as _os  # noqa: E402
import sys as _sys  # noqa: E402
_sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


def _unit(u):
    return "" if u in ("", "1") else " " + u


def _show(values, unit):
    return (np.degrees(values), "deg") if unit == "rad" else (values, unit)


def fits(f):
    """Lines against the last axis, one per value of the others: readable for up to two."""
    return hh.needs_axes(f, [], max_axes=2)


def draw(h5file, out_png):
    f = _open(h5file)
    res = f["results"]
    dmax = res["delta_max"][()]
    capped = res["capped"][()]
    st = res["status"][()]
    axes = _axes(res["status"])
    unit = _s(res["delta_max"].attrs.get("units", ""))
    dshow, dunit = _show(dmax, unit)
    dshow = np.where(st == 0, dshow, np.nan)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    if len(axes) == 0 or axes[-1][0] is None:
        ax.bar([0], [np.ravel(dshow)[0]])
    else:
        xkey, xv, xunit = axes[-1]
        xs, xu = _show(xv, xunit)
        others = axes[:-1]
        for idx in itertools.product(*[range(len(v)) for _, v, _ in others]):
            lab = ", ".join("%s=%g%s" % (k.split(".")[-1], _show(v[i], u)[0], _unit(_show(v[i], u)[1]))
                            for (k, v, u), i
                            in zip(others, idx))
            y = dshow[idx]
            line, = ax.plot(xs, y, ".-", label=lab or None)
            c = capped[idx] == 1
            if c.any():
                ax.plot(xs[c], y[c], "^", color=line.get_color())
        ax.set_xlabel(xkey.split(".")[-1] + (" [%s]" % xu if xu not in ("", "1") else ""))
        if others:
            ax.legend(fontsize=8)
    name = _s(f.attrs.get("job_name", ""))
    ax.set_ylabel("largest tolerated perturbation [%s]" % dunit)
    ax.set_title("%s (^: cap reached)" % name, fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    import sys

    draw(sys.argv[1], sys.argv[2])
