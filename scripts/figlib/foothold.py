"""Figures for the `foothold` analysis (Piovan & Byl, Figs. 13, 14, 18).

draw(h5file_or_File, out_png):
- several points (a horizon axis, jobs/aslip_fig14*.ini): per horizon N the mean foothold
  error over the steps that succeeded (failed steps counted in the label), the mean thread CPU
  time per decision, and, when N = 3 and N = 5 are present, their first 100 per-step errors
  (Fig. 13);
- one point (jobs/aslip_fig18.ini): the foot placements against the allowed footholds, and per
  step the foothold error, the forward speed (plant and the planner's prediction) and the apex
  height.
Fig. 14 with both inner maps: python3 foothold.py APPROX.h5 NUMERICAL.h5 out.png (bars side by
side, the paper's comparison approximate N = 6 vs numerical N = 2 in the title)."""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hopstab_h5 as hh  # noqa: E402


_open = hh.open_file


def _per_point(f):
    """{N: dict(mean_cm, cpu_ms, steps, fails, err)} for a file with a horizon axis."""
    r = f["results"]
    st = r["status"][()].reshape(-1)
    npts = st.size
    grid = f["grid"]
    if "horizon" in grid:
        hs = grid["horizon"][()].reshape(-1)
    else:
        hs = np.full(npts, float(f["options"]["analysis"].attrs["horizon"]))
    out = {}
    err = r["foothold_error"][()].reshape(npts, -1)
    code = r["step_status"][()].reshape(npts, -1)
    cpu = hh.dataset(f, "cpu_time")[()].reshape(npts, -1)
    for i in range(npts):
        done = np.isfinite(code[i])
        out[int(hs[i])] = dict(mean_cm=100 * r["mean_error"][()].reshape(-1)[i],
                               cpu_ms=(1e3 * np.nanmean(cpu[i][done])
                                       if np.isfinite(cpu[i][done]).any() else np.nan),
                               steps=int(done.sum()), fails=int((code[i][done] != 0).sum()),
                               err=err[i][done] * 100, status=int(st[i]))
    return out


def _bars(ax_err, ax_cpu, data, offset, width, color, name):
    ns = sorted(data)
    x = np.array(ns) + offset
    ax_err.bar(x, [data[n]["mean_cm"] for n in ns], width, color=color, label=name)
    ax_cpu.bar(x, [data[n]["cpu_ms"] for n in ns], width, color=color, label=name)
    for n, xx in zip(ns, x):
        d = data[n]
        txt = f"{d['steps']}" + (f"\n{d['fails']} fail" if d["fails"] else "")
        ax_err.text(xx, d["mean_cm"], txt, ha="center", va="bottom", fontsize=6)


def _fig13(ax, data):
    for n, c in ((3, "g"), (5, "k")):
        if n in data:
            e = data[n]["err"][:100]
            ax.bar(np.arange(len(e)) + (0.2 if n == 5 else -0.2), e, 0.4, color=c, label=f"N = {n}")
    ax.set_xlabel("step")
    ax.set_ylabel("foothold error [cm]")
    ax.set_title("Fig. 13: first 100 steps", fontsize=8)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)


