"""The realism ladder: every registered law on the paper's scenario with each realism
element alone, then all together, and one-at-a-time sweeps of the encoder resolution,
the latency and the current sensor's noise. Writes docs/realism-ladder.json (every
number) and docs/realism-ladder.md (rendered from that JSON alone).

    python tools/realism_ladder.py            # run everything, write both files
    python tools/realism_ladder.py --render   # rewrite the page from the JSON
    python tools/realism_ladder.py --check    # the page equals what the JSON renders to

Every run is a sweep run (nh_mj.sweeps.chunk.run_chunk, the batch engine with every law
vectorised), judged by the base scenario's own ``expect.max_error`` bound: the paper's
circle, max_i |e_i| ≤ 3e-3 for t ≥ 8 s, on a 10 s run. The errors are the truth's (where
a law sees an estimated pose, ``pose_seen_err`` is how far off its estimate was).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
JSON_PATH = ROOT / "docs" / "realism-ladder.json"
PAGE = ROOT / "docs" / "realism-ladder.md"
BASE = "fu2018_circle"
SET = {"duration": 10.0, "render.enabled": False}

ENCODERS = {"kind": "encoders", "cpr": 1024}
CURRENT_SENSOR = {"kind": "current_sensor", "gain_error": 0.01, "offset": 0.02,
                  "noise": 0.05, "seed": 1, "bits": 12, "full_scale": 30.0}
ODOMETRY = {"kind": "odometry"}
FIXES = {"kind": "pose_fixes", "rate": 10.0, "noise": [0.005, 0.005, 0.005], "delay": 10,
         "gain": [0.3, 0.3, 0.3]}
RUNGS: dict[str, list[dict[str, Any]]] = {
    "none (the paper's)": [],
    "battery": [{"kind": "battery", "v_full": 48.0, "v_empty": 42.0, "r_internal": 0.2,
                 "capacity": 5.0}],
    "driver": [{"kind": "driver", "r_on": 0.05, "pwm_frequency": 20000.0,
                "dead_time": 1.0e-6}],
    "latency 1 period": [{"kind": "latency", "steps": 1}],
    "encoders 1024 CPR": [ENCODERS],
    "current sensor": [CURRENT_SENSOR],
    "odometry": [ODOMETRY],
    "odometry + fixes": [ODOMETRY, FIXES],
}
RUNGS["all together"] = [e for rung in list(RUNGS.values())[1:6] for e in rung] + [
    {**ODOMETRY}, FIXES]
"""Each element alone, then all (the encoders feed the odometry)."""

SWEEPS: dict[str, tuple[str, list[dict[str, Any]], str, list[Any]]] = {
    "encoder CPR": ("counts per motor turn", [ENCODERS], "realism[0].cpr",
                    [4096, 1024, 256, 64, 16]),
    "latency": ("control periods of 1 ms", [{"kind": "latency", "steps": 1}],
                "realism[0].steps", [1, 2, 5, 10, 20]),
    "current noise": ("σ (A)", [{"kind": "current_sensor", "noise": 0.05, "seed": 1}],
                      "realism[0].noise", [0.01, 0.03, 0.1, 0.3, 1.0]),
}
"""One element's parameter over a range, from the mildest value to the harshest: (its
unit, the base realism list, the key, the values). "Holds to": the last value before the
first one whose run misses the bound."""


def _laws() -> list[str]:
    from nh_mj.core.controllers import REGISTRY

    return sorted(REGISTRY)


def _rows(axes: list[dict[str, Any]], name: str, realism: list | None = None
          ) -> list[dict[str, Any]]:
    """The rows of a sweep of the base over ``axes`` (product), as one batch."""
    from nh_mj.io.sweep_spec import parse_sweep
    from nh_mj.sweeps.chunk import run_chunk

    data = {"description": name, "base": BASE,
            "set": {**SET, **({"realism": realism} if realism is not None else {})},
            "axes": axes, "combine": "product"}
    sweep = parse_sweep(data, name)
    return run_chunk(json.dumps(data), name, tuple(range(sweep.count)))


def _cell(row: dict[str, Any]) -> dict[str, Any]:
    keep = ("status", "converged", "max_e", "rms_e", "pose_seen_err", "peak_V_asked",
            "peak_I", "reason")
    return {k: (None if isinstance(row[k], float) and math.isnan(row[k]) else row[k])
            for k in keep}


def _revision() -> str:
    """HEAD's commit, marked when the tree differs from it."""
    def git(*args: str) -> str:
        return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()

    try:
        dirty = git("status", "--porcelain", "--untracked-files=no")
        return git("rev-parse", "HEAD") + (" with uncommitted changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run() -> dict[str, Any]:
    """Every number of the page."""
    import mujoco
    import numpy

    from nh_mj import __version__
    from nh_mj.io.scenario import SCENARIO_DIR

    laws = _laws()
    base = yaml.safe_load((SCENARIO_DIR / f"{BASE}.yaml").read_text())
    bound = base["expect"]["max_error"][0]
    ladder_rows = _rows([{"key": "realism", "values": list(RUNGS.values())},
                         {"key": "controller.kind", "values": laws}], "realism ladder")
    ladder = {rung: {law: _cell(ladder_rows[i * len(laws) + j]) for j, law in enumerate(laws)}
              for i, rung in enumerate(RUNGS)}
    sweeps = {}
    for title, (unit, realism, key, values) in SWEEPS.items():
        rows = _rows([{"key": key, "values": values},
                      {"key": "controller.kind", "values": laws}], title, realism)
        sweeps[title] = {"unit": unit, "key": key, "values": values, "realism": realism,
                         "laws": {law: [_cell(rows[i * len(laws) + j])
                                        for i in range(len(values))]
                                  for j, law in enumerate(laws)}}
    return {"base": BASE, "set": SET, "bound": bound, "laws": laws,
            "rungs": {name: elements for name, elements in RUNGS.items()},
            "ladder": ladder, "sweeps": sweeps,
            "made_by": {"revision": _revision(), "nh_mj": __version__,
                        "mujoco": mujoco.__version__, "numpy": numpy.__version__,
                        "python": platform.python_version(),
                        "machine": f"{platform.machine()} {platform.processor()}".strip()}}


def _fmt(cell: dict[str, Any]) -> str:
    if cell["status"] != "completed":
        return f"{cell['status']} ✗"
    value = cell["max_e"]
    mark = "✓" if cell["converged"] else "✗"
    return f"{value:.2g} {mark}" if value is not None else "–"


def render(data: dict[str, Any]) -> str:
    """The page, from the JSON alone."""
    bound, laws = data["bound"], data["laws"]
    lines = [
        "# The realism ladder",
        "",
        "<!-- generated by tools/realism_ladder.py from docs/realism-ladder.json; do not "
        "edit -->",
        "",
        f"Every registered law on the paper's scenario (`{data['base']}`, run for "
        f"{data['set']['duration']:g} s), with each realism element of docs/realism.md "
        "alone, then all together. A cell is max_i |e_i| of the true pose over t ≥ "
        f"{bound['after']:g} s (m or rad), ✓ where it is within the scenario's own bound "
        f"{bound['max']:g} (`expect.max_error`), ✗ where it is not. Each run is a sweep "
        "run on the batch engine. Made by revision "
        f"`{data['made_by']['revision'][:12]}`{data['made_by']['revision'][40:]}, "
        f"nh-mj {data['made_by']['nh_mj']}, MuJoCo "
        f"{data['made_by']['mujoco']}, numpy {data['made_by']['numpy']}, on "
        f"{data['made_by']['machine']}.",
        "",
        "| element | " + " | ".join(laws) + " |",
        "|---|" + "---|" * len(laws),
    ]
    for rung, cells in data["ladder"].items():
        lines.append(f"| {rung} | " + " | ".join(_fmt(cells[law]) for law in laws) + " |")
    lines += ["", "The elements of each rung:", ""]
    for rung, elements in data["rungs"].items():
        text = "; ".join(json.dumps(e, separators=(", ", ": ")) for e in elements) or "none"
        lines.append(f"- {rung}: `{text}`")
    seen = {rung: max((c["pose_seen_err"] or 0.0) for c in cells.values())
            for rung, cells in data["ladder"].items()}
    lines += ["", "The largest error of the pose a law saw against the truth "
              "(`pose_seen_err`, m or rad), over the laws, where it is not 0:", ""]
    lines += [f"- {rung}: {value:.2g}" for rung, value in seen.items() if value > 0.0]
    lines += ["", "What each law asked at the start, beside how far its odometry drifted "
              "(the `odometry` rung: the estimate integrates the wheels, so it drifts by what "
              "they slip; a start that asks more current than the contacts can pass spins "
              "them):", "",
              "| law | pose_seen_err (m or rad) | peak \\|V\\| asked (V) | peak \\|I\\| (A) |",
              "|---|---|---|---|"]
    for law in laws:
        c = data["ladder"]["odometry"][law]
        lines.append(f"| {law} | {c['pose_seen_err']:.2g} | {c['peak_V_asked']:.3g} | "
                     f"{c['peak_I']:.3g} |")
    lines += ["", "## Where each law stops holding its bound", ""]
    for title, sweep in data["sweeps"].items():
        values = sweep["values"]
        lines += [f"### {title} ({sweep['unit']}; `{sweep['key']}` of "
                  f"`{json.dumps(sweep['realism'])}`)", "",
                  "| law | " + " | ".join(f"{v:g}" for v in values) + " | holds to |",
                  "|---|" + "---|" * (len(values) + 1)]
        for law in laws:
            cells = sweep["laws"][law]
            k = next((i for i, c in enumerate(cells) if not c["converged"]), len(cells))
            verdict = ("all" if k == len(cells) else "none" if k == 0
                       else f"{values[k - 1]:g}")
            if k < len(cells):
                verdict += f" (fails at {values[k]:g})"
            lines.append(f"| {law} | " + " | ".join(_fmt(c) for c in cells)
                         + f" | {verdict} |")
        lines.append("")
    notes = [(rung, law, c["reason"]) for rung, cells in data["ladder"].items()
             for law, c in cells.items() if c["reason"]]
    if notes:
        lines += ["Runs that stopped early:", ""]
        lines += [f"- {rung}, {law}: {reason}" for rung, law, reason in notes]
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--render", action="store_true", help="only rewrite the page")
    parser.add_argument("--check", action="store_true",
                        help="fail if the page is not what the JSON renders to")
    args = parser.parse_args(argv)
    if args.check:
        data = json.loads(JSON_PATH.read_text())
        if PAGE.read_text() != render(data):
            print(f"{PAGE} differs from what {JSON_PATH} renders to: run "
                  "python tools/realism_ladder.py --render", file=sys.stderr)
            return 1
        return 0
    if not args.render:
        JSON_PATH.write_text(json.dumps(run(), indent=1, allow_nan=False) + "\n")
    PAGE.write_text(render(json.loads(JSON_PATH.read_text())))
    print(PAGE)
    return 0


if __name__ == "__main__":
    sys.exit(main())
