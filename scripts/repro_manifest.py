"""The reproduction manifest (jobs/reproduction.toml): loading, checking and evaluating entries.

Used by scripts/reproduce.py (the command) and scripts/report.py (issue 16's cards). Only the
standard library, numpy and h5py. The manifest format is documented at the top of
jobs/reproduction.toml; this module is its only reader, so keep the two in step.

An entry compares one paper result with ours. "Ours" is computed from result files by
*quantities*: a field of one run, selected by grid coordinates (in the job's written units) and
by trailing indices, restricted to an explicit population (ok points, finite values, or all
points), and reduced (value, min, median, fraction, ...). Result fields are looked up by name,
under /results and then /timings, so fields moving between the two groups do not break the
manifest; failed points are NaN in every field (the runner's contract), which is why every
reduction states what it does with NaN through the population.
"""
import math
import os
import re

import numpy as np

STATUSES = ("reproduced", "explained", "not_reproduced", "not_implemented")
POPULATIONS = ("ok", "finite", "all")
REDUCTIONS = ("value", "all", "min", "max", "mean", "median", "sum", "std", "count",
              "fraction", "argmin", "argmax", "first_below", "first_above")
QUANTITY_KEYS = {"run", "field", "select", "at", "at_count", "population", "where", "reduce",
                 "axis", "threshold", "scale", "expr", "along"}
ENTRY_KEYS = {"id", "paper", "where", "result", "paper_value", "paper_text", "doc", "q", "ours",
              "population", "verdict", "note"}
VERDICT_KEYS = {"status", "value", "tolerance", "check", "explanation", "evidence", "job"}
SCALES = {"deg": 180.0 / math.pi, "%": 100.0, "cm": 100.0, "mm": 1000.0, "ms": 1000.0,
          "us": 1e6}
EXIT_BAD_MANIFEST = 2


class ManifestError(Exception):
    """A manifest problem: message names the file, the entry and the key."""


class EvalError(Exception):
    """A result file does not support an entry (missing field, empty selection, ...)."""


# ------------------------------------------------------------------------------------------
# Loading and validation
# ------------------------------------------------------------------------------------------
def load(path):
    import tomllib
    try:
        with open(path, "rb") as fh:
            m = tomllib.load(fh)
    except FileNotFoundError:
        raise ManifestError(f"{path}: no such file")
    except tomllib.TOMLDecodeError as e:
        raise ManifestError(f"{path}: not valid TOML: {e}")
    validate(m, path)
    return m


def _where(path, entry_id, key):
    return f"{path}: entry '{entry_id}': key '{key}'"


