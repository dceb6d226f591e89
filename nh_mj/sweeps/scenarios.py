"""Scenarios as the robots of one batch: one compiled model, per-robot fields.

A batch runs one compiled model, so the scenarios must agree on what is compiled into it
and cannot be made per simulation (:func:`batch_key`): the model file, the motors (L, R,
Ka, KN, gear, the plugin or MuJoCo's built-in <dcmotor>), the physics timestep and the
plant (mujoco). They may differ in what is: initial state,
payload, wheel friction and damping, supply, controller (law, gains, rate, mismatch),
reference, duration, sensor noise, abort bound and disturbances (each robot's own copy of
the model fields they change, :mod:`nh_mj.sim.kernel`).

The model is built as the single run builds each scenario's, with the payload body when
any scenario has a payload (the others get a massless one).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from typing import Any

import mujoco

from nh_mj.io.sweep_spec import Sweep, SweepError
from nh_mj.run.loop import disturbances_of, realism_of, sensors_of
from nh_mj.run.resolve import model_path_of, resolve
from nh_mj.sim.build import MotorOverrides, RobotBuild, compile_build
from nh_mj.sweeps.batch import BatchResult, Payload, RobotSpec

# what a scenario's compiled robot and law do not depend on
_PER_RUN = {"description", "initial_state", "duration", "sensor_noise", "expect", "render",
            "realism",
            "outputs"}


def _resolve(scenario: Any, file: str) -> Any:
    return resolve(scenario, file), model_path_of(scenario)


def _sensors(scenario: Any) -> Any:
    """The single run's sensors, None for the true state."""
    return None if scenario.controller.perfect_state else sensors_of(scenario)


def batch_key(scenario: Any) -> tuple:
    """What the scenarios of one batch must share, being compiled into its one model: the
    plant, the model file, the motors (L, R, Ka, KN, gear, plugin or built-in) and the
    physics timestep. Scenarios with equal keys can be robots of one batch."""
    m = scenario.motors
    return (scenario.plant, scenario.robot.model, m.L, m.R, m.Ka, m.KN, m.gear,
            scenario.physics.timestep, m.model)


_NOT_IN_A_BATCH = {
    "plant": "a batch runs the MuJoCo robot only (plant: mujoco); run plant 'ideal' with "
             "nh-mj run or nh-mj compare",
}


def batch_problem(scenario: Any) -> tuple[str, str] | None:
    """(key, problem) of what a batch cannot run in a scenario, or None."""
    if scenario.plant != "mujoco":
        return "plant", _NOT_IN_A_BATCH["plant"]
    return None


def check_batchable(sweep: Sweep) -> None:
    """SweepError (one line) for a sweep whose runs a batch cannot hold: its base
    scenario's plant or disturbances, or an axis that sweeps them (checked before any
    chunk runs, so that no worker fails with a traceback)."""
    if (problem := batch_problem(sweep.base_scenario)) is not None:
        raise SweepError(sweep.file, f"base.{problem[0]}", problem[1])
    for i, path in enumerate(sweep.paths):
        if path[0] in _NOT_IN_A_BATCH:
            raise SweepError(sweep.file, f"axes[{i}].key",
                             f"{sweep.keys[i]}: {_NOT_IN_A_BATCH[path[0]]}")


def robots_from_scenarios(scenarios: Sequence[Any], files: Sequence[str] | None = None
                          ) -> tuple[mujoco.MjModel, list[RobotSpec]]:
    """The batch model and one RobotSpec per scenario (its controller as ``resolve``
    builds it). ValueError naming the scenario for what one batch cannot hold."""
    if not scenarios:
        raise ValueError("no scenarios")
    files = list(files) if files is not None else [f"scenario {i}" for i in range(len(scenarios))]
    first = batch_key(scenarios[0])
    for f, sc in zip(files, scenarios, strict=True):
        if (problem := batch_problem(sc)) is not None:
            raise ValueError(f"{f}: {problem[0]}: {problem[1]}")
        if batch_key(sc) != first:
            raise ValueError(f"{f}: model, motors, timestep or plant differ from "
                             f"{files[0]}'s; one batch compiles one model")
    # the law does not depend on the start, the duration, the noise or the bounds: one
    # resolve per distinct rest (a stateful law is copied, one per robot)
    setups, path, resolved = [], None, {}
    for f, sc in zip(files, scenarios, strict=True):
        key = sc.model_dump_json(exclude=_PER_RUN)
        if key not in resolved:
            resolved[key] = _resolve(sc, f)
        setup, path = resolved[key]
        setups.append(setup)
    with_payload = next((sc.robot.payload for sc in scenarios if sc.robot.payload.mass > 0.0),
                        None)
    sc0 = scenarios[0]
    m = sc0.motors
    build = RobotBuild(
        model_path=path, payload_mass=with_payload.mass if with_payload else 0.0,
        payload_offset=tuple(with_payload.offset) if with_payload else (0.0, 0.0, 0.0),
        motors=MotorOverrides(L=m.L, R=m.R, Ka=m.Ka, KN=m.KN, gear=m.gear, supply=m.supply),
        timestep=sc0.physics.timestep, motor_model=m.model)
    model = compile_build(build)
    robots = []
    for sc, setup in zip(scenarios, setups, strict=True):
        payload = (Payload(sc.robot.payload.mass, tuple(sc.robot.payload.offset))
                   if with_payload else None)
        controller = setup.controller
        if controller.stateful and any(
                other.controller is controller for other in robots):
            controller = copy.deepcopy(controller)
        robots.append(RobotSpec(
            controller=controller, pose=tuple(sc.initial_state.pose),
            velocity=tuple(sc.initial_state.velocity), duration=sc.duration,
            substeps=sc.substeps, payload=payload, wheel_friction=sc.robot.wheel_friction,
            wheel_damping=sc.robot.wheel_damping,
            wheel_frictionloss=sc.robot.wheel_frictionloss, supply=setup.supply,
            sensors=_sensors(sc),
            abort_error=sc.expect.abort_error, events=disturbances_of(sc),
            realism=realism_of(sc), current_limit=math.inf if sc.motors.current_limit is None
            else sc.motors.current_limit, hitch=tuple(sc.initial_state.hitch)))
    return model, robots


def windows_of(scenarios: Sequence[Any]) -> tuple[float, ...]:
    """0 and every ``expect.max_error`` start time: the windows the checks need."""
    return tuple(sorted({0.0, *(b.after for sc in scenarios for b in sc.expect.max_error)}))


def checks(scenario: Any, result: BatchResult, i: int) -> list[tuple[str, float, float | None]]:
    """The scenario's ``expect:`` bounds on robot i of a batch run with
    ``windows_of(...)`` among its windows: (name, bound, value), as the runner's
    ``checks_of`` gives them (value None for an empty window or a run that stopped
    early)."""
    r = result[i]
    out: list[tuple[str, float, float | None]] = []
    for b in scenario.expect.max_error:
        w = r.windows.index(float(b.after))
        value = max(r.max_e[w])
        out.append((f"max |e| for t >= {b.after:g} s", b.max,
                    None if math.isnan(value) else value))
    if scenario.expect.max_voltage is not None:
        out.append(("peak |V| asked by the law", scenario.expect.max_voltage, r.peak_V))
    if scenario.expect.max_current is not None:
        out.append(("peak |I|", scenario.expect.max_current, r.peak_I))
    if r.records and r.t_end < scenario.duration - 1e-9:
        out = [(name, bound, None) for name, bound, _ in out]
    return out
