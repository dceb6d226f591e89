"""Compile the robot for one run: the shipped MJCF edited through ``mujoco.MjSpec``.

Scenario settings (payload, wheel friction, motor parameters, supply limit, timestep)
are applied to the spec before compiling, so the compiled model is the single source of
every physical value, for the simulator and for the controller's nominal model alike.

The motors are the ``nh_mj.dcmotor`` engine plugin, or (``RobotBuild.motor_model =
"builtin"``) MuJoCo's built-in ``<dcmotor>``, generated from the plugin model by
:func:`use_builtin_motors`; the same function writes ``models/diffdrive/scene_builtin.xml``
(:func:`builtin_scene_xml`, ``tools/make_builtin_model.py``), the model for stock MuJoCo
tools and MuJoCo Warp, which cannot load C plugins.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import mujoco

from nh_mj.sim import dcmotor, robot_model

PAYLOAD_BODY = "payload"  # the scenario's payload, there from the start (controller knows)
DROP_BODY = "payload_drop"  # massless until a payload step gives it mass (controller does not)

MotorModel = Literal["plugin", "builtin"]
MOTOR_MODELS: tuple[MotorModel, ...] = ("plugin", "builtin")

# the committed built-in variant of the shipped scene (tools/make_builtin_model.py writes it)
BUILTIN_SCENE_PATH = robot_model.MODEL_DIR / "scene_builtin.xml"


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
        wheel_frictionloss: dry (Coulomb) friction of both wheel joints, MuJoCo's joint
            ``frictionloss`` (N·m at the wheel); None keeps the model's.
        motors: motor parameter overrides.
        timestep: physics timestep (s); None keeps the model's. The wheels' contact
            damping is rescaled with it (models/diffdrive/README.md: B = 1/timestep).
        motor_model: "plugin", the ``nh_mj.dcmotor`` plugin actuators of ``model_path``;
            or "builtin", the same motors (after the overrides) as MuJoCo's built-in
            ``<dcmotor>`` (:func:`use_builtin_motors`: needs Ka = KN, L > 0, no Imax).
    """

    model_path: Path = robot_model.SCENE_PATH
    payload_mass: float = 0.0
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wheel_friction: float | None = None
    wheel_damping: float | None = None
    wheel_frictionloss: float | None = None
    motors: MotorOverrides = field(default_factory=MotorOverrides)
    timestep: float | None = None
    motor_model: MotorModel = "plugin"


def build_spec(build: RobotBuild) -> mujoco.MjSpec:
    """The edited spec (not compiled): useful to save the exact MJCF of a run.

    Raises ValueError for a ``motor_model`` the model's motors cannot be (see
    :func:`use_builtin_motors`), or for "plugin" or L, R, Ka, KN overrides on a model whose
    motors are not plugins (such as scene_builtin.xml).
    """
    if build.motor_model not in MOTOR_MODELS:
        raise ValueError(f"motor_model must be one of {MOTOR_MODELS}, got {build.motor_model!r}")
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
    if build.wheel_frictionloss is not None:
        for name in robot_model.WHEELS:
            spec.joint(name).frictionloss = build.wheel_frictionloss
    overrides = {k: getattr(build.motors, k) for k in ("L", "R", "Ka", "KN")
                 if getattr(build.motors, k) is not None}
    for name in robot_model.MOTORS:
        actuator = spec.actuator(name)
        if not _is_plugin_motor(actuator) and (build.motor_model == "plugin" or overrides):
            raise ValueError(f"{build.model_path}: actuator {name!r} is not a "
                             f"{dcmotor.PLUGIN_NAME} plugin; build from the plugin model "
                             "(motor_model='builtin' converts its motors)")
        if overrides:
            actuator.plugin.config = {**dict(actuator.plugin.config),
                                      **{k: repr(float(v)) for k, v in overrides.items()}}
        if build.motors.gear is not None:
            actuator.gear = [build.motors.gear, 0, 0, 0, 0, 0]
        if build.motors.supply is not None:
            actuator.ctrlrange = [-build.motors.supply, build.motors.supply]
            actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    if build.motor_model == "builtin":
        use_builtin_motors(spec)
    return spec


