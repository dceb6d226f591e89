"""Reproduce the simulation of Fu et al. (2018), section IV, on the ideal model.

Circle of radius 2 at 1 rad/s, q(0) = (3, 0, 0.5), q̇(0) = 0, the controller at 1 kHz with
a zero-order hold, the project's parameters (nh_mj.core.params, docs/theory.md §8).
Writes the paper's Fig. 2 (tracking errors e1..e3 vs time), Fig. 3 (phase trajectories of
the reference and the robot) and Fig. 4 (x-y path) as PNG files and prints the metrics.

    python tools/reproduce_fu2018.py [--out DIR] [--rate HZ | --continuous]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018 import FuController
from nh_mj.core.metric_set import Records, offline_values, summary_rows
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import IdealPlant, initial_state, simulate
from nh_mj.core.reference import Ellipse, make_reference


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("runs/fu2018_ideal"))
    ap.add_argument("--duration", type=float, default=20.0, help="s")
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--rate", type=float, default=1000.0, help="control rate (Hz)")
    group.add_argument("--continuous", action="store_true", help="law inside the ODE")
    args = ap.parse_args()

    params = PlantParams()
    ctrl = FuController(ControllerContext(params, make_reference(Ellipse(a=2.0, b=2.0, rate=1.0))))
    print(ctrl.design.report())
    run = simulate(IdealPlant(params), ctrl, initial_state((3.0, 0.0, 0.5)), args.duration,
                   control_rate=None if args.continuous else args.rate)
    t, e, q, qd = run.t, run.signal("e"), run.signal("q"), run.signal("qd")
    after = args.duration / 2.0  # the expect time of a scenario without expect: bounds
    records = Records(t, e, run.signal("V"), run.signal("V_applied"), run.signal("I"),
                      "completed", after)
    for name, value in summary_rows(offline_values(records), "completed", after):
        print(f"{name:<34} {value}")

    args.out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, label in enumerate(("$e_1$ (x, m)", "$e_2$ (y, m)", "$e_3$ (θ, rad)")):
        ax.plot(t, e[:, i], label=label)
    ax.set(xlabel="t (s)", ylabel="tracking error", title="Fig. 2: tracking errors")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "fig2_tracking_errors.png", dpi=120)

    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6))
    for i, name in enumerate(("x (m)", "y (m)", "θ (rad)")):
        axes[i].plot(t, qd[:, i], "k--", label="reference")
        axes[i].plot(t, q[:, i], label="robot")
        axes[i].set(xlabel="t (s)", ylabel=name)
        axes[i].grid(True, alpha=0.3)
    axes[0].legend()
    fig.suptitle("Fig. 3: trajectories of the reference and the robot")
    fig.tight_layout()
    fig.savefig(args.out / "fig3_phase_trajectories.png", dpi=120)

    fig, ax = plt.subplots(figsize=(5, 5))
    ax.plot(qd[:, 0], qd[:, 1], "k--", label="reference", zorder=3)
    ax.plot(q[:, 0], q[:, 1], label="robot")
    ax.plot(*q[0, :2], "o", label="start")
    ax.set(xlabel="x (m)", ylabel="y (m)", title="Fig. 4: x-y path", aspect="equal")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out / "fig4_xy_path.png", dpi=120)
    print(f"figures written to {args.out}/")


if __name__ == "__main__":
    main()