def validate(m, path):
    runs = m.get("runs", {})
    papers = m.get("papers", {})
    docs = m.get("docs", {})
    if not isinstance(runs, dict) or not runs:
        raise ManifestError(f"{path}: [runs] missing or empty")
    for name, r in runs.items():
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise ManifestError(f"{path}: run '{name}': name must be [A-Za-z0-9_.-]+")
        if "job" not in r:
            raise ManifestError(f"{path}: run '{name}': key 'job' missing")
        unknown = set(r) - {"job", "set", "fast", "note"}
        if unknown:
            raise ManifestError(f"{path}: run '{name}': unknown keys {sorted(unknown)} "
                                "(allowed: job, set, fast, note)")
        if not isinstance(r.get("set", []), list):
            raise ManifestError(f"{path}: run '{name}': key 'set' must be a list of strings")
    seen = set()
    entries = m.get("entry", [])
    if not entries:
        raise ManifestError(f"{path}: no [[entry]]")
    for e in entries:
        eid = e.get("id", "?")
        for k in ("id", "paper", "where", "result", "doc", "verdict"):
            if k not in e:
                raise ManifestError(_where(path, eid, k) + " missing")
        if eid in seen:
            raise ManifestError(f"{path}: entry id '{eid}' used twice")
        seen.add(eid)
        unknown = set(e) - ENTRY_KEYS
        if unknown:
            raise ManifestError(_where(path, eid, sorted(unknown)[0]) +
                                f" unknown (allowed: {', '.join(sorted(ENTRY_KEYS))})")
        if e["paper"] not in papers:
            raise ManifestError(_where(path, eid, "paper") +
                                f" = '{e['paper']}' not in [papers] ({', '.join(papers)})")
        if e["doc"].split("/")[0] not in docs:
            raise ManifestError(_where(path, eid, "doc") +
                                f" = '{e['doc']}' not in [docs] ({', '.join(docs)})")
        if "paper_value" not in e and "paper_text" not in e:
            raise ManifestError(_where(path, eid, "paper_value") + " or 'paper_text' missing")
        v = e["verdict"]
        unknown = set(v) - VERDICT_KEYS
        if unknown:
            raise ManifestError(_where(path, eid, "verdict." + sorted(unknown)[0]) +
                                f" unknown (allowed: {', '.join(sorted(VERDICT_KEYS))})")
        st = v.get("status")
        if st not in STATUSES:
            raise ManifestError(_where(path, eid, "verdict.status") +
                                f" = {st!r}: allowed {', '.join(STATUSES)}")
        qs = e.get("q", {})
        if st == "not_implemented":
            if "job" not in v:
                raise ManifestError(_where(path, eid, "verdict.job") +
                                    " missing (the job that will produce ours)")
            continue
        if not qs:
            raise ManifestError(_where(path, eid, "q") + " missing (no quantity to compute)")
        if "ours" not in e:
            raise ManifestError(_where(path, eid, "ours") + " missing (format of our value)")
        if "population" not in e:
            raise ManifestError(_where(path, eid, "population") +
                                " missing (say over which points the statistic is taken)")
        for qn, q in qs.items():
            _validate_quantity(path, eid, qn, q, runs)
        if st == "reproduced":
            if "check" not in v and not ("value" in v and "tolerance" in v):
                raise ManifestError(_where(path, eid, "verdict") + ": a reproduced entry needs "
                                    "'value' + 'tolerance' or a 'check' expression")
        if st in ("explained", "not_reproduced") and "explanation" not in v:
            raise ManifestError(_where(path, eid, "verdict.explanation") + " missing")
        if st == "explained":
            ev = v.get("evidence", [])
            if not ev:
                raise ManifestError(_where(path, eid, "verdict.evidence") +
                                    " missing: an explanation needs the run that shows it")
            for r in ev:
                if r not in runs:
                    raise ManifestError(_where(path, eid, "verdict.evidence") +
                                        f": run '{r}' not in [runs]")
        if "value" in v and v["value"] not in qs:
            raise ManifestError(_where(path, eid, "verdict.value") +
                                f" = '{v['value']}' is not a quantity of the entry")
        if "tolerance" in v:
            tol = v["tolerance"]
            if not isinstance(tol, dict) or not set(tol) <= {"abs", "rel"} or not tol:
                raise ManifestError(_where(path, eid, "verdict.tolerance") +
                                    " must be {abs = ..} and/or {rel = ..}")


def _validate_quantity(path, eid, qn, q, runs):
    key = f"q.{qn}"
    unknown = set(q) - QUANTITY_KEYS
    if unknown:
        raise ManifestError(_where(path, eid, f"{key}.{sorted(unknown)[0]}") +
                            f" unknown (allowed: {', '.join(sorted(QUANTITY_KEYS))})")
    if "expr" in q:
        return
    for k in ("run", "field"):
        if k not in q:
            raise ManifestError(_where(path, eid, f"{key}.{k}") + " missing")
    if q["run"] not in runs:
        raise ManifestError(_where(path, eid, f"{key}.run") + f" = '{q['run']}' not in [runs]")
    pop = q.get("population", "ok")
    if pop not in POPULATIONS:
        raise ManifestError(_where(path, eid, f"{key}.population") +
                            f" = {pop!r}: allowed {', '.join(POPULATIONS)}")
    red = q.get("reduce", "value")
    if red not in REDUCTIONS:
        raise ManifestError(_where(path, eid, f"{key}.reduce") +
                            f" = {red!r}: allowed {', '.join(REDUCTIONS)}")
    if red in ("argmin", "argmax") and "axis" not in q:
        raise ManifestError(_where(path, eid, f"{key}.axis") + f" missing (reduce = {red})")
    if red in ("first_below", "first_above") and "threshold" not in q:
        raise ManifestError(_where(path, eid, f"{key}.threshold") + f" missing ({red})")
    sc = q.get("scale", 1.0)
    if isinstance(sc, str) and sc not in SCALES:
        raise ManifestError(_where(path, eid, f"{key}.scale") +
                            f" = {sc!r}: a number or one of {', '.join(SCALES)}")


