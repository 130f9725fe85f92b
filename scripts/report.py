#!/usr/bin/python3
"""A static HTML report of a folder of hopstab result files (no server: open it from disk).

usage: scripts/report.py DIR [-o DIR/report.html] [--manifest jobs/reproduction.toml]
                         [--no-figures]

One card per result file below DIR: job name, model, analysis, grid, point counts by reason,
run state (complete; partial with pending points and an ETA from the last run's rate; failed),
its figure (scripts/figures.py), a link to the file, and the paper comparison entries of the
reproduction manifest that use it. An index at the top lists the files by paper and figure.
Figures go to DIR/report_files/. Written by `hopstab report DIR`. With scripts/repro_manifest.py
(issue 14) importable, each comparison also shows ours, evaluated on the file, and its check.

The manifest (docs/CONTRACTS.md, issue 14) is read defensively: an entry belongs to a file when
one of its quantities' runs (q.NAME.run, [runs.NAME] -> RESULTS/NAME.h5) or its job names it;
a missing or unreadable manifest only drops the comparisons (and says so in the page).

exit codes: 0 written, 2 bad usage (no such folder, no result files), 4 DIR/report.html exists
and was not written by this script (never overwritten).
"""
import python_env  # re-runs under /usr/bin/python3, or one line naming what is missing

python_env.require('h5py', 'numpy', 'matplotlib')

import argparse
import datetime
import html
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(HERE)
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "figlib"))

GENERATOR = "hopstab report.py"
EXIT_USAGE, EXIT_CONFLICT = 2, 4


def esc(x):
    return html.escape(str(x), quote=True)


def natural_key(s):
    """'Fig. 2' before 'Fig. 10'."""
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", str(s))]


def fmt_seconds(s):
    s = float(s)
    if s < 10:
        return f"{s:.2g} s"
    if s < 90:
        return f"{s:.0f} s"
    if s < 5400:
        return f"{s / 60:.0f} min"
    if s < 2 * 86400:
        return f"{s / 3600:.1f} h"
    return f"{s / 86400:.1f} d"


# ---- the manifest ------------------------------------------------------------------------

def load_manifest(path):
    """(entries, runs, papers, note): the manifest's [[entry]] tables, [runs], [papers] and a
    note for the page when it could not be read. Never raises."""
    if not path or not os.path.exists(path):
        return [], {}, {}, None
    try:
        import tomllib
        with open(path, "rb") as fh:
            m = tomllib.load(fh)
    except Exception as e:  # noqa: BLE001  (any damage: the cards just omit comparisons)
        return [], {}, {}, f"manifest {path} not read ({e.__class__.__name__}: {e})"
    entries = [e for e in m.get("entry", []) if isinstance(e, dict)] if isinstance(
        m.get("entry"), list) else []
    runs = m.get("runs", {}) if isinstance(m.get("runs"), dict) else {}
    papers = m.get("papers", {}) if isinstance(m.get("papers"), dict) else {}
    return entries, runs, papers, None


def _same_job(jobfile, job):
    """True if a file's job path (as the run wrote it) is the manifest's job path."""
    if not jobfile or not isinstance(job, str):
        return False
    a, b = os.path.normpath(jobfile), os.path.normpath(job)
    return a == b or a.endswith(os.sep + b)


def entry_runs(entry):
    """Run names an entry's quantities and evidence use."""
    out = set()
    for key in ("run", "runs"):
        v = entry.get(key)
        out.update(r for r in (v if isinstance(v, list) else [v]) if isinstance(r, str))
    q = entry.get("q", {})
    for qv in (q.values() if isinstance(q, dict) else []):
        if isinstance(qv, dict) and isinstance(qv.get("run"), str):
            out.add(qv["run"])
    verdict = entry.get("verdict", {})
    if isinstance(verdict, dict) and isinstance(verdict.get("evidence"), list):
        out.update(r for r in verdict["evidence"] if isinstance(r, str))
    return out


def entry_matches(entry, runs, d):
    """True if a result file is one the entry compares: the file is RESULTS/NAME.h5 of one of
    its runs (and, when both are known, was made from that run's job file and --set values),
    or the entry names the file's job (a not-yet-implemented entry's job = "jobs/...ini")."""
    for r in entry_runs(entry):
        if r != d["stem"]:
            continue
        spec = runs.get(r) if isinstance(runs.get(r), dict) else {}
        if spec.get("job") and d.get("jobfile") and not _same_job(d["jobfile"], spec["job"]):
            continue
        want = sorted(x.replace(" ", "") for x in spec.get("set", []) if isinstance(x, str))
        if spec and want != sorted(d.get("overrides", [])):
            continue
        return True
    verdict = entry.get("verdict") if isinstance(entry.get("verdict"), dict) else {}
    for job in (entry.get("job"), verdict.get("job")):
        if _same_job(d.get("jobfile"), job):
            return True
    return False


