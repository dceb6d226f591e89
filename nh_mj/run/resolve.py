"""Scenario → Setup: the compiled robot, the true and nominal parameters, the reference
and the controller, with one-line errors for what only these can tell (no stepping)."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from nh_mj.core.controllers import controller_class
from nh_mj.core.controllers.base import Controller, ControllerConfigError, ControllerContext
from nh_mj.core.feasibility import (
    describe,
    excesses,
    reference_demand,
    sample_times,
    train_demand,
)
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Reference
from nh_mj.core.trailer_dynamics import TrailerParams
from nh_mj.core.trailer_plant import TrailerPlant
from nh_mj.core.trailer_reference import TrainReference
from nh_mj.io.assumption import checked_band
from nh_mj.io.lmi_cache import cached_design
from nh_mj.io.reference_specs import curve_of
from nh_mj.io.scenario import Render, Scenario, ScenarioError
from nh_mj.sim import robot_model
from nh_mj.sim.build import MotorOverrides, RobotBuild, compile_build, robot_xml, with_supply
from nh_mj.sim.render import RenderSettings, RenderSetupError, check_settings

MODELS_DIR = robot_model.MODEL_DIR.parent  # models/ of the checkout, or of the installed package


@dataclass(frozen=True)
class Setup:
    """Everything a run is made of, resolved from a Scenario.

    ``kind`` is the law that runs (the scenario's, or another for ``nh-mj compare``);
    ``build`` what the model was built from; ``supply`` the driver's voltage limit (V) of
    the compiled model; ``trailers`` the trailers it tows (true parameters, from the
    tractor back; empty for none).
    """

    scenario: Scenario
    kind: str
    model: mujoco.MjModel
    build: RobotBuild
    true_params: PlantParams
    controller_params: PlantParams
    reference: Reference
    controller: Controller
    supply: float
    trailers: tuple[TrailerParams, ...] = ()

    @functools.cached_property
    def mjcf(self) -> str:
        """The MJCF text of the compiled robot (its log's attachment), written on demand:
        a sweep never needs it."""
        return robot_xml(self.build)


def model_path_of(scenario: Scenario) -> Path:
    """The MJCF scene of a scenario: a model folder name under models/ (its scene.xml), a
    file of one (``diffdrive_trailer/scene_trailer2.xml``), or a path."""
    name = scenario.robot.model
    shipped = MODELS_DIR / name
    if shipped.is_dir():
        return shipped / "scene.xml"
    return shipped if shipped.is_file() else Path(name)


def _known_models() -> str:
    return ", ".join(sorted(d.name for d in MODELS_DIR.iterdir() if (d / "scene.xml").is_file()))


def render_settings_of(render: Render) -> RenderSettings:
    """The renderer's parameters of a scenario's ``render:`` section."""
    return RenderSettings(camera=render.camera, width=render.width, height=render.height,
                          shadows=render.shadows)


def _compile(scenario: Scenario, file: str
             ) -> tuple[mujoco.MjModel, RobotBuild, PlantParams, tuple[TrailerParams, ...]]:
    path = model_path_of(scenario)
    if not path.is_file():
        raise ScenarioError(file, "robot.model", f"no model folder {scenario.robot.model!r} "
                            f"under models/ and no file {path}; known models: {_known_models()}")
    m = scenario.motors
    build = RobotBuild(
        model_path=path, payload_mass=scenario.robot.payload.mass,
        payload_offset=scenario.robot.payload.offset,
        wheel_friction=scenario.robot.wheel_friction,
        wheel_damping=scenario.robot.wheel_damping,
        wheel_frictionloss=scenario.robot.wheel_frictionloss,
        motors=MotorOverrides(L=m.L, R=m.R, Ka=m.Ka, KN=m.KN, gear=m.gear, supply=m.supply),
        timestep=scenario.physics.timestep, motor_model=m.model)
    try:
        # the supply is no physics: one compile serves every supply (a sweep over it)
        model, params, trailers = _compiled(dataclasses.replace(
            build, motors=dataclasses.replace(build.motors, supply=None)))
    except ValueError as exc:
        problem = str(exc).strip().splitlines()[0]
        if m.model == "builtin" and "built-in" in problem:
            raise ScenarioError(file, "motors.model", f"builtin: {problem}") from None
        raise ScenarioError(file, "robot.model", f"{path} does not compile: {problem}") from None
    if m.supply is not None:
        model = with_supply(model, m.supply)
    return model, build, params, trailers


@functools.lru_cache(maxsize=32)
def _compiled(build: RobotBuild
              ) -> tuple[mujoco.MjModel, PlantParams, tuple[TrailerParams, ...]]:
    """One compiled model per distinct physics, shared by every Setup that has it (a sweep
    of 1000 model mismatches or supplies compiles one; a run steps a copy of it, never
    this one)."""
    model = compile_build(build)
    return model, robot_model.plant_params(model), robot_model.trailer_params(model)


def _config_error(exc: ControllerConfigError, kind: str, file: str) -> ScenarioError:
    key = exc.scenario_key or (f"controller.{kind}.{exc.option}" if exc.option
                               else f"controller.{kind}")
    return ScenarioError(file, key, exc.problem)


def build_controller(scenario: Scenario, kind: str, params: PlantParams, supply: float,
                     file: str, trailers: tuple[TrailerParams, ...] = ()
                     ) -> tuple[Controller, Reference, Any]:
    """Law ``kind`` with the scenario's options for its model ``params``, ``trailers``
    and ``supply`` (V), and the reference it tracks; ScenarioError (one line) if it
    cannot be built."""
    cls = controller_class(kind)
    options = scenario.controller.options_of(kind)
    curve = curve_of(scenario.reference)
    reference = Reference(curve=curve, band=checked_band(curve, kind, options, file))
    limit = scenario.motors.current_limit
    context = ControllerContext(plant=params, reference=reference,
                                rate=scenario.controller.rate, supply=supply,
                                current_limit=math.inf if limit is None else limit,
                                design=cached_design, trailers=trailers)
    try:
        return cls(context, options), reference, options
    except ControllerConfigError as exc:
        raise _config_error(exc, kind, file) from None


def resolve(scenario: Scenario, file: str = "scenario", kind: str | None = None) -> Setup:
    """Build the robot and the controller of a scenario (no stepping); ``kind`` runs
    another registered law than the scenario's ``controller.kind`` on the same scenario.

    Raises ScenarioError, one line naming ``file`` and the key, for what only the compiled
    model, the law's construction (a gain above a sampling bound, an infeasible LMI) or
    the renderer can tell.
    """
    kind = scenario.controller.kind if kind is None else kind
    model, build, true_params, trailers = _compile(scenario, file)
    _check_train(scenario, trailers, file)
    mismatch = scenario.controller.model_mismatch.model_dump()
    controller_params = true_params.scaled(**{k: v for k, v in mismatch.items() if v != 1.0})
    supply = float(np.min(model.actuator_ctrlrange[:, 1]))
    for i, element in enumerate(scenario.realism):
        if element.kind == "battery" and element.v_full > supply:
            raise ScenarioError(file, f"realism[{i}].v_full", f"{element.v_full:g} V is above the "
                                f"supply, {supply:g} V (the motors' ctrlrange, which bounds "
                                "what reaches them); set motors.supply to at least it")
    controller, reference, options = build_controller(scenario, kind, controller_params,
                                                      supply, file, trailers)
    try:
        controller.check_plant(options, true_params, scenario.controller.rate)
    except ControllerConfigError as exc:
        raise _config_error(exc, kind, file) from None
    if scenario.render.enabled and scenario.plant == "mujoco":
        try:
            check_settings(model, render_settings_of(scenario.render))
        except RenderSetupError as exc:
            key, _, problem = str(exc).partition(": ")
            raise ScenarioError(file, f"render.{key}", problem) from None
    if controller.trailers:
        _check_domain(scenario, controller, file)
    return Setup(scenario=scenario, kind=kind, model=model, build=build,
                 true_params=true_params, controller_params=controller_params,
                 reference=reference, controller=controller, supply=supply,
                 trailers=trailers)


def _check_train(scenario: Scenario, trailers: tuple[TrailerParams, ...], file: str) -> None:
    """ScenarioError for an initial hitch list that does not fit the model's trailers, or
    what the ideal plant of a train does not model."""
    hitch = scenario.initial_state.hitch
    if hitch and len(hitch) != len(trailers):
        raise ScenarioError(file, "initial_state.hitch", f"{len(hitch)} hitch angle(s) for a "
                            f"robot towing {len(trailers)} trailer(s) ({scenario.robot.model}); "
                            f"give {len(trailers)} or none")
    if trailers and scenario.plant == "ideal" and not scenario.controller.perfect_state:
        raise ScenarioError(file, "controller.perfect_state", "the ideal plant of a robot "
                            "towing trailers measures the true state; use plant: mujoco for "
                            "sensor noise")


def _check_domain(scenario: Scenario, controller: Controller, file: str) -> None:
    """ScenarioError if the initial state of the train is on or beyond the singular set of
    its chained form (the law could not start)."""
    train = controller.law.train
    q0 = initial_train_state(scenario, controller.trailers)
    try:
        train.singular_margin(q0)
    except ValueError as exc:
        raise ScenarioError(file, "initial_state", f"{exc} (θ = 0 faces +y; turn the "
                            "initial heading or the hitch angles towards +y)") from None


def initial_train_state(scenario: Scenario, k: int) -> tuple[float, ...]:
    """q0 = (x0, y0, θ0, θ1, ..., θk) of a scenario (m, m, rad): the tractor's pose, then
    θ_i = θ_(i−1) − φ_i with φ the initial hitch angles (0 where none are given)."""
    x, y, th = scenario.initial_state.pose
    hitch = scenario.initial_state.hitch or (0.0,) * k
    thetas = [th]
    for phi in hitch:
        thetas.append(thetas[-1] - phi)
    return (x, y, *thetas)


def reference_warning(scenario: Scenario, file: str = "scenario",
                      setup: Setup | None = None) -> str | None:
    """One line (naming ``file`` and ``reference``) if the reference asks the true robot
    for more than its supply or its driver's current limit (``motors.current_limit``)
    can give, over the run's duration, whatever the law (nh_mj.core.feasibility); None
    when it can be driven. ``setup``: an already resolved one (else the model is
    compiled here; ScenarioError if it does not). A robot towing trailers along its
    train's reference is asked for the train's motion (its trailers' inertia included);
    along another reference, the check knows the tractor alone (docs/trailer.md)."""
    if setup is None:
        model, _, true_params, trailers = _compile(scenario, file)
        supply = float(np.min(model.actuator_ctrlrange[:, 1]))
    else:
        true_params, supply, trailers = setup.true_params, setup.supply, setup.trailers
    curve = curve_of(scenario.reference)
    if trailers and isinstance(curve, TrainReference) and len(trailers) == curve.train.k:
        d = train_demand(curve.sample, curve.state, sample_times(scenario.duration),
                         TrailerPlant(true_params, trailers))
    else:
        d = reference_demand(curve.sample, scenario.duration, true_params)
    limit = scenario.motors.current_limit
    found = excesses(d, supply, math.inf if limit is None else limit)
    return f"{file}: reference: {describe(d, found)}" if found else None