def draw_compare(approx_h5, numerical_h5, out_png):
    a, n = _per_point(_open(approx_h5)), _per_point(_open(numerical_h5))
    fig, axs = plt.subplots(1, 3, figsize=(13, 3.8))
    _bars(axs[0], axs[1], a, -0.2, 0.4, "gold", "approximate")
    _bars(axs[0], axs[1], n, 0.2, 0.4, "C0", "numerical")
    axs[0].set_ylabel("mean foothold error [cm]")
    axs[1].set_ylabel("thread CPU time per decision [ms]")
    axs[1].set_yscale("log")
    for ax in axs[:2]:
        ax.set_xlabel("horizon N")
        ax.set_xticks(sorted(set(a) | set(n)))
        ax.legend(fontsize=7)
    _fig13(axs[2], a)
    t = "Fig. 14 (labels: steps run, failures)"
    if 6 in a and 2 in n:
        t += (f"; approximate N = 6: {a[6]['mean_cm']:.2f} cm, {a[6]['cpu_ms']:.0f} ms/decision; "
              f"numerical N = 2: {n[2]['mean_cm']:.2f} cm, {n[2]['cpu_ms']:.0f} ms "
              "(paper 0.45 vs 3.64 cm)")
    fig.suptitle(t, fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


def fits(f):
    """Bars over a horizon axis, or the one-point foothold plot."""
    if int(np.prod(hh.status(f).shape)) == 1:
        return True
    return hh.needs_axes(f, ["horizon"], max_axes=1)


def draw(h5file, out_png):
    f = _open(h5file)
    r = f["results"]
    st = r["status"][()].reshape(-1)
    npts = st.size
    if npts > 1:
        data = _per_point(f)
        fig, axs = plt.subplots(1, 3, figsize=(13, 3.8))
        _bars(axs[0], axs[1], data, 0.0, 0.6, "C1", "")
        axs[0].set_ylabel("mean foothold error [cm]")
        axs[1].set_ylabel("thread CPU time per decision [ms]")
        axs[1].set_yscale("log")
        for ax in axs[:2]:
            ax.set_xlabel("horizon N")
            ax.set_xticks(sorted(data))
        _fig13(axs[2], data)
        fig.suptitle(hh.title(f, width_inches=fig.get_figwidth(), fontsize=8,
                              what="foothold error and CPU time per decision (labels: steps run, "
                                 "failures)"), fontsize=8)
    else:
        code = r["step_status"][()].reshape(-1)
        done = np.isfinite(code)
        nd = int(done.sum())
        k = np.arange(nd)
        err = r["foothold_error"][()].reshape(-1)[:nd] * 100
        fx = r["foot_x"][()].reshape(-1)[:nd]
        feet = r["footholds"][()].reshape(-1)
        fig, axs = plt.subplots(4, 1, figsize=(9, 8))
        last = np.nanmax(fx) if np.isfinite(fx).any() else 5
        feet = feet[feet <= last + 1]
        axs[0].plot(feet, np.zeros_like(feet), "o", mfc="white", mec="k", label="footholds")
        axs[0].plot(fx, np.zeros_like(fx), "rx", label="foot")
        axs[0].set_xlabel("x [m]")
        axs[0].legend(fontsize=7)
        axs[1].bar(k, np.nan_to_num(err), color="r")
        axs[1].set_ylabel("foothold error [cm]")
        fails = int((code[done] != 0).sum())
        axs[1].set_title(f"mean {np.nanmean(err):.3g} cm over {nd - fails} steps, "
                         f"{fails} failed, status {int(st[0])}", fontsize=8)
        axs[2].bar(np.arange(nd + 1), r["apex_xdot"][()].reshape(-1)[:nd + 1], color="y",
                   label="plant")
        axs[2].plot(k + 1, r["predicted_xdot"][()].reshape(-1)[:nd], "b.", ms=4,
                    label="planner's prediction")
        axs[2].set_ylabel("xdot [m/s]")
        axs[2].legend(fontsize=7)
        axs[3].bar(np.arange(nd + 1), r["apex_y"][()].reshape(-1)[:nd + 1], color="g")
        axs[3].axhline(float(f["options"]["analysis"].attrs["y_des"]), ls=":", color="b")
        axs[3].set_ylim(1.0, None)
        axs[3].set_ylabel("apex y [m]")
        axs[3].set_xlabel("step")
        fig.suptitle(hh.title(f, width_inches=fig.get_figwidth(), fontsize=8,
                              what="foothold placement"), fontsize=8)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    if len(sys.argv) == 4:
        draw_compare(sys.argv[1], sys.argv[2], sys.argv[3])
    else:
        draw(sys.argv[1], sys.argv[2])
