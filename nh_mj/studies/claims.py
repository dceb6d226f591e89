"""A claim's verdict from a study's rows: a pure function of study.json's ``runs``.

A row passes a criterion when its run completed, its value of the criterion's metric was
measured (not null) and ``value op threshold`` holds; with ``criterion.against: LAW`` the
value is the ratio of the row's metric to that of LAW's row of the same block at the same
swept values (both runs completed and measured, LAW's value not 0). The verdict rule is then read on
the selected rows: ``all`` (every row passes), ``any`` (at least one), ``none`` (no row:
for a claim that a law fails), ``fraction OP X`` (the passing fraction against X). A
claim that selects no row (a law left out of the short form) is "not judged".
"""

from __future__ import annotations

import math
import operator
import re
from collections.abc import Callable, Mapping
from typing import Any

_OPS: dict[str, Callable[[float, float], bool]] = {
    "<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge}
_FRACTION = re.compile(r"^fraction\s*(<=|>=|<|>)\s*([0-9]*\.?[0-9]+)$")
HOLDS, FAILS, NOT_JUDGED = "holds", "fails", "not judged"
CLAIM_FIELDS = ("value", "fraction", "passed", "count", "unmeasured", "verdict",
                "threshold")
"""The fields of a claim's result that prose placeholders may read
(``{claims.<id>.<field>}``): value, the worst measured value of the metric over the
selected rows (the largest for < and <=, the smallest for > and >=; in the metric's
unit, null if none was measured); fraction, passed and count, the passing rows;
unmeasured, the rows without a value; verdict; threshold, the criterion's."""


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, int | float) and isinstance(b, int | float) and not isinstance(a, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=1e-12)
    return a == b


def select(criterion: Mapping[str, Any], runs: list[Mapping[str, Any]]
           ) -> list[tuple[str, Mapping[str, Any]]]:
    """The (block id, row) pairs a criterion reads: its blocks' rows of its laws whose
    swept values equal its ``where`` (with ``against``, not that law's own rows)."""
    laws = criterion.get("laws")
    where = criterion.get("where") or {}
    against = criterion.get("against")
    out = []
    for block in runs:
        if block["id"] not in criterion["runs"]:
            continue
        for row in block["rows"]:
            if laws is not None and row["law"] not in laws:
                continue
            if against is not None and row["law"] == against:
                continue
            if all(k in row["point"] and _same(row["point"][k], v) for k, v in where.items()):
                out.append((block["id"], row))
    return out


def value_of(criterion: Mapping[str, Any], row: Mapping[str, Any],
             block: Mapping[str, Any] | None = None) -> float | None:
    """The value a row is judged on: its metric, or with ``criterion.against`` the ratio
    of its metric to that of the ``against`` law's row of the same block (``block``) at
    the same swept values (None where either is not measured, that row is missing or did
    not complete, or its value is 0)."""
    value = row["metrics"].get(criterion["metric"])
    against = criterion.get("against")
    if against is None or value is None:
        return value
    ref = next((r for r in (block or {}).get("rows", [])
                if r["law"] == against and r["point"].keys() == row["point"].keys()
                and all(_same(r["point"][k], v) for k, v in row["point"].items())), None)
    if ref is None or ref["status"] != "completed":
        return None
    base = ref["metrics"].get(criterion["metric"])
    return None if base is None or base == 0 else value / base


def passes(criterion: Mapping[str, Any], row: Mapping[str, Any],
           block: Mapping[str, Any] | None = None) -> bool:
    """Whether one row meets the criterion (a run that did not complete does not)."""
    value = value_of(criterion, row, block)
    return (row["status"] == "completed" and value is not None
            and _OPS[criterion["op"]](value, criterion["threshold"]))


def rule_holds(rule: str, passed: int, count: int) -> bool:
    """The verdict rule on ``passed`` of ``count`` rows (count > 0)."""
    rule = rule.strip()
    if rule == "all":
        return passed == count
    if rule == "any":
        return passed > 0
    if rule == "none":
        return passed == 0
    m = _FRACTION.match(rule)
    if m is None:
        raise ValueError(f"verdict rule {rule!r}: all, any, none or \"fraction OP X\"")
    return _OPS[m.group(1)](passed / count, float(m.group(2)))


def judge(claim: Mapping[str, Any], runs: list[Mapping[str, Any]]) -> dict[str, Any]:
    """The result of one claim (its spec as study.json holds it: id, text, source,
    criterion, verdict, prose) on the study's runs: the spec's fields, then the
    :data:`CLAIM_FIELDS` and ``failing``, the rows that did not pass (block, law, swept
    values, status, value)."""
    c = claim["criterion"]
    rows = select(c, runs)
    blocks = {b["id"]: b for b in runs}
    ok = [passes(c, r, blocks[b]) for b, r in rows]
    values = [value_of(c, r, blocks[b]) for b, r in rows]
    measured = [v for v in values if v is not None]
    worst = (max if c["op"] in ("<", "<=") else min)(measured) if measured else None
    count, passed = len(rows), sum(ok)
    if count == 0:
        verdict = NOT_JUDGED
    else:
        verdict = HOLDS if rule_holds(claim["verdict"], passed, count) else FAILS
    failing = [{"run": block, "law": r["law"], "point": dict(r["point"]),
                "status": r["status"], "value": v}
               for (block, r), good, v in zip(rows, ok, values, strict=True) if not good]
    return {"id": claim["id"], "text": claim["text"], "source": claim["source"],
            "criterion": dict(c), "rule": claim["verdict"], "prose": claim.get("prose", ""),
            "value": worst, "fraction": passed / count if count else None,
            "passed": passed, "count": count, "unmeasured": len(values) - len(measured),
            "verdict": verdict, "threshold": c["threshold"], "failing": failing}
