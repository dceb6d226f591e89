"""One scenario, several laws: ``nh-mj compare`` → one table, compare.json, compare.md and
overlay plots.

Each law runs the same scenario (its own options from ``controller.<kind>``) into
``OUT/<kind>/`` as ``nh-mj run`` would, without video. A law that diverges is reported as
such in its row; one that cannot be built for the scenario (Assumption 1, an infeasible
LMI, …) is reported as refused with the reason; the others still complete.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nh_mj.core.metric_set import (
    Records,
    Value,
    cell,
    empty_values,
    expect_time,
    offline_values,
    table_metrics,
    window_note,
)
from nh_mj.io.plots import write_compare_plots
from nh_mj.io.scenario import Scenario, ScenarioError
from nh_mj.run.evaluate import strict_json
from nh_mj.run.run import run_scenario

COMPARE_JSON, COMPARE_MD = "compare.json", "compare.md"
__all__ = ["COMPARE_JSON", "COMPARE_MD", "CompareRow", "compare", "expect_time",
           "markdown_table", "row_of", "table_rows"]


@dataclass(frozen=True)
class CompareRow:
    """One law's numbers: every declared metric (:data:`nh_mj.core.metric_set.METRICS`)
    by name in ``values``, its errors over t ≥ ``after`` (s, the expect time); all None
    for a refused law. ``row["max_e"]`` reads one."""

    kind: str
    status: str  # completed, diverged, refused
    message: str
    after: float
    values: dict[str, Value] = field(default_factory=empty_values)

    def __getitem__(self, name: str) -> Value:
        return self.values[name]

    def as_dict(self) -> dict[str, Any]:
        """The row of compare.json: kind, status, message, then the metrics."""
        return {"kind": self.kind, "status": self.status, "message": self.message,
                **self.values}


def row_of(kind: str, status: str, message: str, steps: list, after: float) -> CompareRow:
    """The row of a run's records (completed or diverged)."""
    return CompareRow(kind, status, message, after,
                      offline_values(Records.of(steps, status, after)))


def compare(scenario: Scenario, source: str, kinds: list[str], out_dir: Path, *,
            file: str = "scenario", log: bool = True) -> list[CompareRow]:
    """Run ``scenario`` with each law of ``kinds``; write compare.json, compare.md and the
    overlay plots into ``out_dir`` and each run into ``out_dir/<kind>/``."""
    scenario = scenario.model_copy(
        update={"render": scenario.render.model_copy(update={"enabled": False})})
    out_dir.mkdir(parents=True, exist_ok=True)
    after = expect_time(scenario)
    rows, runs = [], {}
    for kind in kinds:
        try:
            result = run_scenario(scenario, source, out_dir / kind, progress=False, log=log,
                                  file=file, kind=kind)
        except ScenarioError as exc:
            rows.append(CompareRow(kind, "refused", str(exc), after))
            continue
        rows.append(CompareRow(kind, result.status, result.message, after, result.metrics))
        runs[kind] = result.steps
    if runs:
        write_compare_plots(runs, out_dir, scenario.description, after=after)
    doc = {"scenario": scenario.description, "expect_time_s": after,
           "rows": [r.as_dict() for r in rows]}
    (out_dir / COMPARE_JSON).write_text(
        json.dumps(strict_json(doc), indent=2, allow_nan=False) + "\n")
    (out_dir / COMPARE_MD).write_text(markdown_table(rows, scenario.description) + "\n")
    return rows


def table_rows(rows: list[CompareRow]) -> list[list[str]]:
    """The header and one list of cells per law: the law, its status and the metrics
    declared for the table."""
    metrics = table_metrics()
    return [["law", "status", *(m.heading for m in metrics)],
            *([r.kind, r.status, *(cell(m, r[m.name], r.status) for m in metrics)]
              for r in rows)]


def markdown_table(rows: list[CompareRow], title: str) -> str:
    cells = table_rows(rows)
    after = rows[0].after if rows else 0.0
    note = window_note(after)
    lines = [f"# {title}", "", f"{note[0].upper()}{note[1:]}; every metric: docs/metrics.md, "
             "compare.json.", ""]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in cells]
    lines.insert(5, "|" + "---|" * len(cells[0]))
    notes = [f"- {r.kind}: {r.status}: {r.message}" for r in rows if r.message]
    return "\n".join([*lines, *(["", *notes] if notes else [])])
