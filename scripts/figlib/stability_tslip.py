"""Fig. 2 of Sharbafi et al.: lambda_max of VPPC-FP over (r_VPP, mu), one panel per k~.

draw(h5file, out_png): reads /results/lambda_max and /results/status of a `stability` job on
the `tslip` model whose grid has the axes model.k_tilde (optional), model.mu, model.r_vpp.
Unstable points (lambda_max >= 1) are drawn in grey, failed points in white. With
`boundaries = 1` (issue 17) the located stability boundaries along r_VPP are drawn over the
map (with `boundaries = 2` also those along mu), one marker per crossing by type (fold, period doubling, Neimark-Sacker; figlib/boundaries.py);
without them, the lambda_max = 1 contour of the grid values.
"""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def _axes(ds):
    """[(key, values in SI)] for each grid dimension of a result dataset (dimension scales)."""
    return [(k, v) for k, v, _ in hh.first_scales(ds)]


from hopstab_h5 import open_file as _open  # noqa: E402
import os as _os  # noqa: E402
import sys as _sys  # noqa: E402
_sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402
import boundaries as bd  # noqa: E402


def fits(f):
    """Fig. 2's layout: (k_tilde,) mu x r_vpp maps on a cartesian grid, no other varying axis."""
    return hh.needs_axes(f, ["mu", "r_vpp"], max_axes=3) if set(hh.axis_keys(f)) <= {
        "k_tilde", "mu", "r_vpp"} else "draws only the axes k_tilde, mu, r_vpp"


def draw(h5file, out_png):
    f = _open(h5file)
    lam = f["/results/lambda_max"][()]
    status = f["/results/status"][()]
    axes = _axes(f["/results/status"])
    keys = [k for k, _ in axes]
    idx = {k.split(".")[-1]: i for i, k in enumerate(keys) if k}
    if "mu" not in idx or "r_vpp" not in idx:
        raise ValueError("stability_tslip needs grid axes model.mu and model.r_vpp, got %s" % keys)
    # Bring to (k_tilde, mu, r_vpp).
    order = [idx[k] for k in ("k_tilde", "mu", "r_vpp") if k in idx]
    lam = np.transpose(lam, order + [i for i in range(lam.ndim) if i not in order])
    status = np.transpose(status, order + [i for i in range(status.ndim) if i not in order])
    if "k_tilde" not in idx:
        lam, status = lam[None], status[None]
        ks = [np.nan]
    else:
        ks = axes[idx["k_tilde"]][1]
    mu = axes[idx["mu"]][1]
    rv = axes[idx["r_vpp"]][1]
    n = lam.shape[0]
    # Boundaries need r_vpp as the fastest axis (the crossing lies along it).
    bnd = bd.points(f, rv) if bd.has_boundaries(f) and order == [0, 1, 2][:len(order)] \
        and keys[-1].split(".")[-1] == "r_vpp" else None
    # With boundaries = 2 also those along mu (the second-fastest axis).
    across = bd.points_across(f, mu) if bnd is not None and bd.has_cross(f) else {}
    fig, axs = plt.subplots(1, n, figsize=(4.2 * n + 1, 4.6), squeeze=False, sharey=True)
    # The file's own values: the held apex height, the rest marked as Newton's guess; room for
    # the title's lines above the panels' own titles.
    head = hh.title(f, "VPPC-FP: largest effective eigenvalue", 4.2 * n + 1, 9)
    fig.subplots_adjust(top=1.0 - (0.07 + 0.045 * head.count("\n")))
    cmap = plt.get_cmap("viridis").copy()
    cmap.set_over("0.75")
    cmap.set_bad("white")
    vmin = 0.8
    finite = lam[(status == 0) & (lam < 1)]
    if finite.size:
        vmin = min(vmin, float(np.floor(finite.min() * 20) / 20))
    for i in range(n):
        ax = axs[0, i]
        z = np.where(status[i] == 0, lam[i], np.nan)
        pc = ax.pcolormesh(rv, mu, np.ma.masked_invalid(z), cmap=cmap, vmin=vmin, vmax=1.0,
                           shading="nearest")
        # The lambda_max = 1 contour of the grid values; the located boundaries on top (with
        # boundaries = 1 only those crossing a line of the fastest axis, r_VPP: one parallel
        # to it shows few; boundaries = 2 adds those crossing the mu lines).
        ax.contour(rv, mu, np.nan_to_num(z, nan=2.0), levels=[1.0], colors="k",
                   linewidths=0.8 if bnd is None else 0.4)
        if bnd is not None:
            for t, (x, idx) in bnd.items():
                # idx: (k, mu) indices, or (mu,) without a k_tilde axis.
                here = idx[0] == i if len(idx) == 2 else np.ones(len(x), bool)
                bd.draw(ax, x[here], mu[idx[-1][here]], t, size=4 if len(x) > 500 else 12)
            for t, (y, idx) in across.items():
                # idx: (k, r_vpp) indices, or (r_vpp,) without a k_tilde axis.
                here = idx[0] == i if len(idx) == 2 else np.ones(len(y), bool)
                bd.draw(ax, rv[idx[-1][here]], y[here], t, size=4 if len(y) > 500 else 12,
                        labelled=t not in bnd)
            if i == 0 and bnd:
                ax.legend(loc="lower right", fontsize=7, markerscale=2, framealpha=0.8)
        ax.set_xlabel("r_VPP [m]")
        if i == 0:
            ax.set_ylabel("mu [-]")
        ax.set_title("k~ = %g" % ks[i] if np.isfinite(ks[i]) else "")
    fig.colorbar(pc, ax=axs[0, :].tolist(), extend="max", label="lambda_max (grey: >= 1)")
    fig.suptitle(head, fontsize=9)
    fig.savefig(out_png, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    import sys

    draw(sys.argv[1], sys.argv[2])
