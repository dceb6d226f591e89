"""The shipped MJCF robot: loading it, its nominal plant parameters, and reading its state.

Frames and conventions (the paper's, see ``models/diffdrive/diffdrive.xml``): the world
frame has z up; q = (x, y, θ) is the pose of O, the midpoint of the wheel axle and origin
of the chassis body; the robot's forward direction is its local +y axis, world
(−sin θ, cos θ); wheel 1 is at local x = +E, wheel 2 at x = −E; a positive wheel joint
velocity rolls the robot forward. v = (v1, v2) = (forward speed of O in m/s, yaw rate in
rad/s). SI units throughout.

Everything here reads the compiled ``mujoco.MjModel`` / ``mujoco.MjData``; no physical value
is typed a second time.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np

from nh_mj.core.params import MotorParams, PlantParams, RobotParams
from nh_mj.core.trailer_dynamics import TrailerParams
from nh_mj.sim import dcmotor

# importing the simulator guarantees the plugin is registered, entry point or not
dcmotor.load()

# models/ of the repository (checkout, editable install), or the copy a regular install
# ships inside the package (see setup.py)
_PACKAGE = Path(__file__).resolve().parents[1]
MODEL_DIR = next((d for d in (_PACKAGE.parent / "models" / "diffdrive",
                              _PACKAGE / "models" / "diffdrive") if d.is_dir()),
                 _PACKAGE.parent / "models" / "diffdrive")
SCENE_PATH = MODEL_DIR / "scene.xml"

CHASSIS = "chassis"
WHEELS = ("wheel1", "wheel2")  # body names, and the names of their hinge joints
WHEEL_GEOMS = ("wheel1_collision", "wheel2_collision")
MOTORS = ("motor1", "motor2")  # actuator names; motor i drives wheel i
# towed trailers (models/diffdrive_trailer): body trailer{i} hitched by the hinge hitch{i}
# at the axle midpoint of the unit ahead, wheels trailer{i}_wheel_{right,left}
TRAILER = "trailer{}"
HITCH = "hitch{}"
TRAILER_WHEELS = ("trailer{}_wheel_right", "trailer{}_wheel_left")  # at local x = +Et, −Et

# tolerance on the model's geometry conventions (m, or relative for inertias)
_GEOMETRY_TOL = 1e-9


def load_model(path: str | Path = SCENE_PATH) -> mujoco.MjModel:
    """Compile an MJCF file (default: the shipped scene) into an ``MjModel``."""
    return mujoco.MjModel.from_xml_path(str(path))


def _id(model: mujoco.MjModel, obj: mujoco.mjtObj, name: str) -> int:
    index = mujoco.mj_name2id(model, obj, name)
    if index < 0:
        raise ValueError(f"the model has no {obj.name.removeprefix('mjOBJ_').lower()} {name!r}")
    return index


def _world_inertia(model: mujoco.MjModel, data: mujoco.MjData, body: int) -> np.ndarray:
    """Rotational inertia (kg·m², world axes, about the body's CoM) from ``data.ximat``."""
    rot = data.ximat[body].reshape(3, 3)
    return rot @ np.diag(model.body_inertia[body]) @ rot.T


def wheel_spin_inertia(model: mujoco.MjModel, wheel: int) -> float:
    """Jw (kg·m²) of wheel index 0 or 1: everything that spins with the wheel joint.

    The wheel body's inertia about its hinge axis, plus the joint's armature, plus the
    armature of every actuator on that joint reflected by gear² (the motor rotor).
    """
    body = _id(model, mujoco.mjtObj.mjOBJ_BODY, WHEELS[wheel])
    joint = _id(model, mujoco.mjtObj.mjOBJ_JOINT, WHEELS[wheel])
    iquat = model.body_iquat[body]
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, iquat)
    rot = rot.reshape(3, 3)
    axis = model.jnt_axis[joint]  # in the wheel body frame
    spin = float(axis @ rot @ np.diag(model.body_inertia[body]) @ rot.T @ axis)
    dof = model.jnt_dofadr[joint]
    on_joint = (model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT) & (
        model.actuator_trnid[:, 0] == joint)
    rotor = float(np.sum(model.actuator_armature[on_joint]
                         * model.actuator_gear[on_joint, 0] ** 2))
    return spin + float(model.dof_armature[dof]) + rotor


