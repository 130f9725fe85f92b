"""Shared helpers of the active-SLIP figure modules (map_aslip, aslip_error,
aslip_feasibility)."""
import numpy as np


def grid_axes(f):
    """{name: (dim, values)} of the grid axes, the dim taken from the dimension scale."""
    out = {}
    for name, d in f["grid"].items():
        if name == "index":
            continue
        dim = None
        if "REFERENCE_LIST" in d.attrs:
            dim = int(d.attrs["REFERENCE_LIST"][0][1])
        out[name] = (dim, d[()])
    if any(v[0] is None for v in out.values()):  # fall back to file order
        out = {n: (i, v[1]) for i, (n, v) in enumerate(out.items())}
    return out


def ordered(f, names):
    """Result array transposed so that its dims follow `names` (grid axis names)."""
    ax = grid_axes(f)
    perm = [ax[n][0] for n in names]
    return lambda a: np.transpose(a, perm + list(range(len(perm), a.ndim)))


def result(f, name, order=None):
    import hopstab_h5 as hh  # /results or /timings (run-dependent timings move there)
    a = hh.dataset(f, name)[()].astype(float)
    st = f["results"]["status"][()]
    a = np.where(st.reshape(st.shape + (1,) * (a.ndim - st.ndim)) == 0, a, np.nan)
    return order(a) if order else a
