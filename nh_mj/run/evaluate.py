"""After a run: the ``expect:`` checks, the metrics and ``summary.json`` (strict JSON)."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from nh_mj.core.metric_set import Records, Value, offline_values
from nh_mj.core.signals import signal_array
from nh_mj.io.mcap_log import run_metadata
from nh_mj.io.scenario import Scenario
from nh_mj.run.resolve import Setup


@dataclass
class Check:
    """One ``expect:`` bound and whether the run met it; value None: not measurable (the
    run stopped before the bound applies)."""

    name: str
    bound: float
    value: float | None

    @property
    def passed(self) -> bool:
        return self.value is not None and self.value <= self.bound


@dataclass
class RunResult:
    """What a run produced. status: completed, diverged or interrupted; metrics: every
    declared metric (:data:`nh_mj.core.metric_set.METRICS`) by name, its errors over
    t ≥ ``after`` (s, the expect time)."""

    out_dir: Path
    status: str
    message: str
    steps: list
    metrics: dict[str, Value]
    after: float
    wall_time: float
    checks: list[Check] = field(default_factory=list)
    video: Path | None = None
    frames: int = 0
    notes: list[str] = field(default_factory=list)
    lmi: str | None = None  # the LMI design's α and why, for laws designed by (23)

    @property
    def real_time_factor(self) -> float:
        sim_time = self.steps[-1].t if self.steps else 0.0
        return sim_time / self.wall_time if self.wall_time > 0 else math.inf


def run_metrics(steps: list, status: str, after: float,
                seen: Sequence | bool | None = False) -> dict[str, Value]:
    """Every declared metric of a run's records (offline forms), by name; ``after``: the
    expect time (s); ``seen``: the poses the law saw (:meth:`Records.of`)."""
    return offline_values(Records.of(steps, status, after, seen))


def checks_of(scenario: Scenario, steps: list) -> list[Check]:
    """Evaluate the scenario's ``expect:`` bounds on a run's records."""
    checks: list[Check] = []
    t, e = signal_array(steps, "t"), np.abs(signal_array(steps, "e"))
    for b in scenario.expect.max_error:
        sel = t >= b.after
        value = float(np.max(e[sel])) if sel.any() else None
        checks.append(Check(f"max |e| for t >= {b.after:g} s", b.max, value))
    if scenario.expect.max_voltage is not None:
        asked = max((max(abs(s.V[0]), abs(s.V[1])) for s in steps), default=None)
        checks.append(Check("peak |V| asked by the law", scenario.expect.max_voltage, asked))
    if scenario.expect.max_current is not None:
        peak = (float(np.max(np.abs(signal_array(steps, "I")))) if len(steps) >= 2
                else None)
        checks.append(Check("peak |I|", scenario.expect.max_current, peak))
    if steps and steps[-1].t < scenario.duration - 1e-9:
        for c in checks:
            c.value = None  # a run that stopped early meets no bound
    return checks


def strict_json(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON null), so that strict
    parsers (JSON.parse, jq) read the file."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict_json(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return strict_json(asdict(value))
    return value


def controller_report(setup: Setup) -> dict[str, Any]:
    """The law that ran: its kind, options and (for LMI-designed laws) its gain design."""
    design = getattr(setup.controller, "design", None)
    return {"kind": setup.kind, "options": asdict(setup.controller.options),
            "design": asdict(design) if design is not None else None,
            "design_alpha": design.alpha_choice if design is not None else None,
            "design_report": design.report() if design is not None else None}


def write_summary(result: RunResult, setup: Setup, source: str) -> Path:
    """``summary.json`` of a run: status, metrics, checks, the law, the models, versions."""
    path = result.out_dir / "summary.json"
    doc = {
        "status": result.status,
        "message": result.message,
        "steps": len(result.steps),
        "sim_time": result.steps[-1].t if result.steps else 0.0,
        "expect_time_s": result.after,
        "metrics": result.metrics,
        "checks": [{"name": c.name, "bound": c.bound, "value": c.value, "passed": c.passed}
                   for c in result.checks],
        "video": ({"file": result.video.name, "frames": result.frames,
                   "fps": setup.scenario.render.fps} if result.video else None),
        "notes": result.notes,
        "controller": controller_report(setup),
        "controller_model": asdict(setup.controller_params),
        "plant_model": asdict(setup.true_params),
        "scenario": {"as_given": source, "resolved": setup.scenario.model_dump(mode="json")},
        "versions": run_metadata()["versions"],
        # Wall-clock numbers differ run to run; everything above is deterministic.
        "timing": {"wall_time_s": result.wall_time,
                   "real_time_factor": result.real_time_factor},
    }
    path.write_text(json.dumps(strict_json(doc), indent=2, default=str, allow_nan=False) + "\n")
    return path
