"""The closed loop of one scenario: the law on the ideal plant, or on the MuJoCo robot
through dm_control (the law as the policy), calling back at every control step."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from nh_mj.core.drive_train import DriveConstants
from nh_mj.core.plant import DivergenceError, IdealPlant, initial_state, simulate
from nh_mj.core.pose_estimate import Odometry
from nh_mj.core.realism import ELEMENTS, RealismElement, realism_record, realism_signals
from nh_mj.core.robot_io import Sensing, stop_reasons
from nh_mj.core.signals import true_error
from nh_mj.core.trailer_plant import TrailerPlant
from nh_mj.core.trailer_plant import initial_state as initial_train
from nh_mj.core.trailer_plant import simulate as simulate_train
from nh_mj.io.options_schema import to_dataclass
from nh_mj.io.scenario import Scenario, load_scenario, scenario_path
from nh_mj.run.resolve import Setup, initial_train_state, resolve
from nh_mj.sim.disturbances import DISTURBANCES, Disturbance
from nh_mj.sim.policy import ControllerPolicy
from nh_mj.sim.task import (
    DiffDrivePhysics,
    Environment,
    PhysicsError,
    Sensors,
    TrackingTask,
    make_environment,
)


def disturbances_of(scenario: Scenario) -> tuple[Disturbance, ...]:
    """The scenario's disturbances as the kernel's events."""
    return tuple(to_dataclass(DISTURBANCES[d.kind], d)
                 for d in scenario.disturbances)


def realism_of(scenario: Scenario) -> tuple[RealismElement, ...]:
    """The scenario's realism elements (its ``realism:`` list) as their classes."""
    return tuple(to_dataclass(ELEMENTS[e.kind], e) for e in scenario.realism)


def period_of(scenario: Scenario) -> float:
    """The control period (s), as the batch computes it: substeps × timestep."""
    return scenario.substeps * scenario.physics.timestep


def drive_constants_of(setup: Setup) -> DriveConstants:
    """What the drive train needs of one robot: the supply, the driver's current limit
    (``motors.current_limit``), the true motors' R, L, Ka and the control period."""
    motors = setup.true_params.motors
    limit = setup.scenario.motors.current_limit

    def col(name: str) -> np.ndarray:
        return np.array([[getattr(m, name)] for m in motors])

    return DriveConstants(supply=np.array([setup.supply]),
                          current_limit=np.array([math.inf if limit is None else limit]),
                          R=col("R"), L=col("L"), Ka=col("Ka"),
                          period=np.array([period_of(setup.scenario)]))


def sensors_of(scenario: Scenario) -> Sensors:
    """What the controller measures in a scenario: the true state, or sensors with noise."""
    n = scenario.sensor_noise
    if n is None:
        return Sensors(perfect_state=scenario.controller.perfect_state)
    return Sensors(perfect_state=scenario.controller.perfect_state, seed=n.seed,
                   pose_std=n.pose, velocity_std=n.velocity, current_std=n.current,
                   motor_speed_std=n.motor_speed)


def make_environment_and_policy(setup: Setup, on_step: Callable[[Any], None] | None = None
                                ) -> tuple[Environment, ControllerPolicy]:
    """The scenario's dm_control Environment on the MuJoCo robot, and the controller as
    its policy (``on_step`` receives every step's record)."""
    sc = setup.scenario
    task = TrackingTask(reference=setup.reference, initial_pose=sc.initial_state.pose,
                        initial_velocity=sc.initial_state.velocity,
                        initial_hitch=sc.initial_state.hitch, sensors=sensors_of(sc),
                        events=disturbances_of(sc), realism=realism_of(sc),
                        drive_constants=drive_constants_of(setup),
                        control_period=period_of(sc))
    env = make_environment(setup.model, task, sc.duration, sc.substeps)
    return env, ControllerPolicy(setup.controller, on_step=on_step)


def load(scenario: str | Path) -> tuple[Environment, ControllerPolicy]:
    """dm_control-style entry point: a shipped scenario's name or a YAML path →
    (Environment, policy). ScenarioError for a bad file."""
    path = scenario_path(scenario)
    return make_environment_and_policy(resolve(load_scenario(path)[0], str(path)))


def pose_seen_of(scenario: Scenario) -> bool:
    """Whether the scenario's law may see a pose other than the truth (measured with
    noise, or estimated)."""
    return (not scenario.controller.perfect_state
            or any(isinstance(e, Odometry) for e in realism_of(scenario)))


def realism_record_of(scenario: Scenario) -> type | None:
    """The record type of the scenario's ``/realism`` signals (the pose the law saw, the
    elements' signals), None if it has none (MuJoCo plant only)."""
    if scenario.plant == "ideal":
        return None
    signals = realism_signals(realism_of(scenario), pose_seen_of(scenario))
    return realism_record(signals) if signals else None


class _Sent(NamedTuple):
    V: tuple[float, float]  # what the law sends (V), the input of the train's plant