def paper_title(entry, papers):
    p = entry.get("paper", "")
    t = papers.get(p, {}).get("title") if isinstance(papers.get(p), dict) else None
    return str(t or p or "(no paper)")


def figure_of(entry):
    return str(entry.get("figure") or entry.get("where") or "")


def ours_of(manifest_path, folder):
    """A function entry -> (ours text, check state) that evaluates an entry's quantities on the
    result files in a folder with scripts/repro_manifest.py (issue 14's only manifest reader),
    or None when that module is missing or rejects the manifest: the cards then show the paper
    side only. The check state is 'holds', 'fails', 'error: ...' or ''."""
    try:
        import repro_manifest as rm
        m = rm.load(manifest_path)
    except Exception:  # noqa: BLE001  (missing module, invalid manifest: no 'ours' column)
        return None
    evaluators = {}

    def ours(entry, result_dir):
        ev = evaluators.setdefault(result_dir, rm.Evaluator(m, result_dir))
        try:
            out = rm.evaluate(ev, entry, REPO)
        except Exception as e:  # noqa: BLE001  (one entry's trouble stays in its row)
            return "", f"error: {e.__class__.__name__}: {e}"
        if out.error:
            return out.ours, f"error: {out.error}"
        return out.ours, {True: "holds", False: "fails", None: ""}[out.passed]

    return ours


# ---- one result file ---------------------------------------------------------------------

def _progress(path):
    out = {}
    try:
        with open(path + ".progress") as fh:
            for line in fh:
                if "=" in line:
                    k, v = line.split("=", 1)
                    out[k.strip()] = v.strip()
    except OSError:
        pass
    return out


def describe(path):
    """A dict with everything a card shows (error = a one-line reason if unreadable)."""
    import figures
    import hopstab_h5 as hh
    d = dict(path=path, stem=os.path.splitext(os.path.basename(path))[0])
    try:
        f = figures.open_result(path)
    except figures.BadFile as e:
        d["error"] = str(e).split(": ", 1)[-1]
        return d
    with f:
        d["job_name"] = hh.attr(f, "job_name")
        d["model"] = hh.attr(f, "model")
        d["analysis"] = hh.attr(f, "analysis")
        d["description"] = hh.attr(f, "description")
        d["mode"] = hh.grid_mode(f)
        d["shard"] = (int(f.attrs.get("shard_index", 0)), int(f.attrs.get("shard_count", 0) or 0))
        d["axes"] = []
        for name, g in f["grid"].items():
            if name == "index":
                continue
            d["axes"].append((hh.attr(g, "key", name), hh.attr(g, "spec", ""), g.shape[0]))
        st = hh.status(f)
        d["points"] = int(st.size)
        descr = {}
        s = f["results"]["status"]
        if "reason_codes" in s.attrs and "reason_descriptions" in s.attrs:
            descr = {int(c): hh._s(t) for c, t in zip(s.attrs["reason_codes"],
                                                     s.attrs["reason_descriptions"])}
        d["counts"] = [(c, n, k, descr.get(c, "")) for c, n, k in hh.status_counts(f)]
        prov = f.get("provenance")
        d["state"] = hh.attr(prov, "state", "") if prov is not None else ""
        d["updated"] = hh.attr(prov, "updated_utc", "") if prov is not None else ""
        d["wall"] = float(prov.attrs.get("wall_seconds", float("nan"))) if prov is not None else float("nan")
        d["pending"] = int((st == hh.PENDING).sum())
        d["jobfile"] = ""
        if prov is not None:
            src = hh.attr(prov, "job_sources", "")
            m = re.match(r"### (\S+)", src)
            d["jobfile"] = m.group(1) if m else ""
            d["overrides"] = sorted(x.replace(" ", "") for x in
                                    hh.attr(prov, "job_overrides", "").splitlines() if x.strip())
    d["running"] = hh.lock_held(path)
    d["progress"] = _progress(path)
    return d


