"""Figure for the `map` analysis: the next apex state over the grid (heat maps for a
two-axis grid, lines for one axis), failed points blank."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hopstab_h5 import OK, axes, status, title


def draw(f, out):
    ax_list = axes(f)
    st = status(f)
    names = [n for n in f["results"] if n.startswith("next_")]
    fig, axs = plt.subplots(1, len(names), figsize=(5.2 * len(names), 4.4), squeeze=False)
    for a, n in zip(axs[0], names):
        d = f["results"][n]
        v = np.where(st == OK, d[()], np.nan)
        unit = d.attrs.get("units", "")
        unit = unit.decode() if isinstance(unit, bytes) else unit
        if len(ax_list) == 2 and v.ndim == 2:
            (lx, vx, _), (ly, vy, _) = ax_list
            m = a.pcolormesh(vx, vy, v.T, shading="nearest", cmap="viridis")
            fig.colorbar(m, ax=a, label=f"{n} [{unit}]")
            a.set_xlabel(lx)
            a.set_ylabel(ly)
        elif ax_list:
            lx, vx, _ = ax_list[0]
            a.plot(vx, v.reshape(len(vx), -1), ".-")
            a.set_xlabel(lx)
            a.set_ylabel(f"{n} [{unit}]")
        a.set_title(n)
    fig.suptitle(title(f, "one return-map step"), fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