def wheel_radius(model: mujoco.MjModel) -> float:
    """P (m): rolling radius of the wheels' collision geoms (cylinder or ellipsoid)."""
    radii = []
    for name in WHEEL_GEOMS:
        geom = _id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
        size = model.geom_size[geom]
        if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CYLINDER:
            radii.append(float(size[0]))
        elif model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            if abs(size[1] - size[2]) > _GEOMETRY_TOL:
                raise ValueError(f"{name}: ellipsoid is not round in its rolling plane: {size}")
            radii.append(float(size[1]))
        else:
            raise ValueError(f"{name}: wheel geom must be a cylinder or an ellipsoid")
    if abs(radii[0] - radii[1]) > _GEOMETRY_TOL:
        raise ValueError(f"the two wheels differ in radius: {radii}")
    return radii[0]


def half_axle(model: mujoco.MjModel) -> float:
    """E (m): distance from O to each wheel centre, along the chassis x axis.

    Raises ValueError unless wheel 1 is at (+E, 0, 0) and wheel 2 at (−E, 0, 0) in the
    chassis frame, the paper's geometry.
    """
    chassis = _id(model, mujoco.mjtObj.mjOBJ_BODY, CHASSIS)
    positions = []
    for name in WHEELS:
        body = _id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if model.body_parentid[body] != chassis:
            raise ValueError(f"wheel body {name!r} must be a child of {CHASSIS!r}")
        positions.append(model.body_pos[body].copy())
    E = float(positions[0][0])
    expected = np.array([[E, 0.0, 0.0], [-E, 0.0, 0.0]])
    if not E > 0 or np.max(np.abs(np.array(positions) - expected)) > _GEOMETRY_TOL:
        raise ValueError(f"wheels must sit at (+E, 0, 0) and (-E, 0, 0): {positions}")
    return E


def motor_params(model: mujoco.MjModel, motor: int) -> MotorParams:
    """MotorParams of motor index 0 or 1, from its plugin config (or its built-in
    ``<dcmotor>`` parameters, :func:`builtin_motor_params`) and its actuator's gear."""
    actuator = _id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, MOTORS[motor])
    gear = float(model.actuator_gear[actuator, 0])
    if model.actuator_plugin[actuator] < 0:
        L, R, K = builtin_motor_params(model, actuator)
        return MotorParams(L=L, R=R, Ka=K, KN=K, gear=gear)
    cfg = dcmotor.config(model, actuator)
    return MotorParams(L=cfg["L"], R=cfg["R"], Ka=cfg["Ka"], KN=cfg["KN"], gear=gear)


def builtin_motor_params(model: mujoco.MjModel, actuator: int) -> tuple[float, float, float]:
    """(L, R, K) of a built-in ``<dcmotor>`` (an actuator id) with inductance and nothing else.

    MuJoCo compiles it to dynprm = (te = L/R, ...), gainprm = (R, K, ...), biasprm = 0, with
    K = √(Kt·Ke) of ``motorconst`` (back-EMF and torque constant alike). L = te·R, rounded to
    15 significant digits: te is the quotient L/R rounded to a double, and te·R misses the
    authored L by one ulp about one time in ten; 15 digits recover it, so that plant_params
    of the built-in variant equals the plugin's (tests/test_builtin_motor.py).

    Raises ValueError unless the actuator is a voltage-input ``<dcmotor>`` whose only
    optional feature is the inductance (no thermal model, cogging, LuGre friction, current
    rate limit or controller): the motor of the controller's model (48).
    """
    name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
    kind = (int(model.actuator_dyntype[actuator]), int(model.actuator_gaintype[actuator]),
            int(model.actuator_biastype[actuator]))
    if kind != (int(mujoco.mjtDyn.mjDYN_DCMOTOR), int(mujoco.mjtGain.mjGAIN_DCMOTOR),
                int(mujoco.mjtBias.mjBIAS_DCMOTOR)):
        raise ValueError(f"actuator {name!r} is neither a {dcmotor.PLUGIN_NAME} plugin nor a "
                         "built-in <dcmotor>")
    dyn, gain = model.actuator_dynprm[actuator], model.actuator_gainprm[actuator]
    te, R, K = float(dyn[0]), float(gain[0]), float(gain[1])
    if (int(model.actuator_ctrlspec[actuator]) != int(mujoco.mjtCtrlInput.mjINPUT_VOLTAGE)
            or np.any(dyn[1:]) or np.any(gain[2:]) or np.any(model.actuator_biasprm[actuator])
            or model.actuator_actnum[actuator] != 1 or not te > 0):
        raise ValueError(f"actuator {name!r}: a built-in <dcmotor> must have voltage input, "
                         "inductance, and no thermal, cogging, lugre, current rate or "
                         "controller settings")
    return float(f"{te * R:.15g}"), R, K


