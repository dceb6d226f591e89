"""The controller as a dm_control policy: ``TimeStep`` in, motor voltages out."""

from __future__ import annotations

from collections.abc import Callable

import dm_env
import numpy as np

from nh_mj.core.controller import ControlStep, FuController


class ControllerPolicy:
    """Wraps a :class:`FuController`; each call evaluates the law on the observation.

    ``on_step`` (optional) receives every :class:`ControlStep`, the run's per-step record;
    ``last`` holds the latest one.
    """

    def __init__(self, controller: FuController,
                 on_step: Callable[[ControlStep], None] | None = None) -> None:
        self.controller = controller
        self.on_step = on_step
        self.last: ControlStep | None = None

    def __call__(self, time_step: dm_env.TimeStep) -> np.ndarray:
        obs = time_step.observation
        step = self.controller.evaluate(
            float(obs["time"][0]), tuple(obs["pose"].tolist()), tuple(obs["velocity"].tolist()),
            tuple(obs["current"].tolist()), tuple(obs["motor_speed"].tolist()))
        self.last = step
        if self.on_step is not None:
            self.on_step(step)
        return np.array(step.V)
