"""PNG plots of a run: tracking errors, x-y path, voltages, currents, and the diagnostics
the law declares with ``plot`` ("own": a plot of its own; "I" or "V": drawn dashed over
the currents or voltages)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: plots are files, never windows
import matplotlib.pyplot as plt
import numpy as np

from nh_mj.core.metric_set import AFTER_EXPECT, BY_NAME, METRICS, Records
from nh_mj.core.signals import Signal, signal_array

PLOT_FILES = ("errors.png", "path.png", "voltages.png", "currents.png")
"""Every run's plots; a law's diagnostics with plot="own" add ``<name>.png``."""


def _save(fig: plt.Figure, axes: list[plt.Axes], path: Path, ncol: int = 1) -> None:
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", ncol=ncol)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _overlay(ax: plt.Axes, steps: list, t: np.ndarray, signals: list[Signal]) -> None:
    """The diagnostics declared to overlay this plot, dashed, in the same colours."""
    for sig in signals:
        values = signal_array(steps, sig.name)
        for i, label in enumerate(sig.element_names):
            ax.plot(t, values[:, i], color=f"C{i}", ls="--", label=label)


def _expect_marker(ax: plt.Axes, after: float | None) -> None:
    """The expect time, after which the windowed metrics are taken (a dotted line)."""
    if after is None:
        return
    names = ", ".join(m.name for m in METRICS if m.window is AFTER_EXPECT)
    ax.axvline(after, color="0.4", ls=":", lw=1.0, label=f"expect time: {names} after it")


def _max_e_text(steps: list, after: float | None) -> str:
    """The declared max_e of a run's records, for a title or a legend ("" without an
    expect time or a record after it)."""
    if after is None:
        return ""
    m = BY_NAME["max_e"]
    value = m.offline(Records.of(steps, "completed", after))
    return "" if value is None else f"{m.name} = {value:.3g} {m.unit}"


def write_plots(steps: list, out_dir: Path, title: str, after: float | None = None
                ) -> list[Path]:
    """Write the PNG plots of a run's records into ``out_dir``; returns their paths.
    ``after``: the expect time (s), marked on the errors plot with the run's max_e."""
    signals = type(steps[0]).SIGNALS
    over = {name: [s for s in signals if s.plot == name] for name in ("I", "V")}
    t = signal_array(steps, "t")
    e, q, qd = signal_array(steps, "e"), signal_array(steps, "q"), signal_array(steps, "qd")
    V, V_law = signal_array(steps, "V_applied"), signal_array(steps, "V")
    current = signal_array(steps, "I")
    own = [s for s in signals if s.plot == "own"]
    paths = [out_dir / name for name in (*PLOT_FILES, *(f"{s.name}.png" for s in own))]

    fig, (ax, axl) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for i, label in enumerate(("$e_x$ (m)", "$e_y$ (m)", "$e_θ$ (rad, θ = 0 faces +y)")):
        ax.plot(t, e[:, i], label=label)
        axl.semilogy(t, np.maximum(np.abs(e[:, i]), 1e-16), label=label)
    _expect_marker(axl, after)
    max_e = _max_e_text(steps, after)
    ax.set(ylabel="e = q − qd", title=f"Tracking errors: {title}"
           + (f"\n{max_e} for t ≥ {after:g} s" if max_e else ""))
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
    _overlay(ax, steps, t, over["V"])
    ax.set(xlabel="t (s)", ylabel="V (V)", title="Motor voltages")
    _save(fig, [ax], paths[2])

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for i, color in enumerate(("C0", "C1")):
        ax.plot(t, current[:, i], color=color, label=f"$I_{i + 1}$")
    _overlay(ax, steps, t, over["I"])
    ax.set(xlabel="t (s)", ylabel="I (A)",
           title="Motor currents" + "".join(f", {s.description}" for s in over["I"]))
    _save(fig, [ax], paths[3], ncol=2)

    for sig, path in zip(own, paths[len(PLOT_FILES):], strict=True):
        values = signal_array(steps, sig.name)
        fig, ax = plt.subplots(figsize=(8, 3.5))
        for i, label in enumerate(sig.element_names):
            ax.plot(t, values[:, i], label=label)
        ax.set(xlabel="t (s)", ylabel=f"{sig.name} ({sig.unit})", title=sig.description)
        _save(fig, [ax], path, ncol=2)
    return paths


COMPARE_PLOTS = ("compare_errors.png", "compare_paths.png", "compare_voltages.png")


def write_compare_plots(runs: dict[str, list], out_dir: Path, title: str,
                        after: float | None = None) -> list[Path]:
    """Overlays of several laws on one scenario: max_i |e_i| on a log scale (each law's
    max_e after the expect time ``after`` in its legend), the x-y paths with the
    reference, and the applied voltages."""
    paths = [out_dir / name for name in COMPARE_PLOTS]
    fig, ax = plt.subplots(figsize=(8, 4))
    for kind, steps in runs.items():
        e = np.max(np.abs(signal_array(steps, "e")), axis=1)
        max_e = _max_e_text(steps, after)
        ax.semilogy(signal_array(steps, "t"), np.maximum(e, 1e-16),
                    label=f"{kind} ({max_e})" if max_e else kind)
    _expect_marker(ax, after)
    ax.set(xlabel="t (s)", ylabel="max_i |e_i| (m or rad)", title=f"Tracking errors: {title}")
    _save(fig, [ax], paths[0])

    fig, ax = plt.subplots(figsize=(6, 6))
    first = next(iter(runs.values()))
    qd = signal_array(first, "qd")
    ax.plot(qd[:, 0], qd[:, 1], "k--", lw=1.2, label="reference", zorder=3)
    for kind, steps in runs.items():
        q = signal_array(steps, "q")
        ax.plot(q[:, 0], q[:, 1], lw=1.3, label=kind)
    ax.set(xlabel="x (m)", ylabel="y (m)", title="x-y paths", aspect="equal")
    _save(fig, [ax], paths[1])

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for i, ax in enumerate(axes):
        for kind, steps in runs.items():
            ax.plot(signal_array(steps, "t"), signal_array(steps, "V_applied")[:, i],
                    lw=1.0, label=kind)
        ax.set(ylabel=f"$V_{i + 1}$ applied (V)")
    axes[0].set(title="Applied voltages")
    axes[1].set(xlabel="t (s)")
    _save(fig, list(axes), paths[2])
    return paths
