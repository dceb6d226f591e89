"""How often and how far fu2018_bounded's own voltage clamp acts (docs/beyond-the-paper.md §2.4).

The law records (48) as its ask V and what it sends, (48) held within the voltage window,
as V_applied (nh_mj/core/controllers/base.py). This runs shipped scenarios with the
bounded law, as the runner runs them (load_scenario → resolve → run_closed_loop: MuJoCo
unless the file says ideal), and prints for each:

* clamp steps: control steps at which V_applied ≠ V (either motor), their fraction of the
  steps, and the time they hold (s; each step's hold until the next, as ``clipped_s``);
  the first and last time the clamp acts;
* over supply: steps at which the ask |V| exceeds the supply (either motor);
* peak |V| asked, peak |V_applied|, and the peak excess max |V| − supply (negative: the
  ask stays that far inside the supply);
* peak |V − V_applied|: the largest move of the clamp (the window also acts within the
  supply, for the current limit);
* I* clamp steps: control steps at which the dynamic level's clamp acts (I* ≠ I*nominal).

    python tools/bounded_clamp.py [SCENARIO ...] [--supply V] [--current-limit A|none]

SCENARIO: a shipped scenario's name (scenarios/NAME.yaml); default: the three below.
--supply, --current-limit: set motors.supply, motors.current_limit in every one.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
import yaml

from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve

KIND = "fu2018_bounded"
DEFAULT = ("fu2018_circle", "bounded_12v", "large_initial_error")


def clamp_stats(steps: Sequence[Any], supply: float) -> dict[str, float]:
    """The clamp's statistics of a run's records (module docstring), as floats."""
    t = np.array([s.t for s in steps])
    V = np.array([s.V for s in steps])
    Va = np.array([s.V_applied for s in steps])
    acts = np.any(Va != V, axis=1)
    over = np.any(np.abs(V) > supply, axis=1)
    held = np.diff(t, append=t[-1]) if t.size else t
    when = t[acts]
    I_clamped = np.any(np.array([s.I_star for s in steps])
                       != np.array([s.I_star_nominal for s in steps]), axis=1)
    return {
        "steps": float(t.size),
        "clamp_steps": float(acts.sum()),
        "clamp_fraction": float(acts.mean()) if t.size else math.nan,
        "clamp_s": float(held[acts].sum()),
        "first_s": float(when[0]) if when.size else math.nan,
        "last_s": float(when[-1]) if when.size else math.nan,
        "over_supply_steps": float(over.sum()),
        "peak_V": float(np.abs(V).max()),
        "peak_V_applied": float(np.abs(Va).max()),
        "peak_excess": float(np.abs(V).max() - supply),
        "peak_move": float(np.abs(V - Va).max()),
        "I_clamp_steps": float(I_clamped.sum()),
    }


def measure(name: str, motors: dict | None = None) -> tuple[float, dict[str, float]]:
    """(supply, clamp_stats) of the shipped scenario ``name`` run with the bounded law,
    its ``motors`` section updated with ``motors``."""
    path = SCENARIO_DIR / f"{name}.yaml"
    data = yaml.safe_load(path.read_text())
    data.setdefault("motors", {}).update(motors or {})
    setup = resolve(parse_scenario(data, str(path)), str(path), kind=KIND)
    steps: list = []
    run_closed_loop(setup, steps.append)
    return setup.supply, clamp_stats(steps, setup.supply)


def main(argv: Sequence[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*", default=list(DEFAULT),
                    help="shipped scenario names (scenarios/NAME.yaml)")
    ap.add_argument("--supply", type=float, help="motors.supply (V) for every scenario")
    ap.add_argument("--current-limit", help="motors.current_limit (A, or none)")
    args = ap.parse_args(argv)
    motors: dict = {}
    if args.supply is not None:
        motors["supply"] = args.supply
    if args.current_limit is not None:
        motors["current_limit"] = (None if args.current_limit == "none"
                                   else float(args.current_limit))
    print("| scenario | supply (V) | clamp steps | fraction | clamp (s) | first-last (s) "
          "| over supply (steps) | peak \\|V\\| asked | peak \\|V\\| applied "
          "| peak excess (V) | peak \\|V − V_applied\\| (V) | I* clamp steps |")
    print("| --- " * 12 + "|")
    for name in args.scenarios:
        supply, r = measure(name, motors)
        span = ("—" if math.isnan(r["first_s"])
                else f"{r['first_s']:.3f}-{r['last_s']:.3f}")
        print(f"| {name} | {supply:g} | {r['clamp_steps']:.0f} of {r['steps']:.0f} "
              f"| {100 * r['clamp_fraction']:.2f} % | {r['clamp_s']:.3f} | {span} "
              f"| {r['over_supply_steps']:.0f} | {r['peak_V']:.4g} | {r['peak_V_applied']:.4g} "
              f"| {r['peak_excess']:+.4g} | {r['peak_move']:.4g} "
              f"| {r['I_clamp_steps']:.0f} |", flush=True)


if __name__ == "__main__":
    main()
