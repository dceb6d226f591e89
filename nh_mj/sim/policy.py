"""The controller as a dm_control policy: ``TimeStep`` in, motor voltages out."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import dm_env
import numpy as np

from nh_mj.core.controllers.base import Controller


class ControllerPolicy:
    """Wraps a :class:`~nh_mj.core.controllers.base.Controller`; each call evaluates the
    law on the observation and returns the record's V_applied, what the law sends clipped
    to the supply (not V, its nominal ask; the task clips again to the ctrlrange, a no-op).

    ``on_step`` (optional) receives every step's record (the controller's ``Record``);
    ``last`` holds the latest one. :meth:`reset` restarts the law's internal state.
    """

    def __init__(self, controller: Controller,
                 on_step: Callable[[Any], None] | None = None) -> None:
        self.controller = controller
        self.on_step = on_step
        self.last: Any = None

    def reset(self) -> None:
        self.controller.reset()
        self.last = None

    def evaluate(self, time_step: dm_env.TimeStep) -> Any:
        """The law's record of its step on the observation (``last`` becomes it)."""
        obs = time_step.observation
        q = tuple(obs["pose"].tolist())
        if self.controller.trailers:  # a law of the tractor-trailer: the trailers' headings
            q += tuple(obs["trailers"].tolist())
        step = self.controller.step(
            float(obs["time"][0]), q, tuple(obs["velocity"].tolist()),
            tuple(obs["current"].tolist()), tuple(obs["motor_speed"].tolist()))
        self.last = step
        return step

    def __call__(self, time_step: dm_env.TimeStep) -> np.ndarray:
        step = self.evaluate(time_step)
        if self.on_step is not None:
            self.on_step(step)
        return np.array(step.V_applied)
