"""Helpers shared by the figure modules: reading axes in the units the job used, status masks,
titles with the fixed parameters as the job file wrote them.

Both result-file layouts are read: the first (all fields in /results, grid scales in /grid)
and the xarray one of docs/CONTRACTS.md (dimension scales of the grid axes and of the trailing
dims also inside /results, run-dependent fields in /timings). Fields are looked up by name;
datasets that are dimension scales are never fields. Failed points may hold anything (old
files: the analysis' partial values; new files: NaN), so values are masked by status."""
import re
import textwrap

import numpy as np

OK = 0
PENDING = -1
NOT_IN_SHARD = -2


def lock_held(path):
    """True while a hopstab run holds the output's lock (flock on PATH.lock, lib/io/lock.cpp);
    a lock file that is a symlink is not followed."""
    import fcntl
    import os
    try:
        fd = os.open(path + ".lock", os.O_RDONLY | os.O_NOFOLLOW)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def open_file(h5file):
    """An open h5py.File as is, or a path opened read-only (draw() accepts either)."""
    import h5py
    return h5file if isinstance(h5file, h5py.File) else h5py.File(h5file, "r")


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def attr(obj, name, default=""):
    v = obj.attrs.get(name, default)
    if isinstance(v, np.ndarray) and v.shape == ():
        v = v[()]
    return _s(v) if isinstance(v, (bytes, str)) else v


def _is_scale(d):
    return _s(d.attrs.get("CLASS", b"")) == "DIMENSION_SCALE"


def axes(f):
    """[(label, values in the job's written unit, key)] in grid order."""
    out = []
    for a in grid_axes(f):
        out.append((a["label"], a["values"], a["key"]))
    return out


def grid_axes(f):
    """The grid axes in grid order, each a dict: name, key, label (with the written unit),
    values (in the written unit; choice indices for an enumerated axis), labels (choice names
    or None), unit (written), si (values as stored)."""
    out = []
    for name, d in f["grid"].items():
        if name == "index":
            continue
        unit = _s(d.attrs.get("written_unit", "")) or _s(d.attrs.get("units", ""))
        factor = float(d.attrs.get("written_factor", 1.0)) or 1.0
        si = d[()].astype(float)
        if unit == "rad" and "written_unit" not in d.attrs:  # an old file: show degrees
            unit, factor = "deg", np.pi / 180
        names = [_s(x) for x in d.attrs["labels"]] if "labels" in d.attrs else None
        label = f"{name} [{unit}]" if unit and unit != "1" and not names else name
        out.append(dict(name=name, key=_s(d.attrs.get("key", name)), label=label,
                        values=si / factor, si=si, labels=names, unit="" if unit == "1" else unit))
    return out


def grid_mode(f):
    return attr(f, "grid_mode", "cartesian") or "cartesian"


def reason_names(f):
    """{status code: name} from the status dataset's attributes (fallback: the code)."""
    st = f["results"]["status"]
    if "reason_codes" in st.attrs and "reason_names" in st.attrs:
        return {int(c): _s(n) for c, n in zip(st.attrs["reason_codes"], st.attrs["reason_names"])}
    return {OK: "ok", PENDING: "pending", NOT_IN_SHARD: "not_in_shard"}


def status_counts(f):
    """[(code, name, count)] of the points' outcomes, ok first, then failures by count."""
    st = status(f)
    names = reason_names(f)
    vals, counts = np.unique(st, return_counts=True)
    rows = [(int(v), names.get(int(v), f"code {int(v)}"), int(c)) for v, c in zip(vals, counts)]
    return sorted(rows, key=lambda r: (r[0] != OK, r[0] < 0, -r[2], r[0]))


def field(f, name):
    """(values as float in the shown unit, unit shown, doc): rad -> deg; NaN where the point is
    not ok."""
    d = f["results"][name]
    v = d[()].astype(float)
    unit = _s(d.attrs.get("units", ""))
    if unit == "rad":
        v, unit = np.degrees(v), "deg"
    elif unit == "rad/s":
        v, unit = np.degrees(v), "deg/s"
    st = status(f)
    mask = (st == OK).reshape(st.shape + (1,) * (v.ndim - st.ndim))
    v = np.where(mask, v, np.nan)
    return v, ("" if unit == "1" else unit), _s(d.attrs.get("doc", ""))