# ------------------------------------------------------------------------------------------
# Reading result files
# ------------------------------------------------------------------------------------------
def _s(v):
    return v.decode() if isinstance(v, bytes) else str(v)


class ResultFile:
    """One result file: the grid as written coordinates and fields looked up by name."""

    def __init__(self, path):
        import h5py
        self.path = path
        self.f = h5py.File(path, "r")
        if "results" not in self.f or "status" not in self.f["results"]:
            raise EvalError(f"{path}: not a hopstab result file (no /results/status)")
        self.status = self.f["results/status"][()]
        self.grid_shape = self.status.shape
        self.mode = _s(self.f.attrs.get("grid_mode", "cartesian"))
        self.coords = {}  # axis name -> written values broadcast to the grid shape
        self.keys = {}    # "model.k_tilde" -> "k_tilde"
        self.factors = {}
        grid = self.f["grid"]
        axis_names = [n for n in grid if n != "index"]
        for k, name in enumerate(axis_names):
            d = grid[name]
            factor = float(d.attrs.get("written_factor", 1.0))
            vals = d[()] / factor
            if self.mode == "cartesian" and len(self.grid_shape) == len(axis_names):
                shape = [1] * len(self.grid_shape)
                shape[k] = len(vals)
                vals = np.broadcast_to(vals.reshape(shape), self.grid_shape)
            else:
                vals = np.broadcast_to(vals, self.grid_shape)
            self.coords[name] = vals
            self.keys[_s(d.attrs.get("key", name))] = name
            self.factors[name] = factor

    def axis(self, name):
        if name in self.coords:
            return name
        if name in self.keys:
            return self.keys[name]
        raise EvalError(f"{self.path}: no grid axis '{name}' (axes: {', '.join(self.coords)})")

    def dataset(self, field):
        for group in ("results", "timings"):
            if group in self.f and field in self.f[group]:
                return self.f[group][field]
        names = sorted(k for g in ("results", "timings") if g in self.f for k in self.f[g])
        raise EvalError(f"{self.path}: no field '{field}' (fields: {', '.join(names)})")

    def trailing_dims(self, ds):
        """Names of the dataset's trailing dimensions: the dimension-scale labels where the
        file has them, else positions '0', '1', ... (both are accepted by 'at')."""
        names = []
        g = len(self.grid_shape)
        for i in range(g, ds.ndim):
            label = ""
            try:
                label = _s(ds.dims[i].label)
                if not label and len(ds.dims[i]):
                    label = _s(ds.dims[i][0].name).rsplit("/", 1)[-1]
            except Exception:  # files without dimension scales
                label = ""
            names.append(label)
        return names

    def labels_of(self, ds, i):
        try:
            if len(ds.dims[i]) and "labels" in ds.dims[i][0].attrs:
                return [_s(x) for x in ds.dims[i][0].attrs["labels"]]
        except Exception:
            pass
        return None


def _close(a, b):
    return np.isclose(a, b, rtol=1e-9, atol=1e-12)