class _TrainLaw:
    """A law on the ideal plant of the robot towing trailers: it is given the train's
    state q = (x0, y0, θ0, θ1, ..., θk) if it is a law of the train, the tractor's pose
    otherwise; each record goes to ``on_step``, and what the law sends (V_applied, the
    supply's clip included) to the plant."""

    def __init__(self, controller: Any, on_step: Callable[[Any], None]) -> None:
        self.controller, self.on_step = controller, on_step
        self.size = 3 + controller.trailers

    def step(self, t: float, q: np.ndarray, nu: np.ndarray, current: np.ndarray,
             omega: np.ndarray) -> _Sent:
        record = self.controller.step(t, tuple(q[:self.size].tolist()), tuple(nu.tolist()),
                                      tuple(current.tolist()), tuple(omega.tolist()))
        self.on_step(record)
        return _Sent(record.V_applied)


def run_closed_loop(setup: Setup, on_step: Callable[[Any], None],
                    on_physics: Callable[[DiffDrivePhysics], None] | None = None,
                    on_realism: Callable[[Any], None] | None = None) -> None:
    """Run the scenario's closed loop, calling ``on_step`` with every step's record.

    The record's pose q and error e are the truth's; where the law saw another pose
    (sensor noise, an estimate), ``on_realism`` (MuJoCo plant only) receives, before each
    record, the step's :func:`realism_record_of` record: what the law saw and the realism
    elements' signals. ``on_physics`` (MuJoCo plant only) receives the physics after the
    reset and after every control step, before that step's record goes to ``on_step``:
    the place to render. Raises DivergenceError when the simulation becomes invalid (NaN,
    a MuJoCo warning) or a true tracking error exceeds ``expect.abort_error``.
    """
    sc = setup.scenario
    limit = float(sc.expect.abort_error)
    bound = np.array([limit])  # stop_reasons' columns

    def guarded(step: Any) -> None:  # the kernel's stop rules, after the step's record
        on_step(step)
        e0, e1, e2 = step.e
        worst = max(abs(e0), abs(e1), abs(e2))
        if worst <= limit and math.isfinite(sum(step.V) + sum(step.V_applied) + sum(
                step.q) + sum(step.I) + sum(step.omega)):
            return  # nothing stop_reasons could flag: spare it the arrays of one robot
        e = np.array(step.e)[:, None]
        V = np.array(step.V)[:, None], np.array(step.V_applied)[:, None]  # ask, sent
        state = np.array([*step.q, *step.I, *step.omega])[:, None]
        stops = stop_reasons(step.t, np.abs(e).max(axis=0), bound, V, state)
        if stops:
            why = setup.controller.problem
            raise DivergenceError(stops[0][1] + (f": {why}" if why else ""))

    if sc.plant == "ideal" and setup.trailers:
        plant = TrailerPlant(setup.true_params, setup.trailers, supply=setup.supply)
        q0 = initial_train_state(sc, len(setup.trailers))
        simulate_train(plant, _TrainLaw(setup.controller, guarded),
                       initial_train(q0, sc.initial_state.velocity), sc.duration,
                       control_rate=sc.controller.rate)
        return
    if sc.plant == "ideal":
        plant = IdealPlant(setup.true_params, supply=setup.supply)
        s0 = initial_state(sc.initial_state.pose, sc.initial_state.velocity)
        simulate(plant, setup.controller, s0, sc.duration, control_rate=sc.controller.rate,
                 on_step=guarded, sensing=Sensing([sensors_of(sc)], plant.encoder_velocity))
        return
    env, policy = make_environment_and_policy(setup)
    after = on_physics if on_physics is not None else (lambda _physics: None)
    time_step = env.reset()
    policy.reset()
    task = env.task
    pose_seen = task.pose_seen
    record = realism_record_of(sc) if on_realism is not None else None

    def control() -> tuple[float, float]:
        """The law's step on the observation; its record, with what reached the motors
        (the drive train's output, clipped to the supply) as V_applied and the true pose
        and error, to ``guarded``."""
        step = policy.evaluate(time_step)
        applied = task.actuate(env.physics, step.V_applied)
        changes: dict[str, Any] = {}
        if applied != step.V_applied:  # a drive train acted (else: the same numbers)
            changes["V_applied"] = applied
        if pose_seen:  # the law's error is of the pose it saw: the record keeps the truth
            q, seen = task.seen()
            e = true_error(np.array(step.e)[:, None], q, seen)
            changes.update(q=tuple(q[:, 0].tolist()), e=tuple(e[:, 0].tolist()))
        if changes:
            step = dataclasses.replace(step, **changes)
        if record is not None:
            values = task.realism_values()
            on_realism(record(t=step.t, **{s.name: tuple(values[s.name].ravel().tolist())
                                           for s in record.SIGNALS[1:]}))
        guarded(step)
        return applied

    try:
        after(env.physics)
        while not time_step.last():
            time_step = env.step(control())
            after(env.physics)
        control()  # the record at t = duration
    except PhysicsError as exc:
        t = env.physics.data.time
        raise DivergenceError(f"MuJoCo reports an invalid state at t = {t:.3f} s "
                              f"({exc}); lower physics.timestep or the gains") from None
