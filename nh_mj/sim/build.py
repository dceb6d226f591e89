"""Compile the robot for one run: the shipped MJCF edited through ``mujoco.MjSpec``.

Scenario settings (payload, wheel friction, motor parameters, supply limit, timestep)
are applied to the spec before compiling, so the compiled model is the single source of
every physical value, for the simulator and for the controller's nominal model alike.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import mujoco

from nh_mj.sim import robot_model

PAYLOAD_BODY = "payload"  # the scenario's payload, there from the start (controller knows)
DROP_BODY = "payload_drop"  # massless until a payload step gives it mass (controller does not)


@dataclass(frozen=True)
class MotorOverrides:
    """Values replacing both motors' MJCF settings; None keeps the model's value.

    L (H), R (Ω), Ka (V·s/rad), KN (N·m/A), gear (−), supply (V, the ctrlrange bound).
    """

    L: float | None = None
    R: float | None = None
    Ka: float | None = None
    KN: float | None = None
    gear: float | None = None
    supply: float | None = None


@dataclass(frozen=True)
class RobotBuild:
    """How to build the robot of a run.

    Attributes:
        model_path: the MJCF scene to start from.
        payload_mass: mass fixed to the chassis from the start (kg); the controller's
            nominal model includes it (it is in the compiled model).
        payload_offset: its position in the chassis frame, from O (m).
        wheel_friction: sliding friction of both wheels; None keeps the model's.
        wheel_damping: viscous damping of both wheel joints (N·m·s/rad); None keeps the
            model's.
        motors: motor parameter overrides.
        timestep: physics timestep (s); None keeps the model's. The wheels' contact
            damping is rescaled with it (models/diffdrive/README.md: B = 1/timestep).
    """

    model_path: Path = robot_model.SCENE_PATH
    payload_mass: float = 0.0
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wheel_friction: float | None = None
    wheel_damping: float | None = None
    motors: MotorOverrides = field(default_factory=MotorOverrides)
    timestep: float | None = None


def build_spec(build: RobotBuild) -> mujoco.MjSpec:
    """The edited spec (not compiled): useful to save the exact MJCF of a run."""
    spec = mujoco.MjSpec.from_file(str(build.model_path))
    if build.timestep is not None:
        scale = spec.option.timestep / build.timestep
        spec.option.timestep = build.timestep
        for name in robot_model.WHEEL_GEOMS:
            geom = spec.geom(name)
            if geom.solref[1] < 0.0:  # direct form (−stiffness, −damping): keep B·dt fixed
                geom.solref = [geom.solref[0], geom.solref[1] * scale]
    chassis = spec.body(robot_model.CHASSIS)
    if build.payload_mass > 0.0:
        payload = chassis.add_body(name=PAYLOAD_BODY, pos=list(build.payload_offset))
        payload.mass = build.payload_mass
        payload.inertia = [1e-6 * build.payload_mass] * 3  # a point-like mass
    chassis.add_body(name=DROP_BODY).mass = 0.0  # placed and given mass at run time
    if build.wheel_friction is not None:
        for name in robot_model.WHEEL_GEOMS:
            geom = spec.geom(name)
            geom.friction = [build.wheel_friction, *list(geom.friction)[1:]]
    if build.wheel_damping is not None:
        for name in robot_model.WHEELS:
            spec.joint(name).damping = [build.wheel_damping, 0.0, 0.0]
    overrides = {k: getattr(build.motors, k) for k in ("L", "R", "Ka", "KN")
                 if getattr(build.motors, k) is not None}
    for name in robot_model.MOTORS:
        actuator = spec.actuator(name)
        if overrides:
            actuator.plugin.config = {**dict(actuator.plugin.config),
                                      **{k: repr(float(v)) for k, v in overrides.items()}}
        if build.motors.gear is not None:
            actuator.gear = [build.motors.gear, 0, 0, 0, 0, 0]
        if build.motors.supply is not None:
            actuator.ctrlrange = [-build.motors.supply, build.motors.supply]
            actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    return spec


def build_model(build: RobotBuild) -> tuple[mujoco.MjModel, str]:
    """Compile the robot of a run; returns the model and its MJCF text."""
    spec = build_spec(build)
    model = spec.compile()
    return model, spec.to_xml()