# ---- the job as written ------------------------------------------------------------------

def _strip_comment(v):
    return re.split(r"\s[;#]|^[;#]", v, maxsplit=1)[0].strip()


def written_values(f):
    """{'section.key': value text as written} from /provenance/job_sources (the including file's
    own keys override included ones, so the first source that sets a key wins) and
    job_overrides (--set, wins over all). Empty if the file has no sources."""
    prov = f.get("provenance")
    if prov is None:
        return {}
    out = {}
    text = attr(prov, "job_sources", "")
    for block in text.split("### ")[1:]:
        section, seen = "", {}
        for line in block.splitlines()[1:]:
            line = line.strip()
            if not line or line[0] in ";#":
                continue
            m = re.match(r"^\[(\w+)\]$", line)
            if m:
                section = m.group(1)
                continue
            if "=" in line and section:
                k, v = line.split("=", 1)
                seen[f"{section}.{k.strip()}"] = _strip_comment(v)
        for k, v in seen.items():
            out.setdefault(k, v)
    for line in attr(prov, "job_overrides", "").splitlines():
        if "=" in line:
            k, v = line.split("=", 1)
            out[k.strip()] = v.strip()
    return out


# Numerical tuning keys: they do not describe the experiment.
_TUNING = re.compile(r"^(newton_|fd_|opt_|lqr_|rank_tol|flight_|traj_|approx_)")


def fixed_point_guess(f):
    """For a fixed-point file (a /results/pinned field over the state): (held, guessed), the
    state components the search held at their [analysis] value at every computed point, and the others,
    which were only its initial guess (issue 15: a guess is never labelled as the result)."""
    r = f["results"] if "results" in f else None
    if r is None or "pinned" not in r:
        return None
    p = r["pinned"]
    try:
        labels = [_s(x) for x in p.dims[p.ndim - 1][0].attrs["labels"]]
        pinned = np.asarray(p[()], dtype=float).reshape(-1, p.shape[-1])
    except (KeyError, IndexError, ValueError):
        return None
    if len(labels) != pinned.shape[1]:
        return None
    pinned = pinned[np.isfinite(pinned).all(axis=1)]  # failed points are NaN in every field
    if not pinned.shape[0]:
        return None
    held = {labels[i] for i in range(len(labels)) if (pinned[:, i] == 1).all()}
    return held, set(labels) - held


def fixed_parameters(f, skip_keys=()):
    """'gamma=20, y=1.2 m (held), controller=vpp_deadbeat, guess: xdot=3 ...': the model and
    analysis values the job wrote that are not grid axes, in the job's words (units, choice
    names); single-valued grid axes are fixed values too. In a fixed-point file the initial
    state keys the search solved for are marked as its guess, the pinned ones as held."""
    text = _fixed_parameters(f, skip_keys)
    guess = fixed_point_guess(f)
    if not guess or not text:
        return text
    held, guessed = guess
    parts, guesses = [], []
    for part in text.split(", "):
        key = part.split("=", 1)[0]
        if key in guessed:
            guesses.append(part)
        elif key in held:
            parts.append(part + " (held)")
        else:
            parts.append(part)
    if guesses:
        parts.append("Newton's initial guess: " + ", ".join(guesses))
    return ", ".join(parts)


def _fixed_parameters(f, skip_keys=()):
    axs = grid_axes(f)
    grid_keys = {a["key"] for a in axs if len(a["values"]) > 1}
    parts = []
    for a in axs:
        if len(a["values"]) == 1:
            parts.append(f"{a['name']}={axis_value_text(a, 0)}")
    written = written_values(f)
    if written:
        for k, v in written.items():
            sec, _, key = k.partition(".")
            if sec not in ("model", "analysis") or key in ("name", "include") or k in grid_keys:
                continue
            if key in skip_keys or _TUNING.match(key) or f"{sec}.{key}" in {a["key"] for a in axs}:
                continue
            parts.append(f"{key}={v}")
        return ", ".join(parts)
    # No sources (a hand-made file): the stored SI values.
    for sec in ("model", "analysis"):
        g = f.get("options", {}).get(sec) if "options" in f else None
        for k, v in (g.attrs.items() if g is not None else []):
            if f"{sec}.{k}" in grid_keys or k in skip_keys or _TUNING.match(k):
                continue
            if np.isfinite(v):
                parts.append(f"{k}={v:.4g}")
    return ", ".join(parts)