def build_model(build: RobotBuild) -> tuple[mujoco.MjModel, str]:
    """Compile the robot of a run; returns the model and its MJCF text (for its log)."""
    spec = build_spec(build)
    model = spec.compile()
    return model, to_xml(spec)


def compile_build(build: RobotBuild) -> mujoco.MjModel:
    """The compiled robot alone, without writing its MJCF (a sweep's chunk needs none)."""
    return build_spec(build).compile()


def robot_xml(build: RobotBuild) -> str:
    """The MJCF text of the robot ``build`` makes (a run's log attaches it)."""
    return to_xml(build_spec(build))


def with_supply(model: mujoco.MjModel, supply: float) -> mujoco.MjModel:
    """A copy of ``model`` whose motors' ctrlrange is ±``supply`` (V), limited: the model
    :func:`build_spec` compiles with that supply override, field for field (the supply
    enters no other compiled quantity; tests/test_robot_model.py compares them)."""
    out = copy.copy(model)
    for name in robot_model.MOTORS:
        i = out.actuator(name).id
        out.actuator_ctrlrange[i] = (-supply, supply)
        out.actuator_ctrllimited[i] = 1
    return out


# ---------------------------------------------------------------- built-in <dcmotor>

def _is_plugin_motor(actuator: mujoco.MjsActuator) -> bool:
    return bool(actuator.plugin.active) and actuator.plugin.plugin_name == dcmotor.PLUGIN_NAME


# what an actuator keeps when its plugin motor is rebuilt as a built-in <dcmotor>: all but
# its type, dynamics, gain, bias, control signature and plugin (which set_to_dcmotor sets)
_KEPT = ("trntype", "target", "refsite", "slidersite", "cranklength", "gear", "lengthrange",
         "inheritrange", "damping", "armature", "ctrllimited", "ctrlrange", "forcelimited",
         "forcerange", "actlimited", "actrange", "velrange", "ffrange", "group", "nsample",
         "interp", "delay", "info")


def _motor_constants(actuator: mujoco.MjsActuator) -> tuple[float, float, float]:
    """(L, R, K) of a plugin motor, or ValueError where no built-in <dcmotor> is the same."""
    name = actuator.name or f"#{actuator.id}"
    if actuator.plugin.id < 0:
        raise ValueError(f"actuator {name!r}: a {dcmotor.PLUGIN_NAME} instance declared in "
                         "<extension> is not converted; configure it in the actuator")
    config = {key: float(value) for key, value in actuator.plugin.config.items() if value}
    unknown = set(config) - {"L", "R", "Ka", "KN", "Imax"}
    if unknown:
        raise ValueError(f"actuator {name!r}: unknown config keys {sorted(unknown)}")
    if "Imax" in config:
        raise ValueError(f"actuator {name!r}: Imax has no built-in <dcmotor> equivalent "
                         "(its saturation limits the torque, not the current state)")
    missing = {"L", "R", "Ka", "KN"} - set(config)
    if missing:
        raise ValueError(f"actuator {name!r}: config keys {sorted(missing)} are required")
    L, R, Ka, KN = (config[k] for k in ("L", "R", "Ka", "KN"))
    if not (all(math.isfinite(v) for v in (L, R, Ka, KN)) and R > 0 and KN > 0):
        raise ValueError(f"actuator {name!r}: need finite L, Ka, KN and R, KN > 0: {config}")
    if Ka != KN:
        raise ValueError(f"actuator {name!r}: the built-in <dcmotor> has one motor constant "
                         f"(back-EMF = torque constant), but Ka = {Ka:g} and KN = {KN:g}; "
                         "use the plugin motors")
    if not L > 0:
        raise ValueError(f"actuator {name!r}: the built-in <dcmotor> keeps the current as a "
                         f"state only with inductance; L must be > 0, got {L:g}")
    return L, R, KN