def run_state(d):
    """(css class, text) of a file's run state."""
    pending = d.get("pending", 0)
    rate = None
    try:
        rate = float(d["progress"].get("rate_points_per_second", "nan"))
    except (KeyError, ValueError):
        pass
    eta = ""
    if pending and rate and rate > 0:
        eta = f", ETA {fmt_seconds(pending / rate)} at the last rate ({rate:.3g} points/s)"
    if d.get("running"):
        return "partial", f"running: {pending} of {d['points']} points pending{eta}"
    if d.get("state") == "error":
        return "failed", (f"failed (the run stopped on an error; {pending} points pending, "
                          f"resume with hopstab run)")
    if pending:
        return "partial", f"partial ({d.get('state') or 'stopped'}): {pending} of {d['points']} points pending{eta}; resume with hopstab run"
    wall = d.get("wall", float("nan"))
    return "complete", "complete" + (f" in {fmt_seconds(wall)}" if wall == wall else "")


# ---- the page ----------------------------------------------------------------------------

CSS = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em;
       color: #222; }
h1 { font-size: 1.4em; } h2 { font-size: 1.15em; margin-top: 1.6em; }
table { border-collapse: collapse; font-size: 0.9em; }
td, th { border-bottom: 1px solid #ddd; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
.card { border: 1px solid #ccc; border-radius: 6px; padding: 0.8em 1em; margin: 1.2em 0;
        background: #fcfcfc; }
.card h3 { margin: 0 0 0.3em 0; font-size: 1.1em; }
.meta { color: #555; font-size: 0.9em; margin: 0.2em 0; }
.state { display: inline-block; white-space: nowrap; padding: 0.05em 0.5em; border-radius: 4px; font-size: 0.85em; }
.complete { background: #d9f2d9; } .partial { background: #fff2cc; } .failed { background: #f8d0d0; }
.unreadable { background: #eee; }
.fig img { max-width: 100%; height: auto; border: 1px solid #eee; margin-top: 0.5em; }
.verdict-reproduced { color: #176117; } .verdict-not_reproduced { color: #a11; }
.verdict-explained { color: #8a5a00; } .verdict-not_implemented { color: #666; }
.note { color: #8a5a00; }
.check-holds { color: #176117; } .check-fails, .check-error { color: #a11; }
code { font-size: 0.9em; }
"""


LOAD_CHECK = """<script>
window.addEventListener("load", function () {
  var imgs = document.images, bad = 0;
  for (var i = 0; i < imgs.length; i++) {
    if (!imgs[i].complete || imgs[i].naturalWidth === 0) {
      bad++;
      imgs[i].setAttribute("data-broken", "1");
      imgs[i].insertAdjacentHTML("afterend", '<p class="note">figure missing: ' +
                                 imgs[i].getAttribute("src") + '</p>');
    }
  }
  document.body.setAttribute("data-images", String(imgs.length));
  document.body.setAttribute("data-images-broken", String(bad));
});
</script>"""


def card(d, out_dir, comps, folder, ours=None):
    anchor = "f-" + re.sub(r"[^A-Za-z0-9_-]", "_", os.path.relpath(d["path"], folder))
    href = os.path.relpath(d["path"], out_dir)
    h = [f'<div class="card" id="{esc(anchor)}">']
    if "error" in d:
        h.append(f'<h3>{esc(os.path.basename(d["path"]))} '
                 f'<span class="state unreadable">not drawn</span></h3>')
        h.append(f'<p class="meta">{esc(d["error"])} &mdash; <a href="{esc(href)}">{esc(href)}</a></p></div>')
        return anchor, "\n".join(h)
    cls, text = run_state(d)
    name = os.path.relpath(d["path"], folder)
    h.append(f'<h3>{esc(d["job_name"])} <span class="meta">({esc(name)})</span> '
             f'<span class="state {cls}">{esc(text)}</span></h3>')
    h.append(f'<p class="meta">model <b>{esc(d["model"])}</b>, analysis <b>{esc(d["analysis"])}</b>; '
             f'file <a href="{esc(href)}">{esc(href)}</a>'
             + (f'; job {esc(d["jobfile"])}' if d.get("jobfile") else "")
             + (f'; updated {esc(d["updated"])}' if d.get("updated") else "") + "</p>")
    if d.get("description"):
        h.append(f'<p class="meta">{esc(d["description"])}</p>')
    grid = "; ".join(f"{esc(k)} = {esc(s)} ({n})" for k, s, n in d["axes"]) or "one point"
    shard = f'; shard {d["shard"][0]} of {d["shard"][1]}' if d["shard"][1] else ""
    h.append(f'<p class="meta">grid ({esc(d["mode"])}, {d["points"]} points{shard}): {grid}</p>')
    rows = "".join(f'<tr><td title="{esc(t)}">{esc(n)}</td><td>{k}</td></tr>'
                   for c, n, k, t in d["counts"])
    h.append(f'<table><tr><th>outcome</th><th>points</th></tr>{rows}</table>')
    if comps:
        h.append("<p><b>Paper comparison</b> (reproduction manifest)</p><table>"
                 "<tr><th>paper</th><th>where</th><th>result</th><th>paper value</th>"
                 + ("<th>ours (this file)</th><th>check</th>" if ours else "")
                 + "<th>verdict</th></tr>")
        for e, ptitle in comps:
            v = e.get("verdict", {}) if isinstance(e.get("verdict"), dict) else {}
            status = str(v.get("status", ""))
            pv = e.get("paper_value", e.get("paper_text", ""))
            if "paper_value" in e and "paper_text" in e:
                pv = f"{e['paper_value']} ({e['paper_text']})"
            expl = v.get("explanation", "")
            extra = ""
            if ours:
                text, check = ours(e, os.path.dirname(d["path"]))
                extra = f'<td>{esc(text)}</td><td class="check-{esc(check.split(":")[0])}">{esc(check)}</td>'
            h.append(f'<tr><td>{esc(ptitle)}</td><td>{esc(figure_of(e))}</td><td>{esc(e.get("result", e.get("id", "")))}</td>'
                     f'<td>{esc(pv)}</td>{extra}<td class="verdict-{esc(status)}" title="{esc(expl)}">{esc(status)}</td></tr>')
        h.append("</table>")
    if d.get("figure"):
        h.append(f'<div class="fig"><a href="{esc(d["figure"])}"><img src="{esc(d["figure"])}" '
                 f'alt="figure of {esc(d["job_name"])}"></a><br><span class="meta">{esc(d.get("figure_note", ""))}</span></div>')
    elif d.get("figure_error"):
        h.append(f'<p class="note">no figure: {esc(d["figure_error"])}</p>')
    h.append("</div>")
    return anchor, "\n".join(h)


def find_results(folder):
    out = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(x for x in dirs if x != "report_files" and not x.startswith("."))
        out += [os.path.join(root, n) for n in sorted(files) if n.endswith(".h5")]
    return out


def draw_figure(d, fig_dir, out_dir, folder):
    import figures
    rel = os.path.relpath(d["path"], folder)
    png = os.path.join(fig_dir, re.sub(r"[^A-Za-z0-9_.-]", "_", os.path.splitext(rel)[0]) + ".png")
    try:
        why = figures.draw(d["path"], png)
        d["figure"] = os.path.relpath(png, out_dir)
        d["figure_note"] = f"figure: {why}"
    except Exception as e:  # noqa: BLE001  (a card says why; the page still renders)
        d["figure_error"] = f"{e.__class__.__name__}: {e}"


def write_report(folder, out, manifest, figures_on=True):
    import matplotlib
    matplotlib.use("Agg")
    out_dir = os.path.dirname(os.path.abspath(out))
    files = find_results(folder)
    descs = [describe(p) for p in files]
    entries, runs, papers, note = load_manifest(manifest)
    ours = ours_of(manifest, folder) if entries else None
    fig_dir = os.path.join(out_dir, "report_files")
    if figures_on:
        os.makedirs(fig_dir, exist_ok=True)
        for d in descs:
            if "error" not in d:
                draw_figure(d, fig_dir, out_dir, folder)
    # Comparisons per file; index rows (paper, figure, entry, file).
    index_rows, cards, used = [], [], set()
    for d in descs:
        comps = []
        for i, e in enumerate(entries):
            if "error" not in d and entry_matches(e, runs, d):
                comps.append((e, paper_title(e, papers)))
                used.add(i)
        comps.sort(key=lambda c: (c[1], natural_key(figure_of(c[0]))))
        anchor, html_card = card(d, out_dir, comps, folder, ours)
        d["anchor"] = anchor
        if comps:
            for e, pt in comps:
                index_rows.append((pt, figure_of(e), e, d))
        first = (comps[0][1], natural_key(figure_of(comps[0][0]))) if comps else ("\uffff", [])
        cards.append((first, natural_key(d.get("job_name", d["stem"])), html_card))
    cards.sort(key=lambda c: (c[0], c[1]))
    index_rows.sort(key=lambda r: (r[0], natural_key(r[1]), natural_key(r[3].get("job_name", ""))))

    page = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
            f'<meta name="generator" content="{GENERATOR}">', '<link rel="icon" href="data:,">',
            f"<title>hopstab report: {esc(os.path.abspath(folder))}</title>",
            f"<style>{CSS}</style></head><body>",
            f"<h1>hopstab results in <code>{esc(os.path.abspath(folder))}</code></h1>",
            f'<p class="meta">{len(descs)} result files; written '
            f'{datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC by scripts/report.py'
            + (f"; manifest {esc(os.path.relpath(manifest, REPO) if manifest.startswith(REPO) else manifest)}: {len(entries)} entries" if entries else "; no reproduction manifest entries")
            + "</p>"]
    if note:
        page.append(f'<p class="note">{esc(note)}</p>')
    page.append("<h2>Index by paper and figure</h2>")
    if index_rows:
        page.append("<table><tr><th>paper</th><th>figure</th><th>result</th><th>verdict</th><th>file</th><th>state</th></tr>")
        for pt, where, e, d in index_rows:
            v = e.get("verdict", {}) if isinstance(e.get("verdict"), dict) else {}
            cls, text = run_state(d) if "error" not in d else ("unreadable", "not readable")
            page.append(f'<tr><td>{esc(pt)}</td><td>{esc(where)}</td><td>{esc(e.get("result", e.get("id", "")))}</td>'
                        f'<td class="verdict-{esc(v.get("status", ""))}">{esc(v.get("status", ""))}</td>'
                        f'<td><a href="#{esc(d["anchor"])}">{esc(os.path.relpath(d["path"], folder))}</a></td>'
                        f'<td><span class="state {cls}">{esc(text.split(":")[0])}</span></td></tr>')
        page.append("</table>")
    else:
        page.append('<p class="meta">No file here is a run of a reproduction manifest entry.</p>')
    others = [d for d in descs if not any(r[3] is d for r in index_rows)]
    if others:
        page.append("<p><b>Files without paper entries</b></p><table><tr><th>job</th><th>model</th>"
                    "<th>analysis</th><th>points</th><th>state</th></tr>")
        for d in sorted(others, key=lambda d: natural_key(d.get("job_name", d["stem"]))):
            cls, text = run_state(d) if "error" not in d else ("unreadable", "not readable")
            page.append(f'<tr><td><a href="#{esc(d["anchor"])}">{esc(d.get("job_name", d["stem"]))}</a></td>'
                        f'<td>{esc(d.get("model", ""))}</td><td>{esc(d.get("analysis", ""))}</td>'
                        f'<td>{d.get("points", "")}</td><td><span class="state {cls}">{esc(text.split(":")[0])}</span></td></tr>')
        page.append("</table>")
    page.append("<h2>Result files</h2>")
    page += [c for _, _, c in cards]
    # Marks the images that did not load (a visible note, and attributes the browser test reads
    # from the DOM).
    page.append(LOAD_CHECK)
    page.append("</body></html>")
    tmp = out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write("\n".join(page) + "\n")
    os.replace(tmp, out)
    return len(descs), sum(1 for d in descs if d.get("figure")), len(used)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="report.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="folder of result files (searched recursively for *.h5)")
    ap.add_argument("-o", "--output", help="HTML file to write (default DIR/report.html)")
    ap.add_argument("--manifest", default=os.path.join(REPO, "jobs", "reproduction.toml"),
                    help="reproduction manifest (default: the repository's jobs/reproduction.toml)")
    ap.add_argument("--no-figures", action="store_true", help="cards without figures (faster)")
    a = ap.parse_args(argv)
    if not os.path.isdir(a.dir):
        print(f"report.py: {a.dir}: no such folder", file=sys.stderr)
        return EXIT_USAGE
    if not find_results(a.dir):
        print(f"report.py: {a.dir}: no result files (*.h5) in the folder", file=sys.stderr)
        return EXIT_USAGE
    out = a.output or os.path.join(a.dir, "report.html")
    if os.path.exists(out):
        with open(out, encoding="utf-8", errors="replace") as fh:
            head = fh.read(2000)
        if GENERATOR not in head:
            print(f"report.py: {out} exists and was not written by report.py; not overwritten "
                  f"(remove it or pass -o)", file=sys.stderr)
            return EXIT_CONFLICT
    n, drawn, used = write_report(a.dir, out, a.manifest, not a.no_figures)
    print(f"report.py: wrote {out} ({n} result files, {drawn} figures, {used} manifest entries)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
