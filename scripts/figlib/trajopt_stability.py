"""Open-loop playback stability of the moving-mass hopper (Ambrose & Ames sec. III-B):
lambda_max per grid point beside the paper's, and the apex-height histories after the
perturbation."""
import contextlib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import os as _os  # noqa: E402
import sys as _sys  # noqa: E402
_sys.path.insert(0, _os.path.dirname(_os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402

PAPER = {(1, 0): 1.711, (1, 1): 0.332, (2, 0): 0.803}


def fits(f):
    return hh.few_points(f, 8)


def draw(h5file, out_png):
    opened = h5file if isinstance(h5file, h5py.File) else None
    with (contextlib.nullcontext(opened) if opened else h5py.File(h5file, "r")) as f:
        # Fields of /results and /timings alike (the xarray layout moves timings there).
        r = {k: g[k][()] for name in ("timings", "results") if name in f
             for g in [f[name]] for k in g.keys()}
        g = {k: f["grid"][k][()] for k in f["grid"].keys() if k != "index"}
        name = f.attrs["job_name"]
        name = name.decode() if isinstance(name, bytes) else str(name)
    n = r["lambda_max"].size
    springs = next((v for k, v in g.items() if "springs" in k), np.full(n, 2.0)).ravel()
    kp = next((v for k, v in g.items() if "pd_kp" in k), np.zeros(n)).ravel()
    labels, ours, paper = [], [], []
    for i in range(n):
        s = int(round(springs[i]))
        pd = kp[i] > 0
        labels.append(("single" if s == 1 else "double") + (" + PD on y" if pd else " open loop"))
        ours.append(r["lambda_max"].ravel()[i])
        paper.append(PAPER.get((s, int(pd)), np.nan))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13, 5))
    x = np.arange(n)
    a1.bar(x - 0.2, ours, 0.4, label="ours (stand-in parameters)")
    a1.bar(x + 0.2, paper, 0.4, label="paper")
    a1.axhline(1.0, color="k", ls="--")
    a1.set_xticks(x)
    a1.set_xticklabels(labels)
    a1.set_ylabel("lambda_max")
    a1.set_title("lambda_max at H_f = 0.3 m")
    a1.legend()
    hist = r["history_dz"].reshape(n, -1)
    cnt = r["history_count"].ravel()
    for i in range(n):
        k = int(cnt[i]) if np.isfinite(cnt[i]) else 0
        a2.plot(np.arange(1, k + 1), 1e3 * hist[i, :k], "o-", label=labels[i])
    a2.set_xlabel("hop")
    a2.set_ylabel("apex z_b - z_b* [mm]")
    a2.set_title("apex height after a perturbation (history stops at a failure)")
    a2.legend()
    fig.suptitle(f"{name}: open-loop playback with time reset")
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)