def _reference_pose(model: mujoco.MjModel) -> tuple[mujoco.MjData, int]:
    """Kinematics with the chassis level at the origin, heading 0; returns (data, chassis id)."""
    chassis = _id(model, mujoco.mjtObj.mjOBJ_BODY, CHASSIS)
    data = mujoco.MjData(model)
    qadr, _ = _root_address(model)
    data.qpos[qadr:qadr + 7] = [0, 0, 0, 1, 0, 0, 0]
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return data, chassis


def com_offset(model: mujoco.MjModel) -> np.ndarray:
    """Centre of mass of the robot (the tractor, without any trailer) relative to O, in
    the chassis frame (m).

    Zero for the shipped model. The paper's reduced model has no Coriolis terms, which holds
    only when this is zero: a nonzero offset (e.g. an off-centre payload) is a model error.
    """
    data, chassis = _reference_pose(model)
    bodies = tractor_bodies(model)
    mass = model.body_mass[bodies]
    com = (mass[:, None] * data.xipos[bodies]).sum(axis=0) / mass.sum()
    return com - data.xpos[chassis]


def robot_params(model: mujoco.MjModel) -> RobotParams:
    """RobotParams (effective m, I0 about O, P, E) of the compiled model.

    m = total mass + 2 Jw/P², I0 = total yaw inertia about O + 2 Jw E²/P², with Jw from
    :func:`wheel_spin_inertia` (both wheels must have the same Jw). Computed at the
    reference pose (chassis level); see :func:`com_offset` for the one assumption of the
    paper's model these numbers cannot carry. The robot is the tractor alone: towed
    trailers are :func:`trailer_params`.
    """
    data, chassis = _reference_pose(model)
    bodies = tractor_bodies(model)
    mass = float(model.body_mass[bodies].sum())
    yaw = sum(_world_inertia(model, data, b)[2, 2]
              + model.body_mass[b] * float(np.sum((data.xipos[b, :2] - data.xpos[chassis, :2])**2))
              for b in bodies)
    P, E = wheel_radius(model), half_axle(model)
    spins = [wheel_spin_inertia(model, w) for w in range(2)]
    if abs(spins[0] - spins[1]) > _GEOMETRY_TOL * max(spins):
        raise ValueError(f"the two wheels differ in spin inertia: {spins}")
    Jw = spins[0]
    return RobotParams(m=mass + 2 * Jw / P**2, I0=float(yaw) + 2 * Jw * E**2 / P**2,
                       wheel_radius=P, half_axle=E)


def _in_subtree(model: mujoco.MjModel, body: int, root: int) -> bool:
    while body > 0:
        if body == root:
            return True
        body = model.body_parentid[body]
    return False


def trailer_count(model: mujoco.MjModel) -> int:
    """The number k of trailers the robot tows (bodies trailer1..trailerk), 0 for none."""
    k = 0
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, TRAILER.format(k + 1)) >= 0:
        k += 1
    return k


def tractor_bodies(model: mujoco.MjModel) -> list[int]:
    """The bodies of the robot itself: the chassis subtree without the trailers'."""
    chassis = _id(model, mujoco.mjtObj.mjOBJ_BODY, CHASSIS)
    towed = (_id(model, mujoco.mjtObj.mjOBJ_BODY, TRAILER.format(1))
             if trailer_count(model) else -1)
    return [b for b in range(model.nbody) if _in_subtree(model, b, chassis)
            and not (towed > 0 and _in_subtree(model, b, towed))]


def trailer_half_track(model: mujoco.MjModel, i: int) -> float:
    """Half the wheel track Et (m) of trailer i (1..k): its right wheel's local x."""
    right = _id(model, mujoco.mjtObj.mjOBJ_BODY, TRAILER_WHEELS[0].format(i))
    return float(model.body_pos[right][0])


def trailer_wheel_radius(model: mujoco.MjModel, i: int) -> float:
    """The wheel radius (m) of trailer i (1..k): its right wheel's contact ellipsoid."""
    return float(model.geom(f"{TRAILER_WHEELS[0].format(i)}_collision").size[1])


