"""A sweep's results: ``results.parquet``, ``summary.json`` and pictures chosen by the axes.

The error drawn is the declared metric ``max_e`` (:mod:`nh_mj.core.metric_set`: max_i
|e_i| after the expect time), its label made from the declaration.

- Two or more numeric grid axes: a map over the last two (e.g. the region of attraction
  over the initial x and y), colour log10 of the error, converged runs marked,
  one panel per value of the other grid axes; over the initial x0, y0 the reference path
  is drawn on it.
- One numeric grid axis: the median error along it with the spread (min to max)
  of the runs at each value.
- Random draws: histograms of the error, and the success rate with its 95 %
  Wilson confidence interval.

Axes carry physical names and units (:func:`nh_mj.io.axis_labels.axis_label`), and every
marker has a legend entry.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from nh_mj.core.metric_set import BY_NAME
from nh_mj.io.axis_labels import axis_label
from nh_mj.io.sweep_spec import Sweep

RESULTS, SUMMARY = "results.parquet", "summary.json"
_FLOOR = 1e-6  # errors below this are drawn at it (log colour scale)
_ERROR = BY_NAME["max_e"]
_ERROR_LABEL = f"{_ERROR.name}: {_ERROR.label} ({_ERROR.unit}), {_ERROR.window.text}"


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % for the default z)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


NOT_JUDGED = "not judged: no expect.max_error bound"
"""What the summary says of runs whose scenario has no ``expect.max_error`` bound: their
``converged`` is NA, and they count in neither the converged runs nor the success rate."""


def convergence(converged: pd.Series) -> dict[str, Any]:
    """Counts and success rate over the runs whose convergence was judged (converged not
    NA): ``judged``, ``converged``, ``success_rate`` and its 95 % Wilson interval; the last
    three None when no run was judged, and ``convergence`` says why."""
    judged = int(converged.notna().sum())
    ok = int(converged.sum())
    doc: dict[str, Any] = {"judged": judged, "converged": ok if judged else None,
                           "success_rate": ok / judged if judged else None,
                           "success_rate_ci95": (list(wilson_interval(ok, judged))
                                                 if judged else None)}
    if judged < len(converged):
        doc["convergence"] = f"{len(converged) - judged} of {len(converged)} runs {NOT_JUDGED}"
    return doc


def summarise(sweep: Sweep, table: pd.DataFrame, timing: dict[str, float]) -> dict[str, Any]:
    by_kind = {kind: {"runs": len(g), **convergence(g["converged"])}
               for kind, g in table.groupby("controller", sort=True)}
    return {"description": sweep.spec.description, "runs": len(table),
            **convergence(table["converged"]),
            "diverged": int((table["status"] == "diverged").sum()),
            "by_controller": by_kind, "axes": sweep.keys, "timing": timing}


def write_results(sweep: Sweep, table: pd.DataFrame, out_dir: Path,
                  timing: dict[str, float]) -> list[Path]:
    """results.parquet, summary.json (strict JSON) and the pictures; their paths."""
    table.to_parquet(out_dir / RESULTS, index=False)
    doc = summarise(sweep, table, timing)
    (out_dir / SUMMARY).write_text(json.dumps(doc, indent=2, allow_nan=False) + "\n")
    return [out_dir / RESULTS, out_dir / SUMMARY, *pictures(sweep, table, out_dir)]


def _numeric(values: list[Any]) -> bool:
    return all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)


def pictures(sweep: Sweep, table: pd.DataFrame, out_dir: Path) -> list[Path]:
    axes = sweep.spec.axes
    grid = [a.key for a in axes if (a.linspace is not None or a.values is not None)
            and _numeric(a.points(np.random.default_rng(0)))
            and table[a.key].nunique(dropna=False) > 1]  # columnwise: no object per run
    random = [a.key for a in axes if a.draws is not None]
    paths: list[Path] = []
    if len(grid) >= 2:
        paths.append(_map(table, grid[-2], grid[-1], grid[:-2], sweep.spec.description,
                          out_dir / "map.png", _reference_path(sweep, grid[-2], grid[-1])))
    elif len(grid) == 1:
        paths.append(_curve(table, grid[0], sweep.spec.description, out_dir / "curve.png"))
    if random or not grid:
        paths.append(_histograms(table, random, sweep.spec.description,
                                 out_dir / "histograms.png"))
    return paths


_POSITION = ("initial_state.pose[0]", "initial_state.pose[1]")
_PATH_SAMPLES = 400


def _reference_path(sweep: Sweep, kx: str, ky: str) -> np.ndarray | None:
    """The base scenario's reference path (x, y in m) over one period (a line: the run), where the
    map is over the initial position; None otherwise (or where the reference varies)."""
    if (kx, ky) != _POSITION or any(a.key.startswith("reference.") for a in sweep.spec.axes):
        return None
    from nh_mj.core.reference import Line
    from nh_mj.io.reference_specs import curve_of

    scenario = sweep.scenario(0)
    curve = curve_of(scenario.reference)
    span = scenario.duration if isinstance(curve, Line) else curve.period  # one lap
    return np.array([curve.sample(t).qd[:2]
                     for t in np.linspace(0.0, span, _PATH_SAMPLES)])


def _error(table: pd.DataFrame) -> np.ndarray:
    e = table[_ERROR.name].to_numpy(dtype=float, na_value=np.nan)
    e = np.where(table["status"].to_numpy() == "completed", e, np.nan)
    return np.log10(np.maximum(e, _FLOOR))


def _map(table: pd.DataFrame, kx: str, ky: str, others: list[str], title: str,
         path: Path, reference: np.ndarray | None = None) -> Path:
    by = [*others, "controller"]
    groups = list(table.groupby(by, sort=True))
    cols = min(3, math.ceil(math.sqrt(len(groups))))
    rows = math.ceil(len(groups) / cols)
    fig, axs = plt.subplots(rows, cols, figsize=(4.8 * cols + 1.2, 4.9 * rows),
                            squeeze=False, layout="constrained")
    for ax, (key, g) in zip(axs.flat, groups, strict=False):
        err = _error(g)
        sc = ax.scatter(g[kx], g[ky], c=err, cmap="viridis", vmin=math.log10(_FLOOR),
                        vmax=1.0, s=30, marker="s", linewidths=0,
                        label="a start (colour: log10 of its error; completed runs)")
        if reference is not None:
            ax.plot(reference[:, 0], reference[:, 1], c="tab:orange", lw=1.2,
                    label="the reference path (x, y)")
            ax.plot(*reference[0], marker="o", c="tab:orange", ls="none", ms=6,
                    label="the reference at t = 0")
        div = g["status"].to_numpy() == "diverged"
        ax.scatter(g[kx][div], g[ky][div], marker="x", c="red", s=24, label="diverged")
        conv = g["converged"].fillna(False).to_numpy(dtype=bool)  # NA: not judged
        ax.scatter(g[kx][conv], g[ky][conv], marker="o", facecolors="none",
                   edgecolors="white", s=12, linewidths=0.8, label="converged")
        values = key if isinstance(key, tuple) else (key,)
        label = ", ".join(f"{axis_label(k)} = {v:.3g}" if isinstance(v, float) else f"{v}"
                          for k, v in zip(by, values, strict=True))
        judged = int(g["converged"].notna().sum())
        ax.set(xlabel=axis_label(kx), ylabel=axis_label(ky), aspect="equal",
               title=f"{label}: converged {conv.sum()} / {judged}" if judged
               else f"{label}: convergence {NOT_JUDGED}")
        ax.title.set_fontsize(9)
    for ax in list(axs.flat)[len(groups):]:
        ax.axis("off")
    handles, labels = axs.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=8,
               facecolor="0.55")
    fig.colorbar(sc, ax=axs, shrink=0.8,
                 label=f"log10 {_ERROR.name} ({_ERROR.unit}), {_ERROR.window.text}")
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _curve(table: pd.DataFrame, key: str, title: str, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(9, 4.2), layout="constrained")
    for kind, g in table.groupby("controller", sort=True):
        err = 10.0 ** _error(g)  # NaN for a diverged run: a gap in its line
        frame = pd.DataFrame({"x": g[key].to_numpy(), "e": err})
        stats = frame.groupby("x")["e"].agg(["median", "min", "max", "size"])
        spread = bool((stats["size"] > 1).any())
        line, = ax.semilogy(stats.index, stats["median"], marker="o", ms=4,
                            label=f"{kind} (median)" if spread else kind)
        if spread:
            ax.fill_between(stats.index, stats["min"], stats["max"], alpha=0.2,
                            color=line.get_color())
    ax.set(xlabel=axis_label(key), ylabel=f"{_ERROR_LABEL} (diverged: gap)", title=title)
    ax.grid(True, alpha=0.3)
    fig.legend(loc="outside right upper", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _histograms(table: pd.DataFrame, keys: list[str], title: str, path: Path) -> Path:
    n = 1 + len(keys)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig, axs = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.6 * rows), squeeze=False)
    ax = axs.flat[0]
    for kind, g in table.groupby("controller", sort=True):
        c = convergence(g["converged"])
        ax.hist(_error(g), bins=30, alpha=0.6,
                label=(f"{kind}: {c['converged']}/{c['judged']} converged, 95 % CI "
                       "[{:.3f}, {:.3f}]".format(*c["success_rate_ci95"]) if c["judged"]
                       else f"{kind}: convergence {NOT_JUDGED}"))
    ax.set(xlabel=f"log10 {_ERROR_LABEL}", ylabel="runs")
    ax.legend(fontsize=7)
    for ax in list(axs.flat)[n:]:
        ax.axis("off")
    for ax, key in zip(list(axs.flat)[1:n], keys, strict=True):
        for kind, g in table.groupby("controller", sort=True):
            ax.scatter(g[key], 10.0 ** _error(g), s=6, alpha=0.6, label=kind)
        ax.set(xlabel=axis_label(key), ylabel=f"{_ERROR.name} ({_ERROR.unit})", yscale="log")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


__all__ = ["summarise", "wilson_interval", "write_results"]
