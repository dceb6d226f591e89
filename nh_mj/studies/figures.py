"""A study's figures, drawn from study.json alone (like its page).

A figure (``figures:`` in the study file) plots one metric (or probe quantity) of one run
block against one of its swept keys: one line per law (per law and value of the block's
other swept keys, if they do not vary with it), its colour the law's and its line style
and marker the other keys' values (so that no two lines look alike). A run that did not
complete is drawn as a marker at the top edge, in its line's colour and as a gap in it,
with its status in the legend; a claim's threshold, if the figure names the claim, as a
dashed line. Axes carry physical names and units: the block's ``labels``, else
:func:`nh_mj.io.axis_labels.axis_label`, and the metric's label and unit.

The files are ``figures/<id>.png`` beside study.md. They are made by ``nh-mj study`` and
``--render``; ``--check`` checks that each one the page links exists (their pixels depend
on the fonts and the matplotlib of the machine, the page's text does not).
"""

from __future__ import annotations

import json
import math
import textwrap
from collections.abc import Mapping
from pathlib import Path
from typing import Any

FIGURE_DIR = "figures"

_STATUS_MARKERS = {"diverged": "x", "refused": "s"}
"""The marker of a run that did not complete, by its status (others: X)."""
_LINE_STYLES = ("-", "--", ":", "-.")
_MARKERS = ("o", "s", "^", "D", "v")
"""A line's style and marker, by the value of the block's other swept keys."""


def _value(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def figure_file(figure: Mapping[str, Any]) -> str:
    """The figure's path, relative to the page."""
    return f"{FIGURE_DIR}/{figure['id']}.png"


def x_key(figure: Mapping[str, Any], block: Mapping[str, Any]) -> str:
    """The swept key a figure plots against: its ``x``, else the block's only key."""
    return figure.get("x") or block["keys"][0]


def _y_label(name: str, doc: Mapping[str, Any], block: Mapping[str, Any]) -> str:
    for m in doc["study"]["metrics"]:
        if m["name"] == name:
            return f"{m['label']} ({m['unit']}), {m['window']}"
    for q in block.get("quantities", []):
        if q["name"] == name:
            return f"{name} ({q['unit']})"
    return name


def _x_label(key: str, block: Mapping[str, Any]) -> str:
    from nh_mj.io.axis_labels import axis_label

    return (block.get("labels") or {}).get(key) or axis_label(key)


def _splitting_keys(block: Mapping[str, Any], key: str) -> list[str]:
    """The block's other swept keys that split a law's rows into several lines: none where
    they vary with ``key`` (a zipped grid: one value of them per value of key)."""
    others = [k for k in block["keys"] if k != key]
    seen: dict[tuple[str, Any], set] = {}
    for row in block["rows"]:
        combo = tuple(json.dumps(row["point"][k]) for k in others)
        seen.setdefault((row["law"], json.dumps(row["point"][key])), set()).add(combo)
    return others if any(len(c) > 1 for c in seen.values()) else []


def figure_of(figure: Mapping[str, Any], doc: Mapping[str, Any]) -> Any:
    """The matplotlib Figure of one ``figures:`` entry of a study.json document, outside
    pyplot (no backend, no global state: the caller saves it, and nothing is to close)."""
    from matplotlib.figure import Figure

    block = next(b for b in doc["runs"] if b["id"] == figure["run"])
    key, metric = x_key(figure, block), figure["metric"]
    others = _splitting_keys(block, key)
    series: dict[str, list[tuple[Any, Any]]] = {}
    stopped: dict[str, list[tuple[Any, str]]] = {}  # status -> (x, its line's name)
    laws: dict[str, int] = {}  # law -> its colour's index, in row order
    combos: dict[str, int] = {}  # the other keys' values -> their style's index
    style: dict[str, tuple[int, int]] = {}  # line name -> (colour, style) indices
    for row in block["rows"]:
        combo = ", ".join(f"{_x_label(k, block)} = {_value(row['point'][k])}" for k in others)
        name = ", ".join(filter(None, [row["law"], combo]))
        style.setdefault(name, (laws.setdefault(row["law"], len(laws)),
                                combos.setdefault(combo, len(combos))))
        x = row["point"][key]
        points = series.setdefault(name, [])  # every line in the legend, in row order
        if row["status"] == "completed" and row["metrics"][metric] is not None:
            points.append((x, row["metrics"][metric]))
        elif row["status"] != "completed":
            stopped.setdefault(row["status"], []).append((x, name))
            points.append((x, math.nan))  # a gap in its line
    colour = {name: f"C{style[name][0] % 10}" for name in series}
    fig = Figure(figsize=(9.0, 4.6), layout="constrained")
    ax = fig.add_subplot()
    for name, points in series.items():
        points.sort(key=lambda p: p[0])
        k = style[name][1]
        ax.plot([p[0] for p in points], [p[1] for p in points], c=colour[name], label=name,
                ls=_LINE_STYLES[k % len(_LINE_STYLES)], marker=_MARKERS[k % len(_MARKERS)],
                ms=4)
    if figure.get("log", True) and all(v > 0 for pts in series.values() for _, v in pts
                                       if not math.isnan(v)):
        ax.set_yscale("log")
    if figure.get("log_x"):
        ax.set_xscale("log")
    edge = ax.get_xaxis_transform()  # x in data, y in axes fraction
    for status, marks in stopped.items():
        ax.scatter([x for x, _ in marks], [0.97] * len(marks),
                   marker=_STATUS_MARKERS.get(status, "X"), c=[colour[n] for _, n in marks],
                   s=40, transform=edge, zorder=3,
                   label=f"{status}: at the top edge, in its line's colour ({len(marks)} runs)")
    if figure.get("claim"):
        claim = next(c for c in doc["claims"] if c["id"] == figure["claim"])
        crit = claim["criterion"]
        ax.axhline(crit["threshold"], ls="--", c="0.3", lw=1,
                   label=f"claim {claim['id']}: {crit['metric']} {crit['op']} "
                   f"{crit['threshold']:.3g} ({claim['verdict']})")
    ax.set(xlabel=_x_label(key, block), ylabel=_y_label(metric, doc, block))
    ax.set_title(textwrap.fill(f"{block['id']}: {block['description']}", 90), fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.legend(loc="outside lower center", ncol=2, fontsize=7)
    return fig


def draw_figures(doc: Mapping[str, Any], folder: Path) -> list[Path]:
    """Draw every figure of a study.json document into ``folder/figures/``; their paths."""
    figures = doc["study"].get("figures") or []
    paths = []
    for figure in figures:
        path = folder / figure_file(figure)
        path.parent.mkdir(parents=True, exist_ok=True)
        figure_of(figure, doc).savefig(path, dpi=100, metadata={"Software": None})
        paths.append(path)
    return paths
