"""PNG plots of a run: tracking errors, x-y path, voltages, currents."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: plots are files, never windows
import matplotlib.pyplot as plt
import numpy as np

from nh_mj.core.controller import ControlStep, signal_array

PLOT_FILES = ("errors.png", "path.png", "voltages.png", "currents.png")


def _save(fig: plt.Figure, axes: list[plt.Axes], path: Path, ncol: int = 1) -> None:
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", ncol=ncol)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_plots(steps: list[ControlStep], out_dir: Path, title: str) -> list[Path]:
    """Write the four PNG plots of a run into ``out_dir``; returns their paths."""
    t = signal_array(steps, "t")
    e, q, qd = signal_array(steps, "e"), signal_array(steps, "q"), signal_array(steps, "qd")
    V, V_law = signal_array(steps, "V_applied"), signal_array(steps, "V")
    current, i_star = signal_array(steps, "I"), signal_array(steps, "I_star")
    paths = [out_dir / name for name in PLOT_FILES]

    fig, (ax, axl) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, label in enumerate(("$e_x$ (m)", "$e_y$ (m)", "$e_θ$ (rad)")):
        ax.plot(t, e[:, i], label=label)
        axl.semilogy(t, np.maximum(np.abs(e[:, i]), 1e-16), label=label)
    ax.set(ylabel="e = q − qd", title=f"Tracking errors: {title}")
    axl.set(xlabel="t (s)", ylabel="|e|")
    _save(fig, [ax, axl], paths[0])

    fig, ax = plt.subplots(figsize=(6, 6))
    ax.plot(qd[:, 0], qd[:, 1], "k--", lw=1.2, label="reference", zorder=3)
    ax.plot(q[:, 0], q[:, 1], lw=1.5, label="robot (O)")
    ax.plot(q[0, 0], q[0, 1], "o", label="start")
    ax.set(xlabel="x (m)", ylabel="y (m)", title="x-y path", aspect="equal")
    _save(fig, [ax], paths[1])

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for i, color in enumerate(("C0", "C1")):
        ax.plot(t, V[:, i], color=color, label=f"$V_{i + 1}$ applied")
        if not np.array_equal(V[:, i], V_law[:, i]):  # only when the supply clipped the law
            ax.plot(t, V_law[:, i], color=color, ls=":", label=f"$V_{i + 1}$ asked by the law")
    ax.set(xlabel="t (s)", ylabel="V (V)", title="Motor voltages")
    _save(fig, [ax], paths[2])

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for i, color in enumerate(("C0", "C1")):
        ax.plot(t, current[:, i], color=color, label=f"$I_{i + 1}$")
        ax.plot(t, i_star[:, i], color=color, ls="--", label=f"$I^*_{i + 1}$")
    ax.set(xlabel="t (s)", ylabel="I (A)", title="Motor currents and desired currents")
    _save(fig, [ax], paths[3], ncol=2)
    return paths