class Evaluator:
    """Evaluates the quantities of entries against result files under results_dir."""

    def __init__(self, manifest, results_dir):
        self.m = manifest
        self.dir = results_dir
        self.files = {}

    def result_path(self, run):
        return os.path.join(self.dir, f"{run}.h5")

    def file(self, run):
        if run not in self.files:
            p = self.result_path(run)
            if not os.path.exists(p):
                raise EvalError(f"{p}: missing (run it with --run-missing)")
            self.files[run] = ResultFile(p)
        return self.files[run]

    # -- one quantity ------------------------------------------------------------------
    def _load(self, rf, field, q):
        """Field values of the selected points: array [n_selected, *trailing], the selected
        points' status and their coordinates."""
        g = len(rf.grid_shape)
        if field.startswith("@"):
            # a grid coordinate as a field (written units): e.g. the theta_td range of the
            # ok points
            ds = None
            data = np.array(rf.coords[rf.axis(field[1:])])
        else:
            ds = rf.dataset(field)
            data = ds[()]
        if data.shape[:g] != rf.grid_shape:
            raise EvalError(f"{rf.path}: field '{field}' shape {data.shape} does not start "
                            f"with the grid shape {rf.grid_shape}")
        mask = np.ones(rf.grid_shape, bool)
        for axis, want in q.get("select", {}).items():
            name = rf.axis(axis)
            wants = want if isinstance(want, list) else [want]
            m = np.zeros(rf.grid_shape, bool)
            for w in wants:
                m |= _close(rf.coords[name], float(w))
            if not m.any():
                vals = np.unique(rf.coords[name])
                raise EvalError(f"{rf.path}: select {axis} = {want}: no grid point there "
                                f"(values: {', '.join(f'{v:g}' for v in vals[:12])}"
                                f"{' ...' if len(vals) > 12 else ''})")
            mask &= m
        sel = data[mask]  # [n_sel, *trailing]
        status = rf.status[mask]
        coords = {k: v[mask] for k, v in rf.coords.items()}
        # trailing selection: by dimension name or position, index or label
        names = rf.trailing_dims(ds) if ds is not None else []
        at = dict(q.get("at", {}))
        count_field = q.get("at_count")
        idx = [slice(None)] * (sel.ndim - 1)
        for key, val in at.items():
            pos = None
            if key in names and key != "":
                pos = names.index(key)
            elif str(key).isdigit() and int(key) < len(idx):
                pos = int(key)
            if pos is None:
                raise EvalError(f"{rf.path}: field '{field}': no trailing dimension '{key}' "
                                f"(dims: {', '.join(n or str(i) for i, n in enumerate(names))})")
            if isinstance(val, str):
                labels = rf.labels_of(ds, g + pos)
                if not labels or val not in labels:
                    raise EvalError(f"{rf.path}: field '{field}': no label '{val}' on trailing "
                                    f"dimension {key} (labels: {labels})")
                val = labels.index(val)
            n = sel.shape[1 + pos]
            if not -n <= int(val) < n:
                raise EvalError(f"{rf.path}: field '{field}': index {val} out of range for "
                                f"trailing dimension {key} of length {n}")
            idx[pos] = int(val)
        sel = sel[(slice(None), *idx)]
        if count_field is not None:
            # the last valid entry of a history: index count - 1 (per point) on the one
            # remaining trailing dimension
            if sel.ndim != 2:
                raise EvalError(f"{rf.path}: at_count needs exactly one trailing dimension "
                                f"left in '{field}' (has {sel.ndim - 1})")
            cnt = rf.dataset(count_field)[()][mask]
            out = np.full(sel.shape[0], np.nan)
            for i, c in enumerate(cnt):
                if np.isfinite(c) and 1 <= c <= sel.shape[1]:
                    out[i] = sel[i, int(c) - 1]
            sel = out
        return sel, status, coords, mask

    def quantity(self, q, env):
        if "expr" in q:
            return Value(_eval_expr(q["expr"], {k: v.raw for k, v in env.items()}),
                         n_pop=None, n_sel=None)
        rf = self.file(q["run"])
        x, status, coords, mask = self._load(rf, q["field"], q)
        pop = q.get("population", "ok")
        n_sel = x.shape[0]
        ok = status == 0
        shape_pt = (-1,) + (1,) * (x.ndim - 1)
        if pop == "ok":
            member = np.broadcast_to(ok.reshape(shape_pt), x.shape)
        elif pop == "finite":
            member = np.isfinite(x)
        else:
            member = np.ones(x.shape, bool)
        cond = np.ones(x.shape, bool)
        if "where" in q:
            names = {"x": x, "status": np.broadcast_to(status.reshape(shape_pt), x.shape)}
            for n in _names(q["where"]):
                if n in names or n in _SAFE:
                    continue
                if n in coords:
                    names[n] = np.broadcast_to(coords[n].reshape(shape_pt), x.shape)
                    continue
                other, _, _, _ = self._load(rf, n, {k: q[k] for k in ("select", "at", "at_count")
                                                     if k in q})
                names[n] = np.broadcast_to(other.reshape(other.shape + (1,) *
                                                         (x.ndim - other.ndim)), x.shape)
            with np.errstate(invalid="ignore"):
                cond = np.asarray(_eval_expr(q["where"], names), bool)
        red = q.get("reduce", "value")
        scale = q.get("scale", 1.0)
        scale = SCALES[scale] if isinstance(scale, str) else float(scale)
        def points(mask):
            # grid points with at least one member element: n in the docs counts points
            return int(mask.reshape(mask.shape[0], -1).any(axis=1).sum()) if mask.size else 0

        n_pop = points(member)
        with np.errstate(invalid="ignore", divide="ignore"):
            if red == "fraction":
                n_el = int(member.sum())
                v = float((member & cond).sum()) / n_el if n_el else np.nan
                return Value(v * scale, n_pop, n_sel, n_true=int((member & cond).sum()))
            if red == "count":
                return Value(float((member & cond).sum()), n_pop, n_sel)
            use = member & cond
            vals = np.where(use, x, np.nan)
            if red in ("first_below", "first_above"):
                # per selected point: the first index along the remaining trailing dimension
                # where the value crosses the threshold (NaN if never); then 'all'
                if vals.ndim != 2:
                    raise EvalError(f"{rf.path}: {red} needs one trailing dimension left")
                th = float(q["threshold"])
                hit = vals < th if red == "first_below" else vals > th
                out = np.array([float(np.argmax(h)) if h.any() else np.nan for h in hit])
                return Value(out * scale, n_pop, n_sel)
            if red == "all":
                return Value(np.squeeze(vals) * scale, points(use), n_sel)
            flat = x[use]
            n_use = int(use.sum())
            if red == "value":
                if vals.size != 1:
                    raise EvalError(f"{rf.path}: field '{q['field']}': reduce = value needs "
                                    f"one element, the selection has {vals.size}")
                return Value(float(vals.ravel()[0]) * scale, n_pop, n_sel)
            if n_use == 0:
                return Value(np.nan, n_pop, n_sel)
            fin = flat[np.isfinite(flat)]
            if red in ("argmin", "argmax"):
                # the grid coordinate (written units) of the extreme point of the population
                if vals.ndim != 1:
                    raise EvalError(f"{rf.path}: {red} needs the trailing dimensions selected "
                                    f"with 'at' (field '{q['field']}' has {vals.ndim - 1} left)")
                i = np.nanargmin(vals) if red == "argmin" else np.nanargmax(vals)
                return Value(float(coords[rf.axis(q["axis"])][i]), n_pop, n_sel)
            fn = {"min": np.nanmin, "max": np.nanmax, "mean": np.nanmean,
                  "median": np.nanmedian, "sum": np.nansum, "std": np.nanstd}[red]
            if pop == "all" and not np.all(np.isfinite(flat)):
                # 'all' does not drop NaN silently: a NaN in the population makes the
                # statistic NaN (use population = finite or ok to say what is dropped)
                return Value(np.nan, points(use), n_sel)
            return Value(float(fn(fin)) * scale if fin.size else np.nan,
                         points(use & np.isfinite(x)), n_sel)


