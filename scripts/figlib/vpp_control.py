"""Figure for the `vpp_control` analysis (Sharbafi et al., sec. II-D-2): largest closed-loop
eigenvalue modulus of the dead-beat and DLQR designs at the nominal fixed point S*, and at the
final fixed point S_f* without and with the eq. 13 estimate, next to the open-loop lambda_max.
Maps over a two-axis grid; lines over a one-axis grid.

draw(h5file_or_File, out_png)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PANELS = [("open_lmax", "open loop |lambda|max"),
          ("cl_deadbeat_final_without_lmax", "dead-beat at S_f*, no estimate"),
          ("cl_deadbeat_final_with_lmax", "dead-beat at S_f*, eq. 13 estimate"),
          ("cl_lqr_nominal_lmax", "LQR at S*"),
          ("cl_lqr_final_without_lmax", "LQR at S_f*, no estimate"),
          ("cl_lqr_final_with_lmax", "LQR at S_f*, eq. 13 estimate")]


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def _axes(ds):
    return [(k, v) for k, v, _ in hh.first_scales(ds)]


from hopstab_h5 import open_file as _open  # noqa: E402
import os as _os  # noqa: E402
import sys as _sys  # noqa: E402
_sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


def fits(f):
    return hh.needs_axes(f, [], max_axes=1)


def draw(h5file, out_png):
    f = _open(h5file)
    res = f["results"]
    st = res["status"][()]
    axes = _axes(res["status"])
    fig, axs = plt.subplots(2, 3, figsize=(13, 7.5), squeeze=False)
    for (name, title), ax in zip(PANELS, axs.ravel()):
        z = np.where(st == 0, res[name][()], np.nan)
        if len(axes) == 2:
            (kx, vx), (ky, vy) = axes
            pc = ax.pcolormesh(vy, vx, z, shading="nearest", cmap="viridis", vmin=0, vmax=1.5)
            ax.set_xlabel(ky)
            ax.set_ylabel(kx)
            fig.colorbar(pc, ax=ax)
        elif len(axes) == 1:
            a = hh.grid_axes(f)[0]  # values and label in the job's written unit
            ax.plot(a["values"], z, ".-")
            ax.axhline(1, color="r", lw=0.7, ls="--")
            bad = st != 0
            if bad.any():  # no value to draw: marked along the bottom edge
                ax.plot(a["values"][bad], np.full(bad.sum(), 0.03), "x", color="0.35",
                        transform=ax.get_xaxis_transform(), clip_on=False,
                        label="failed: " + ", ".join(sorted({hh.reason_names(f).get(int(c), str(c))
                                                            for c in st[bad]})))
                ax.legend(fontsize=7)
            ax.set_xlabel(a["label"])
        else:
            ax.bar([0], [float(np.ravel(z)[0])])
        ax.set_title(title, fontsize=9)
    fig.suptitle("%s: largest closed-loop eigenvalue modulus" % _s(f.attrs.get("job_name", "")))
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    import sys

    draw(sys.argv[1], sys.argv[2])
