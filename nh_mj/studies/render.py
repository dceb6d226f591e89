"""study.md from study.json alone: :func:`render` is a pure function of the document (no
file, clock, registry or metric declaration is read), so a committed page can be checked
against its committed JSON (:func:`check`).

Every number on the page is a value of the JSON, formatted (3 significant digits for
metrics and swept values); the hand-written prose's numbers come through placeholders
(:mod:`nh_mj.studies.template`).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from nh_mj.studies import template
from nh_mj.studies.figures import draw_figures, figure_file

STUDY_JSON, STUDY_MD = "study.json", "study.md"


def _num(value: Any) -> str:
    if value is None:
        return template.MISSING
    if isinstance(value, bool):
        return json.dumps(value)
    if not isinstance(value, int | float):
        return str(value)
    return f"{value:.3g}"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(_cell(h) for h in header) + " |",
            "|" + "---|" * len(header),
            *("| " + " | ".join(_cell(c) for c in row) + " |" for row in rows)]


def context(doc: Mapping[str, Any]) -> dict[str, Any]:
    """What prose placeholders read: ``claims`` and ``runs`` by id, ``study`` and
    ``provenance`` as study.json holds them (the loaded file's placeholders are checked
    against :data:`nh_mj.studies.claims.CLAIM_FIELDS` and the fields of
    :mod:`nh_mj.studies.engine`)."""
    return {"claims": {c["id"]: c for c in doc["claims"]},
            "runs": {r["id"]: r for r in doc["runs"]},
            "study": doc["study"], "provenance": doc["provenance"]}


def _source(source: Any) -> str:
    return f"paper: {source['paper']}" if isinstance(source, Mapping) else str(source)


def _point(point: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} = {_num(v)}" for k, v in point.items())


def _criterion(c: Mapping[str, Any], rule: str) -> str:
    laws = ", ".join(c["laws"]) if c.get("laws") else "every law"
    where = f"; where {_point(c['where'])}" if c.get("where") else ""
    metric = (f"{c['metric']} / {c['against']}'s {c['metric']}" if c.get("against")
              else c["metric"])
    return (f"`{metric} {c['op']} {_num(c['threshold'])}` on {', '.join(c['runs'])} "
            f"({laws}{where}); verdict: {rule}")


def _measured(claim: Mapping[str, Any], units: Mapping[str, str]) -> str:
    if not claim["count"]:
        return "no rows selected"
    unit = ("" if claim["criterion"].get("against")
            else units.get(claim["criterion"]["metric"], ""))
    text = (f"{claim['passed']} / {claim['count']} rows pass; worst "
            f"{_num(claim['value'])} "
            f"{f'({unit})' if ' ' in unit else '' if unit == '–' else unit}").rstrip()
    if claim["unmeasured"]:
        text += f"; {claim['unmeasured']} not measured"
    return text


TABLE_ROWS = 100
"""A block of several swept keys is shown one row per run up to this many runs."""
FAILING_SHOWN = 24
"""The rows that did not pass listed under a claim; study.json holds every one."""


def _failing(claim: Mapping[str, Any]) -> str:
    parts = []
    for f in claim["failing"][:FAILING_SHOWN]:
        where = f" at {_point(f['point'])}" if f["point"] else ""
        state = "" if f["status"] == "completed" else f", {f['status']}"
        parts.append(f"{f['run']} {f['law']}{where} ({_num(f['value'])}{state})")
    more = len(claim["failing"]) - FAILING_SHOWN
    return "; ".join(parts) + (f"; and {more} more (study.json lists every one)"
                               if more > 0 else "")


def _provenance(p: Mapping[str, Any], doc_file: str) -> str:
    rev = p["git_revision"] or "unknown"
    dirty = " with local changes" if p["git_dirty"] else ""
    cpu = p["cpu_model"] or p["processor"] or "CPU model unknown"
    # recorded since numpy's kernels were found to decide saturated starts (older pages
    # lack it)
    kernels = (f", numpy's SIMD kernels {p['numpy_kernels']}" if p.get("numpy_kernels")
               else "")
    return (f"Made by `nh-mj study {doc_file}` at git revision `{rev[:12]}`{dirty}, "
            f"nh_mj {p['nh_mj']}, MuJoCo {p['mujoco']}, numpy {p['numpy']}, Python "
            f"{p['python']}, on {p['system']} {p['machine']} ({cpu}, {p['cpus']} "
            f"CPUs{kernels}); started {p['started']}, {_num(p['wall_time_s'])} s in all.")


def _probe_block(block: Mapping[str, Any], ctx: Mapping[str, Any]) -> list[str]:
    lines = [f"### `{block['id']}`: {block['description']}", ""]
    changes = ", ".join(f"`{k}` = {json.dumps(v) if isinstance(v, list | dict) else _num(v)}"
                        for k, v in block["set"].items())
    name = block["kind"].removeprefix("probe ")
    lines.append(f"Probe `{name}` (nh_mj/studies/probes.py) on `{block['source']}`, once "
                 f"per law: {', '.join(block['laws'])}"
                 + (f"; set {changes}" if changes else "")
                 + f"; {_num(block['wall_time_s'])} s.")
    if block["prose"]:
        lines += ["", template.fill(block["prose"], ctx)]
    rows = block["rows"]
    cells = []
    for q in block["quantities"]:
        cells.append([f"`{q['name']}`", q["unit"],
                      *(_num(r["metrics"][q["name"]]) if r["status"] == "completed"
                        else f"{r['status']} ({_num(r['metrics'][q['name']])})"
                        for r in rows), q["meaning"]])
    lines += ["", *_table(["quantity", "unit", *(r["law"] for r in rows), "meaning"],
                          cells)]
    notes = [f"- {r['law']}: {r['status']}: {r['message']}" for r in rows if r["message"]]
    return lines + (["", *notes] if notes else []) + [""]


def _tally(block: Mapping[str, Any]) -> list[str]:
    """Per law, how its runs ended (and how many the supply or the law's own bound
    clipped, where clipped_s is read), for a block of several runs per law."""
    by: dict[str, list[Mapping[str, Any]]] = {}
    for r in block["rows"]:
        by.setdefault(r["law"], []).append(r)
    if all(len(rows) < 2 for rows in by.values()):
        return []
    parts = []
    for law, rows in by.items():
        counts: dict[str, int] = {}
        for r in rows:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        text = ", ".join(f"{n} {status}" for status, n in counts.items())
        if all("clipped_s" in r["metrics"] for r in rows):
            clipped = sum(1 for r in rows if (r["metrics"]["clipped_s"] or 0.0) > 0.0)
            text += f"; {clipped} clipped (clipped_s > 0)"
        parts.append(f"{law} {len(rows)} runs: {text}")
    return ["", "How the runs ended: " + "; ".join(parts) + "."]


def _block(block: Mapping[str, Any], metrics: list[Mapping[str, Any]],
           ctx: Mapping[str, Any], figures: list[Mapping[str, Any]]) -> list[str]:
    if "quantities" in block:
        return _probe_block(block, ctx) + _figures(block, figures)
    labels = block.get("labels") or {}
    lines = [f"### `{block['id']}`: {block['description']}", ""]
    source = "an inline sweep" if block["source"] == "inline" else f"`{block['source']}`"
    what = f"`nh-mj {block['kind']}` of {source}"
    changes = ", ".join(f"`{k}` = {json.dumps(v) if isinstance(v, list | dict) else _num(v)}"
                        for k, v in block["set"].items())
    after = block["expect_time_s"]
    lines.append(f"{what}: {block['count']} runs, laws {', '.join(block['laws'])}"
                 + (f"; set {changes}" if changes else "")
                 + (f"; errors over t ≥ {_num(after)} s" if after is not None else "")
                 + f"; {_num(block['wall_time_s'])} s.")
    lines += _tally(block)
    if block["prose"]:
        lines += ["", template.fill(block["prose"], ctx)]
    rows, keys = block["rows"], block["keys"]
    if len(keys) == 1:
        key = keys[0]
        values = list(dict.fromkeys(r["point"][key] for r in rows))
        for m in metrics:
            by = f"{labels[key]} (`{key}`)" if key in labels else f"`{key}`"
            lines += ["", f"{m['name']} ({m['unit']}, {m['label']}, {m['window']}) by "
                      f"{by}:", ""]
            grid: dict[str, dict[Any, str]] = {}
            for r in rows:
                v = r["metrics"][m["name"]]
                grid.setdefault(r["law"], {})[r["point"][key]] = (
                    _num(v) if r["status"] == "completed" else f"{r['status']} ({_num(v)})")
            lines += _table(["law", *(_num(v) for v in values)],
                            [[law, *(g.get(v, "") for v in values)] for law, g in grid.items()])
    elif len(rows) > TABLE_ROWS:
        lines += ["", f"{len(rows)} runs over {', '.join(f'`{k}`' for k in keys)}: too "
                  "many for a table here; study.json holds every row (and a sweep's "
                  "results.parquet every column)."]
    else:
        names = [m["name"] for m in metrics]
        cells = [[r["law"], *(_num(r["point"][k]) for k in keys), r["status"],
                  *(_num(r["metrics"][n]) for n in names)] for r in rows]
        lines += ["", *_table(["law", *(labels.get(k, k) for k in keys), "status", *names],
                              cells)]
    notes = [f"- {r['law']}{' at ' + _point(r['point']) if r['point'] else ''}: "
             f"{r['status']}: {r['message']}" for r in rows if r["message"]]
    return lines + (["", *notes] if notes else []) + [""] + _figures(block, figures)


def _figures(block: Mapping[str, Any], figures: list[Mapping[str, Any]]) -> list[str]:
    lines = []
    for f in figures:
        if f["run"] == block["id"]:
            lines += [f"![{f['caption']}]({figure_file(f)})", "",
                      f"*Figure `{f['id']}`*: {f['caption']}", ""]
    return lines


def render(doc: Mapping[str, Any]) -> str:
    """The page (Markdown) of a study.json document."""
    study, ctx = doc["study"], context(doc)
    metrics = study["metrics"]
    units = {m["name"]: m["unit"] for m in metrics}
    for block in doc["runs"]:
        units.update({q["name"]: q["unit"] for q in block.get("quantities", [])})
    lines = [f"# {study['description']}", "",
             f"<!-- Generated by `nh-mj study {study['file']}` from study.json: do not edit "
             "by hand. `--render DIR` re-renders it, `--check DIR` checks it. -->", ""]
    if study["short"]:
        lines += ["**Short form** (`--short`): a reduced run for CI; its verdicts are not "
                  "the study's.", ""]
    if study["prose"]:
        lines += [template.fill(study["prose"], ctx), ""]
    lines += [_provenance(doc["provenance"], study["file"]), "", "## Claims", ""]
    lines += _table(["claim", "source", "criterion", "measured", "verdict"],
                    [[f"**{c['id']}**: {c['text']}", _source(c["source"]),
                      _criterion(c["criterion"], c["rule"]), _measured(c, units),
                      f"**{c['verdict']}**"] for c in doc["claims"]])
    for c in doc["claims"]:
        if not (c["prose"] or c["failing"]):
            continue
        lines += ["", f"### {c['id']}: {c['verdict']}", ""]
        if c["prose"]:
            lines += [template.fill(c["prose"], ctx), ""]
        if c["failing"]:
            lines.append(f"Rows that did not pass ({len(c['failing'])}): {_failing(c)}.")
    lines += ["", "## Runs", ""]
    for block in doc["runs"]:
        lines += _block(block, metrics, ctx, study.get("figures") or [])
    lines += ["## Metrics", "", *_table(
        ["name", "unit", "window", "meaning"],
        [[f"`{m['name']}`", m["unit"], m["window"], m["meaning"]] for m in metrics])]
    return "\n".join(lines) + "\n"


def render_dir(folder: Path) -> Path:
    """Re-render ``folder/study.md`` and its figures from ``folder/study.json``; the
    page's path."""
    doc = json.loads((folder / STUDY_JSON).read_text())
    (folder / STUDY_MD).write_text(render(doc))
    draw_figures(doc, folder)
    return folder / STUDY_MD


def check(folder: Path, digest_of: Callable[[bool], str] | None = None) -> list[str]:
    """What is wrong with a committed page: empty if ``folder/study.md`` is exactly what
    ``folder/study.json`` renders to and, given ``digest_of`` (the study file's digest of
    its short form, True, or its full form, False), the JSON was made from that study."""
    try:
        doc = json.loads((folder / STUDY_JSON).read_text())
        page = (folder / STUDY_MD).read_text()
    except (OSError, ValueError) as exc:
        return [f"{folder}: {exc}"]
    problems = []
    if render(doc) != page:
        problems.append(f"{folder / STUDY_MD} differs from what {STUDY_JSON} renders to "
                        "(edited by hand? `--render` rewrites it)")
    missing = [figure_file(f) for f in doc["study"].get("figures") or []
               if not (folder / figure_file(f)).is_file()]
    if missing:
        problems.append(f"{folder}: the page links {', '.join(missing)}, which "
                        "is missing (`--render` draws it)")
    if digest_of is not None and doc["study"]["digest"] != digest_of(doc["study"]["short"]):
        problems.append(f"{folder / STUDY_JSON} was made from another version of the study "
                        "or of the files it reads; rerun it")
    return problems