class Value:
    """A computed quantity: a number or an array, with its population sizes."""

    def __init__(self, v, n_pop, n_sel, n_true=None):
        self.raw = v
        self.n_pop = n_pop
        self.n_sel = n_sel
        self.n_true = n_true

    def __format__(self, spec):
        return fmt(self.raw, spec)


def fmt(v, spec=""):
    a = np.asarray(v, dtype=float)
    if a.ndim == 0:
        x = float(a)
        if not np.isfinite(x):
            return "NaN" if np.isnan(x) else ("inf" if x > 0 else "-inf")
        return format(x, spec or "g")
    return " / ".join(fmt(x, spec) for x in a.ravel())


# ------------------------------------------------------------------------------------------
# Expressions (check rules and derived quantities): numpy arithmetic on named quantities
# ------------------------------------------------------------------------------------------
_SAFE = {"abs": np.abs, "min": np.minimum, "max": np.maximum, "all": np.all, "any": np.any,
         "isnan": np.isnan, "isfinite": np.isfinite, "sqrt": np.sqrt, "nanmax": np.nanmax,
         "nanmin": np.nanmin, "diff": np.diff, "array": np.array, "len": len, "sum": np.sum,
         "nanmedian": np.nanmedian, "where": np.where, "log": np.log, "pi": math.pi,
         "True": True, "False": False, "nan": np.nan, "inf": np.inf}