def use_builtin_motors(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """Replace every ``nh_mj.dcmotor`` plugin actuator of ``spec`` by MuJoCo's built-in
    ``<dcmotor>`` with the same electrical model, in place; returns ``spec``.

    Plugin config (L, R, Ka = KN = K) → ``resistance`` R, ``motorconst`` (K, K),
    ``inductance`` L; name, class, joint, gear, ctrlrange (the supply), armature and every
    other transmission and range setting stay, and so does the actuators' order. The
    built-in keeps the current in ``data.act`` (one activation, integrated exactly and
    applied at the end of the step, as the plugin does: tests/test_builtin_motor.py).

    Each motor is deleted and added again (MjSpec cannot detach an actuator's plugin
    instance: deleting the instance leaves the actuator pointing at freed memory, keeping
    it crashes the compiler), so the motors must come after every other actuator.

    Raises ValueError where the built-in cannot be the same motor: Ka ≠ KN (it has one
    constant K = √(Kt·Ke)), L = 0 (no current state: the built-in's current would be
    algebraic, not in ``data.act``), an ``Imax`` (the built-in clips the torque, not the
    current state), a plugin instance declared in ``<extension>``; or where a motor comes
    before another kind of actuator.
    """
    actuators = list(spec.actuators)
    first = next((i for i, a in enumerate(actuators) if _is_plugin_motor(a)), len(actuators))
    motors = actuators[first:]
    if not all(_is_plugin_motor(a) for a in motors):
        raise ValueError(f"the {dcmotor.PLUGIN_NAME} actuators must come after every other "
                         "actuator to be converted")
    rebuilt = []
    for old in motors:
        L, R, K = _motor_constants(old)
        kept = {key: getattr(old, key) for key in _KEPT}
        kept["userdata"] = list(old.userdata)
        rebuilt.append((old.name, old.classname.name, kept, (L, R, K)))
    for old in motors:
        spec.delete(old)  # and its implicit plugin instance
    for name, classname, kept, (L, R, K) in rebuilt:
        actuator = spec.add_actuator(default=spec.find_default(classname), name=name)
        for key, value in kept.items():
            setattr(actuator, key, value)
        actuator.set_to_dcmotor(motorconst=[K, K], resistance=R, inductance=[L, 0.0])
    return spec


# <extension><plugin plugin="nh_mj.dcmotor"/></extension>, which MjSpec keeps after the last
# plugin actuator is gone (it has no call to deactivate a plugin; the compiler ignores it)
_ACTIVATION = re.compile(r'\n *<plugin plugin="' + re.escape(dcmotor.PLUGIN_NAME) + r'"/>')
_EMPTY_EXTENSION = re.compile(r"\n\n *<extension>\s*</extension>\n")


def to_xml(spec: mujoco.MjSpec) -> str:
    """``spec.to_xml()``, less the activation of ``nh_mj.dcmotor`` when no actuator uses it,
    so that a model without plugin motors opens where the plugin is not installed."""
    xml = spec.to_xml()
    if not any(_is_plugin_motor(a) for a in spec.actuators):
        xml = _EMPTY_EXTENSION.sub("\n", _ACTIVATION.sub("", xml), count=1)
    return xml


BUILTIN_HEADER = """\
The diffdrive robot with MuJoCo's built-in dcmotor actuators: GENERATED from scene.xml and
  diffdrive.xml by tools/make_builtin_model.py (nh_mj.sim.build.use_builtin_motors); do not
  edit, regenerate (tests/test_builtin_motor.py checks it is up to date). Opens without
  nh-mj, in stock MuJoCo and its viewer, and in MuJoCo Warp (which cannot load C plugins).
  Each motor: ctrl = terminal voltage V (V), ctrlrange = supply; dyntype/gaintype/biastype
  dcmotor with dynprm = L/R (s), gainprm = (R (Ohm), K (N m/A = V s/rad)); the current I (A)
  is data.act. Every other value, and its source, is in README.md beside this file."""


def builtin_scene_xml(scene: Path = robot_model.SCENE_PATH) -> str:
    """The MJCF text of ``scene`` with built-in ``<dcmotor>`` motors, one file (includes
    inlined), which needs no plugin: what ``models/diffdrive/scene_builtin.xml`` holds."""
    spec = mujoco.MjSpec.from_file(str(scene))
    use_builtin_motors(spec)
    spec.modelname = f"{spec.modelname} (built-in dcmotor)"
    spec.comment = BUILTIN_HEADER
    xml = to_xml(spec)
    if dcmotor.PLUGIN_NAME in xml:
        raise ValueError(f"{scene}: {dcmotor.PLUGIN_NAME} still referenced after conversion")
    return xml