def axis_value_text(a, i):
    """One axis value as text: the choice name of an enumerated axis, else number + unit."""
    if a["labels"]:
        k = int(round(a["values"][i]))
        return a["labels"][k] if 0 <= k < len(a["labels"]) else f"{a['values'][i]:g}"
    return f"{a['values'][i]:.4g}" + (f" {a['unit']}" if a["unit"] else "")


def wrap(text, width_inches, fontsize):
    """Text wrapped to a figure width (a character is about 0.55 em wide)."""
    chars = max(20, int(width_inches * 72 / (0.55 * fontsize)))
    return "\n".join(textwrap.fill(p, chars) for p in text.split("\n"))


def title(f, what, width_inches=None, fontsize=9):
    """'job: what' and the fixed parameters, wrapped to the figure width (default: a 6.5 in
    figure at 8 pt, the narrowest the modules draw) so that no title is cut at the edges."""
    head = f"{attr(f, 'job_name')}: {what}"
    fixed = fixed_parameters(f)
    text = head + ("\n" + fixed if fixed else "")
    return wrap(text, width_inches or 6.5, fontsize if width_inches else 8)


def field_names(obj):
    """The per-point fields of a file's /results (or of a /results or /timings group), in file
    order: its datasets minus status and the group's own coordinates (dimension scales, and
    the axes of a zip or random grid), docs/SCHEMA.md."""
    import h5py
    group = obj["results"] if isinstance(obj, h5py.File) else obj
    coords = set()
    for d in group.values():
        coords.update(_s(d.attrs.get("coordinates", "")).split())
    return [n for n, d in group.items()
            if n != "status" and n not in coords and isinstance(d, h5py.Dataset)
            and not h5py.h5ds.is_scale(d.id)]


def status(f):
    return f["results"]["status"][()]


# ---- for the paper modules' fits(f) --------------------------------------------------------

def axis_keys(f):
    """Short names (model.mu -> mu) of the grid axes with more than one value."""
    return [a["key"].split(".")[-1] for a in grid_axes(f) if len(a["values"]) > 1]


def needs_axes(f, names, cartesian=True, max_axes=None):
    """True if the grid is cartesian (when asked) and has the named axes (and at most
    max_axes varying ones), else a short reason for scripts/figures.py."""
    if cartesian and grid_mode(f) != "cartesian":
        return f"needs a cartesian grid, not {grid_mode(f)}"
    have = axis_keys(f)
    missing = [n for n in names if n not in have]
    if missing:
        return f"needs grid axes {', '.join(missing)} (has {', '.join(have) or 'none'})"
    if max_axes is not None and len(have) > max_axes:
        return f"draws at most {max_axes} varying axes (has {len(have)}: {', '.join(have)})"
    return True


def few_points(f, n):
    """True if the file has at most n points (per-point history figures), else a reason."""
    p = int(np.prod(status(f).shape))
    return True if p <= n else f"draws one panel per point, at most {n} (has {p})"


def dim_scales(ds):
    """Per dimension of a /results dataset: the attached grid-axis scales. In the xarray layout
    the same axis also has a scale inside /results (no key, no written unit): the /grid one is
    preferred, so both layouts give the same (key, values in SI, units) list per dimension."""
    out = []
    for d in range(len(ds.dims)):
        scales = list(ds.dims[d].values())
        grid = [s for s in scales if s.name.startswith("/grid/")]
        out.append([(_s(s.attrs.get("key", s.name.split("/")[-1])), s[()],
                     _s(s.attrs.get("units", ""))) for s in (grid or scales)])
    return out


def first_scales(ds):
    """[(key, values in SI, units)] of the first grid scale per dimension ((None, None, '') for
    a dimension without one)."""
    return [s[0] if s else (None, None, "") for s in dim_scales(ds)]


def dataset(f, name):
    """A field by name: /results/<name>, else /timings/<name> (run-dependent fields such as CPU
    times move there in the xarray layout); KeyError naming both if neither has it."""
    for g in ("results", "timings"):
        if g in f and name in f[g]:
            return f[g][name]
    raise KeyError(f"no field '{name}' in /results or /timings")