def _names(expr):
    try:
        return set(compile(expr, "<expr>", "eval").co_names)
    except SyntaxError as e:
        raise EvalError(f"expression {expr!r}: {e}")


def _eval_expr(expr, names):
    unknown = _names(expr) - set(names) - set(_SAFE)
    if unknown:
        raise EvalError(f"expression {expr!r}: unknown names {sorted(unknown)} "
                        f"(known: {', '.join(sorted(names))})")
    env = dict(_SAFE)
    env.update(names)
    with np.errstate(invalid="ignore", divide="ignore"):
        return eval(compile(expr, "<expr>", "eval"), {"__builtins__": {}}, env)


# ------------------------------------------------------------------------------------------
# Entries
# ------------------------------------------------------------------------------------------
class Outcome:
    def __init__(self, entry):
        self.entry = entry
        self.values = {}
        self.ours = ""
        self.passed = None   # the verdict rule holds (None: no rule)
        self.error = None    # EvalError text (missing file, bad selection)
        self.note = ""

    @property
    def status(self):
        return self.entry["verdict"]["status"]

    @property
    def failed(self):
        """The entry breaks the check: a reproduced number outside its tolerance, or the test
        behind an explanation no longer holding, or the result cannot be evaluated."""
        if self.status == "not_implemented":
            return False
        if self.error:
            return True
        return self.status in ("reproduced", "explained") and self.passed is False


def runs_of(entry):
    out = []
    for q in entry.get("q", {}).values():
        if "run" in q and q["run"] not in out:
            out.append(q["run"])
    return out


def evaluate(ev, entry, repo_root="."):
    out = Outcome(entry)
    v = entry["verdict"]
    if v["status"] == "not_implemented":
        job = v["job"]
        if any(os.path.exists(os.path.join(repo_root, p)) for p in _glob_paths(repo_root, job)):
            out.note = f"{job} exists now: give this entry its quantities and a verdict"
        return out
    try:
        env = {}
        for qn, q in entry["q"].items():
            env[qn] = ev.quantity(q, env)
        out.values = env
        out.ours = entry["ours"].format(**env)
        raw = {k: x.raw for k, x in env.items()}
        rule = None
        if "value" in v and "tolerance" in v:
            rule = _within(raw[v["value"]], entry.get("paper_value"), v["tolerance"])
        if "check" in v:
            c = bool(np.all(_eval_expr(v["check"], raw)))
            rule = c if rule is None else (rule and c)
        out.passed = rule
        if v["status"] == "not_reproduced" and rule:
            out.note = "the rule now holds: consider marking this entry reproduced"
    except (EvalError, KeyError, ValueError, IndexError) as e:
        out.error = str(e)
    return out


def _glob_paths(root, pattern):
    import glob
    return glob.glob(os.path.join(root, pattern))


def _within(ours, paper, tol):
    if paper is None or isinstance(paper, str):
        raise EvalError("tolerance given but paper_value is not a number or range")
    o = np.asarray(ours, float)
    a = float(tol.get("abs", 0.0))
    r = float(tol.get("rel", 0.0))
    if isinstance(paper, list) and len(paper) == 2 and isinstance(paper[0], list) is False \
            and o.ndim == 0:
        lo, hi = float(paper[0]), float(paper[1])
        return bool(lo - a - r * abs(lo) <= o <= hi + a + r * abs(hi))
    p = np.asarray(paper, float)
    return bool(np.all(np.abs(o - p) <= a + r * np.abs(p)))


def tolerance_text(v):
    tol = v.get("tolerance")
    parts = []
    if tol:
        if "abs" in tol:
            parts.append(f"+-{tol['abs']:g}")
        if "rel" in tol:
            parts.append(f"+-{100 * tol['rel']:g} %")
    if "check" in v:
        parts.append(f"`{v['check']}`")
    return ", ".join(parts)
