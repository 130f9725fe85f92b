"""Helpers shared by the figure modules: reading axes in the units the job used, status masks,
titles with the fixed parameters."""
import numpy as np

OK = 0
PENDING = -1


def open_file(h5file):
    """An open h5py.File as is, or a path opened read-only (draw() accepts either)."""
    import h5py
    return h5file if isinstance(h5file, h5py.File) else h5py.File(h5file, "r")


def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


def axes(f):
    """[(label, values in the job's written unit, key)] in grid order."""
    out = []
    for name, d in f["grid"].items():
        if name == "index":
            continue
        unit = _s(d.attrs.get("written_unit", "")) or _s(d.attrs.get("units", ""))
        factor = float(d.attrs.get("written_factor", 1.0))
        label = f"{name} [{unit}]" if unit and unit != "1" else name
        if "labels" in d.attrs:  # an enumerated key: values are choice indices
            names = [_s(x) for x in d.attrs["labels"]]
            label = f"{name} (" + ", ".join(f"{i:g} = {n}" for i, n in zip(d[()], names)) + ")"
        out.append((label, d[()] / factor, _s(d.attrs.get("key", name))))
    return out


def fixed_parameters(f, skip_keys=()):
    """'mass=80, l0=1, ...' of the model options that are not grid axes."""
    grid_keys = {k for _, _, k in axes(f)}
    parts = []
    if "options" in f and "model" in f["options"]:
        for k, v in f["options"]["model"].attrs.items():
            if f"model.{k}" in grid_keys or k in skip_keys or not np.isfinite(v):
                continue
            parts.append(f"{k}={v:.4g}")
    for k, v in (f["options"]["analysis"].attrs.items() if "analysis" in f.get("options", {}) else []):
        if f"analysis.{k}" in grid_keys or k.startswith(("newton", "fd_", "stability")):
            continue
        parts.append(f"{k}={v:.4g}")
    return ", ".join(parts)


def title(f, what):
    return f"{_s(f.attrs['job_name'])}: {what}\n{fixed_parameters(f)}"


def field_names(group):
    """The fields of /results (or /timings): its datasets minus the group's own coordinates
    (dimension scales, and the axes of a zip or random grid), docs/SCHEMA.md."""
    import h5py
    coords = set()
    for d in group.values():
        coords.update(_s(d.attrs.get("coordinates", "")).split())
    return [n for n, d in group.items() if n not in coords and not h5py.h5ds.is_scale(d.id)]


def status(f):
    return f["results"]["status"][()]