def trailer_params(model: mujoco.MjModel) -> tuple[TrailerParams, ...]:
    """The reduced model's parameters of trailers 1..k (empty for none): m_t = the
    trailer's mass + 2 Jw/P², J_t = its yaw inertia about its axle midpoint + 2 Jw Et²/P²
    (the wheel spin inertia Jw folded in as the robot's is in :func:`robot_params`), d its
    axle midpoint's distance behind the hitch. Read at the reference pose (hitches 0, every
    body level). The trailer's own body (frame and deck) must have its centre of mass at
    the axle midpoint, the reduced model's assumption (ValueError otherwise)."""
    data, _ = _reference_pose(model)
    out = []
    for i in range(1, trailer_count(model) + 1):
        body = _id(model, mujoco.mjtObj.mjOBJ_BODY, TRAILER.format(i))
        wheels = [_id(model, mujoco.mjtObj.mjOBJ_BODY, w.format(i)) for w in TRAILER_WHEELS]
        axle = 0.5 * (data.xpos[wheels[0]] + data.xpos[wheels[1]])
        if np.max(np.abs(data.xipos[body] - axle)) > _GEOMETRY_TOL:
            raise ValueError(f"trailer{i}'s centre of mass is not at its axle midpoint")
        parts = [body, *wheels]
        mass = float(model.body_mass[parts].sum())
        yaw = sum(_world_inertia(model, data, b)[2, 2]
                  + model.body_mass[b] * float(np.sum((data.xipos[b, :2] - axle[:2]) ** 2))
                  for b in parts)
        P, Et = trailer_wheel_radius(model, i), trailer_half_track(model, i)
        spin = float(model.body_inertia[wheels[0]][0])  # principal = body axes; hinge −x
        spin += float(model.dof_armature[model.jnt_dofadr[model.body_jntadr[wheels[0]]]])
        hitch = _id(model, mujoco.mjtObj.mjOBJ_JOINT, HITCH.format(i))
        d = float(np.linalg.norm(data.xanchor[hitch] - axle))
        out.append(TrailerParams(m_t=mass + 2 * spin / P**2,
                                 J_t=float(yaw) + 2 * spin * Et**2 / P**2, d=d))
    return tuple(out)


def plant_params(model: mujoco.MjModel) -> PlantParams:
    """The controller's nominal PlantParams, derived from the compiled model."""
    return PlantParams(robot=robot_params(model),
                       motors=(motor_params(model, 0), motor_params(model, 1)))


# ---------------------------------------------------------------- state read-out

def _root_address(model: mujoco.MjModel) -> tuple[int, int]:
    """(qpos address, qvel address) of the chassis free joint."""
    joint = model.body_jntadr[_id(model, mujoco.mjtObj.mjOBJ_BODY, CHASSIS)]
    return int(model.jnt_qposadr[joint]), int(model.jnt_dofadr[joint])


def chassis_axes(quat: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    """The chassis axle axis a (local +x) and forward axis f (local +y) in the world frame,
    and the world-z row r of its rotation matrix, from the free joint's unit quaternion
    (w, x, y, z) in qpos (current right after ``mj_step``, unlike xmat)."""
    w, x, y, z = quat
    axle = (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z), 2.0 * (x * z - w * y))
    forward = (2.0 * (x * y - w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z + w * x))
    z_row = (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))
    return axle, forward, z_row


def lateral_velocity(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    """Velocity of O along the axle (m/s): the nonholonomic constraint says it is zero."""
    qadr, vadr = _root_address(model)
    axle, _, _ = chassis_axes(data.qpos[qadr + 3:qadr + 7])
    return float(np.dot(axle, data.qvel[vadr:vadr + 3]))


def wheel_speeds(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Joint speeds (rad/s) of wheel 1 and wheel 2; positive rolls forward."""
    return np.array([data.qvel[model.jnt_dofadr[_id(model, mujoco.mjtObj.mjOBJ_JOINT, w)]]
                     for w in WHEELS])


def current_source(model: mujoco.MjModel, actuators: Sequence[int]) -> tuple[str, list[int]]:
    """Where the armature currents (A) of the given actuator ids live in ``mujoco.MjData``:
    (field name, indices), ``"plugin_state"`` for ``nh_mj.dcmotor`` plugins
    (:func:`nh_mj.sim.dcmotor.state_address`), ``"act"`` for built-in ``<dcmotor>``s with
    inductance (their one activation, ``actuator_actadr``). In both, after ``mj_step`` the
    current at the end of the step, whose torque K·I that step applied.

    Raises ValueError if the actuators are not all of one kind, or one is neither.
    """
    plugin = [bool(model.actuator_plugin[a] >= 0) for a in actuators]
    if all(plugin):
        return "plugin_state", [dcmotor.state_address(model, a) for a in actuators]
    if any(plugin):
        raise ValueError("the motors mix plugin and built-in actuators")
    for a in actuators:
        builtin_motor_params(model, a)  # a voltage-input <dcmotor> with inductance, or raise
    return "act", [int(model.actuator_actadr[a]) for a in actuators]


def motor_currents(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """Armature currents (A) of motor 1 and motor 2 (see :func:`current_source`)."""
    field, indices = current_source(
        model, [_id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in MOTORS])
    return getattr(data, field)[indices].copy()
