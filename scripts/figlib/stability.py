"""Figure for the `stability` analysis: a heat map of lambda_max over a two-axis grid with
unstable and failed points marked (a line over a one-axis grid)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hopstab_h5 import OK, axes, status, title


def draw(f, out):
    ax_list = axes(f)
    lam = f["results"]["lambda_max"][()]
    st = status(f)
    lam = np.where(st == OK, lam, np.nan)
    fig, ax = plt.subplots(figsize=(7, 5.5))
    if len(ax_list) == 2 and _s_mode(f) == "cartesian":
        (lx, vx, _), (ly, vy, _) = ax_list
        # Rows follow the first axis; draw it on x.
        m = ax.pcolormesh(vx, vy, lam.T, shading="nearest", cmap="viridis", vmin=0,
                          vmax=max(1.0, np.nanmax(lam) if np.isfinite(lam).any() else 1.0))
        fig.colorbar(m, ax=ax, label=r"$\lambda_{max}$ (largest |effective eigenvalue|)")
        X, Y = np.meshgrid(vx, vy, indexing="ij")
        unstable = (st == OK) & (f["results"]["lambda_max"][()] >= 1.0)
        failed = (st != OK) & (st != -1)
        ax.scatter(X[unstable], Y[unstable], s=6, c="red", marker="x", lw=0.6, label="unstable")
        ax.scatter(X[failed], Y[failed], s=4, c="0.6", marker=".", label="no fixed point / failed")
        ok_stable = (st == OK) & (f["results"]["lambda_max"][()] < 1.0)
        if ok_stable.any():
            ax.contour(vx, vy, np.where(st == OK, f["results"]["lambda_max"][()], 2.0).T, levels=[1.0],
                       colors="white", linewidths=1.0)
        ax.set_xlabel(lx)
        ax.set_ylabel(ly)
        ax.legend(loc="upper right", fontsize=8, framealpha=0.8)
    elif len(ax_list) >= 1:
        lx, vx, _ = ax_list[0]
        ax.plot(vx, lam.reshape(len(vx), -1), ".-")
        ax.axhline(1.0, color="red", lw=0.8, ls="--")
        ax.set_xlabel(lx)
        ax.set_ylabel(r"$\lambda_{max}$")
    else:
        ax.text(0.5, 0.5, f"lambda_max = {float(np.ravel(lam)[0]):.6g}", ha="center", transform=ax.transAxes)
    ax.set_title(title(f, r"stability of the periodic hop ($\lambda_{max}$)"), fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)


def _s_mode(f):
    v = f.attrs.get("grid_mode", "cartesian")
    return v.decode() if isinstance(v, bytes) else str(v)
