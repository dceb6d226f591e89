"""The MJCF tractor–trailer (models/diffdrive_trailer) against the trailer kinematics
(nh_mj.core.trailer) and the reduced dynamics (nh_mj.core.trailer_dynamics).

Conventions as in models/diffdrive: θ = 0 faces +y, a unit of heading θ drives along
f(θ) = (−sin θ, cos θ), its axle along a(θ) = (cos θ, sin θ); the trailer i's heading is
θ_i = θ_{i−1} + hitch_i (the hinge angle), so the hitch angle φ_i = θ_{i−1} − θ_i = −hitch_i.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from nh_mj.core.params import RobotParams
from nh_mj.core.trailer import TrailerTrain
from nh_mj.core.trailer_dynamics import TrailerParams, coriolis_matrix, input_matrix, mass_matrix
from nh_mj.sim import dcmotor
from nh_mj.sim import robot_model as rm

MODEL_DIR = Path(__file__).resolve().parents[1] / "models" / "diffdrive_trailer"
SCENES = {1: MODEL_DIR / "scene.xml", 2: MODEL_DIR / "scene_trailer2.xml"}
D = 0.5  # hitch-to-axle length of every trailer (m), the README's; checked below
SIDES = ("right", "left")  # trailer wheels at local x = +Et and −Et


@pytest.fixture(scope="module", params=[1, 2], ids=["k=1", "k=2"])
def train(request: pytest.FixtureRequest) -> tuple[int, mujoco.MjModel]:
    return request.param, rm.load_model(SCENES[request.param])


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return rm.load_model(SCENES[1])


def _axle(model: mujoco.MjModel, i: int) -> int:
    """Body id of unit i: the chassis (i = 0) or trailer i."""
    return model.body(rm.CHASSIS if i == 0 else f"trailer{i}").id


def _dof(model: mujoco.MjModel, joint: str) -> int:
    return int(model.jnt_dofadr[model.joint(joint).id])


# ------------------------------------------------------------------- the model itself

def test_tractor_is_models_diffdrive(train: tuple[int, mujoco.MjModel]) -> None:
    """The tractor part is a copy of models/diffdrive/diffdrive.xml (MJCF's include cannot
    add the trailer as a child of the included chassis): every body, joint, geom and motor
    of that robot compiles to the same values here, so its plant_params hold for the
    tractor. Exact equality: the same text compiles to the same doubles."""
    _, trailer_model = train
    robot = rm.load_model()
    fields = {
        mujoco.mjtObj.mjOBJ_BODY: ("pos", "quat", "ipos", "iquat", "mass", "inertia"),
        mujoco.mjtObj.mjOBJ_JOINT: ("type", "pos", "axis", "range", "limited"),
        mujoco.mjtObj.mjOBJ_GEOM: ("type", "size", "pos", "quat", "friction", "solref", "solimp",
                                   "priority", "condim", "contype", "conaffinity"),
        mujoco.mjtObj.mjOBJ_ACTUATOR: ("gear", "ctrlrange", "trntype", "trnid"),
    }
    counts = {mujoco.mjtObj.mjOBJ_BODY: robot.nbody, mujoco.mjtObj.mjOBJ_JOINT: robot.njnt,
              mujoco.mjtObj.mjOBJ_GEOM: robot.ngeom, mujoco.mjtObj.mjOBJ_ACTUATOR: robot.nu}
    accessors = {mujoco.mjtObj.mjOBJ_BODY: "body", mujoco.mjtObj.mjOBJ_JOINT: "joint",
                 mujoco.mjtObj.mjOBJ_GEOM: "geom", mujoco.mjtObj.mjOBJ_ACTUATOR: "actuator"}
    for obj, names in fields.items():
        for index in range(counts[obj]):
            name = mujoco.mj_id2name(robot, obj, index)
            if name in ("world", "floor"):
                continue
            ours = getattr(robot, accessors[obj])(name)
            theirs = getattr(trailer_model, accessors[obj])(name)
            for field in names:
                np.testing.assert_array_equal(getattr(theirs, field), getattr(ours, field),
                                              err_msg=f"{name}.{field}")
    for w in rm.WHEELS:
        assert trailer_model.dof_armature[_dof(trailer_model, w)] == robot.dof_armature[
            _dof(robot, w)]
        assert trailer_model.dof_damping[_dof(trailer_model, w)] == 0.0
    for a in range(2):
        assert rm.motor_params(trailer_model, a) == rm.motor_params(robot, a)
        # the spin inertia includes the motor's armature (rotor) reflected by gear²
        assert rm.wheel_spin_inertia(trailer_model, a) == rm.wheel_spin_inertia(robot, a)
        assert dcmotor.config(trailer_model, a) == dcmotor.config(robot, a)
    assert (rm.wheel_radius(trailer_model), rm.half_axle(trailer_model)) == (0.05, 0.25)
    for option in ("timestep", "integrator", "cone", "impratio"):
        assert getattr(trailer_model.opt, option) == getattr(robot.opt, option)


def test_trailer_geometry(train: tuple[int, mujoco.MjModel]) -> None:
    """Trailer i hangs on a z hinge at the axle midpoint of the unit ahead (O for i = 1),
    its axle midpoint, its centre of mass (the whole trailer's, wheels included) and its
    wheels' centres D behind that, at axle height; its wheels are passive hinges about −x
    with the tractor's contact geom; nothing drives them (only the two motors exist)."""
    k, model = train
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # reference pose: chassis at O = (0, 0, P), hitches 0
    o = data.xpos[model.body(rm.CHASSIS).id]
    assert model.nu == 2
    for i in range(1, k + 1):
        body = model.body(f"trailer{i}")
        hitch = model.joint(f"hitch{i}")
        assert body.parentid[0] == _axle(model, i - 1)
        np.testing.assert_array_equal(hitch.axis, [0, 0, 1])
        axle = o + np.array([0.0, -D * i, 0.0])
        np.testing.assert_allclose(data.xanchor[hitch.id], axle + np.array([0.0, D, 0.0]),
                                   atol=1e-15)
        np.testing.assert_allclose(data.xipos[body.id], axle, atol=1e-15)
        # the trailer's subtree less the trailers behind it: CoM at the axle midpoint
        behind = model.body(f"trailer{i + 1}").id if i < k else None
        mass = body.subtreemass[0] - (model.body_subtreemass[behind] if behind else 0.0)
        moment = (data.subtree_com[body.id] * body.subtreemass[0]
                  - (data.subtree_com[behind] * model.body_subtreemass[behind] if behind
                     else 0.0))
        np.testing.assert_allclose(moment / mass, axle, atol=1e-15)
        for side, x in zip(SIDES, (0.2, -0.2), strict=True):
            wheel = model.body(f"trailer{i}_wheel_{side}")
            joint = model.joint(f"trailer{i}_wheel_{side}")
            np.testing.assert_allclose(data.xpos[wheel.id], axle + np.array([x, 0.0, 0.0]),
                                       atol=1e-15)
            np.testing.assert_array_equal(joint.axis, [-1, 0, 0])
            geom = model.geom(f"trailer{i}_wheel_{side}_collision")
            reference = model.geom(rm.WHEEL_GEOMS[0])
            for field in ("type", "size", "friction", "solref", "solimp", "priority"):
                np.testing.assert_array_equal(getattr(geom, field), getattr(reference, field))
    assert data.ncon == 2 + 2 * k  # every wheel, and only the wheels, touches the floor


def test_trailer_params_are_the_readmes(train: tuple[int, mujoco.MjModel]) -> None:
    # README: 2.5 kg frame + 2 × 0.25 kg wheels, Jw = 3.125e-4 kg m², P = 0.05 m, Et = 0.2 m;
    # m_t = 3 + 2 Jw/P² = 3.25 kg, J_t = 0.0574167 + 2 (1.75e-4 + 0.25 Et²) + 2 Jw Et²/P²
    # = 0.0877667 kg m², the same for every trailer; 1e-12 relative: a few roundings of
    # the compiled doubles
    k, model = train
    params = rm.trailer_params(model)
    assert rm.trailer_count(model) == len(params) == k
    for i, p in enumerate(params, start=1):
        assert rm.trailer_half_track(model, i) == 0.2
        assert p.d == pytest.approx(D, rel=1e-15)
        assert p.m_t == pytest.approx(3.25, rel=1e-12)
        assert p.J_t == pytest.approx(0.0574167 + 2 * (1.75e-4 + 0.25 * 0.04) + 0.01, rel=1e-12)


def test_robot_params_are_the_tractors(train: tuple[int, mujoco.MjModel]) -> None:
    """The robot's parameters of a model with trailers are the tractor's alone: those of
    models/diffdrive (a different file, the same tractor), to rounding of the sums (the
    bodies are summed in another order); its centre of mass stays at O."""
    _, trailer_model = train
    alone = rm.load_model()
    mine, robot = rm.robot_params(trailer_model), rm.robot_params(alone)
    for name in ("m", "I0", "wheel_radius", "half_axle"):
        assert getattr(mine, name) == pytest.approx(getattr(robot, name), rel=1e-14)
    np.testing.assert_allclose(rm.com_offset(trailer_model), rm.com_offset(alone), atol=1e-15)
    assert rm.trailer_count(alone) == 0 and rm.trailer_params(alone) == ()


# ------------------------------------------------------------------- kinematics on the floor

def test_trailer_heading_rate_follows_the_kinematics(train: tuple[int, mujoco.MjModel]) -> None:
    """Driven by the motors on the floor (a left turn, a right turn, straight on), each
    trailer turns at θ̇_i = v_{i−1} sin φ_i / d_i, v_{i−1} the forward speed of its hitch
    point, the unit ahead's axle midpoint (TrailerTrain.qdot, k = 1 and k = 2).

    Exactly, from p_i = p_{i−1} − d f(θ_i) in the plane: the lateral velocity of axle i is
    s_i = d θ̇_i − v_{i−1} sin φ_i + s_{i−1} cos φ_i, so the heading-rate error is
    e_i = θ̇_i − v_{i−1} sin φ_i / d = (s_i − s_{i−1} cos φ_i)/d: the axles' side slip,
    zero in the kinematics, and |e_i| ≤ (|s_i| + |s_{i−1}|)/d. The slip is the contact
    creep of models/diffdrive/README.md: MuJoCo's contact velocity constraint is a damper
    (a_ref = −B v/dmax; solref (−K, −B), solimp dmax) that omits the centripetal
    acceleration v θ̇, so an axle lags outwards at s ≈ c v θ̇, c = dmax/B = 0.99 ms.

    Measured (positions and velocities of one instant, read between mj_step1 and
    mj_step2; the trailers' slips by mj_jac at their axle midpoints): the tractor's and
    trailer 1's slips follow c v θ̇ to ≤ 0.1 % of their largest (1.9 and 1.4 mm/s);
    trailer 2's (k = 2) stays within its c v θ̇ scale (1.2 mm/s) but not pointwise.
    Tolerances: 2 % of each axle's largest c v θ̇, 20 × the measured residual (≤ 2e-6
    m/s, the contact dynamics beyond the one-term lag: the lag settles with time constant
    c, and the friction constraint is soft), and for the identity 1e-9 rad/s (it is
    planar; the chassis tilts by ≤ 1.1e-6 rad, so out-of-plane terms are ≈ 1e-12)."""
    k, model = train
    data = mujoco.MjData(model)
    geom = model.geom(rm.WHEEL_GEOMS[0])
    c = geom.solimp[1] / -geom.solref[1]
    bodies = [_axle(model, i) for i in range(k + 1)]
    slips, lags, errors, predicted, rates = [], [], [], [], []
    while data.time < 6.0:
        data.ctrl[:] = [8.0, 4.0] if data.time < 2.0 else [4.0, 8.0] if data.time < 4.0 else 6.0
        # read between the step's halves: positions and velocities of the same instant
        mujoco.mj_step1(model, data)
        rot = data.xmat[bodies].reshape(-1, 3, 3)
        theta = np.arctan2(-rot[:, 0, 1], rot[:, 1, 1])  # forward axis = local +y
        rate = data.cvel[bodies, 2]  # world-frame yaw rates
        forward, lateral = [], []
        for i, body in enumerate(bodies):
            jacp = np.zeros((3, model.nv))
            mujoco.mj_jac(model, data, jacp, None, data.xipos[body] if i else data.xpos[body],
                          body)
            velocity = (jacp @ data.qvel)[:2]
            forward.append(velocity @ [-np.sin(theta[i]), np.cos(theta[i])])
            lateral.append(velocity @ [np.cos(theta[i]), np.sin(theta[i])])
        phi = theta[:-1] - theta[1:]
        lag = c * np.array(forward) * rate
        slips.append(lateral)
        lags.append(lag)
        errors.append(rate[1:] - np.array(forward[:-1]) * np.sin(phi) / D)
        predicted.append((lag[1:] - lag[:-1] * np.cos(phi)) / D)
        rates.append(rate)
        mujoco.mj_step2(model, data)
    slips, lags, errors, predicted = map(np.array, (slips, lags, errors, predicted))
    # the run turns the trailers hard: rates above 1.5 rad/s, lags up to 1.9 mm/s
    assert np.min(np.max(np.abs(rates), axis=0)) > 1.5
    largest = np.max(np.abs(lags), axis=0)
    band = 0.02 * largest
    # (1) the tractor's axle and trailer 1's lag as predicted (measured residual ≤ 0.1 %)
    assert np.all(np.abs(slips[:, :2] - lags[:, :2]) <= band[:2])
    # (2) every axle's slip within the creep scale of that axle (k = 2: trailer 2's slip
    # reaches 0.98 of it, though not pointwise c v2 θ̇2: up to 0.72 of it apart)
    assert np.all(np.max(np.abs(slips), axis=0) <= largest + band)
    # (3) the heading-rate error within the bound the identity gives from the measured
    # slips; 1e-9 rad/s: the identity is planar, the chassis tilts by ≤ 1.1e-6 rad
    assert np.all(np.abs(errors) <= (np.abs(slips[:, 1:]) + np.abs(slips[:, :-1])) / D
                  + 1e-9)
    # (4) trailer 1's heading-rate error (up to 4.0e-3 rad/s, 0.26 % of its rate) is the
    # one its lag and the tractor's predict (measured residual 3.8e-6 rad/s)
    assert np.all(np.abs(errors[:, 0] - predicted[:, 0]) <= (band[1] + band[0]) / D)


# ------------------------------------------------------------------- reduced dynamics

def _nu(t: float) -> tuple[np.ndarray, np.ndarray]:
    """A smooth tractor input ν(t) = (v0 m/s, ω0 rad/s) and its derivative ν̇(t)."""
    v = 0.8 + 0.5 * np.sin(1.3 * t)
    w = 1.2 * np.sin(0.9 * t) + 0.4 * np.cos(2.1 * t)
    dv = 0.65 * np.cos(1.3 * t)
    dw = 1.08 * np.cos(0.9 * t) - 0.84 * np.sin(2.1 * t)
    return np.array([v, w]), np.array([dv, dw])


def no_slip_motion(model: mujoco.MjModel, robot: RobotParams, Et: float, q: np.ndarray,
                   nu: np.ndarray, dnu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(qvel, qacc) of every joint of the one-trailer model for the state q = (x0, y0, θ0,
    θ1), ν and ν̇, the wheels rolling without slip and the trailer axle not sliding:
    qvel = J(q) ν, qacc = J ν̇ + J̇ ν, written out by hand (the free joint: world linear
    velocity of O, local angular velocity; the hitch: θ̇1 − θ̇0)."""
    P, E = robot.wheel_radius, robot.half_axle
    (v, w), (dv, dw) = nu, dnu
    th0, phi = q[2], q[2] - q[3]
    s, co = np.sin(phi), np.cos(phi)
    r1 = v * s / D  # θ̇1
    dphi = w - r1
    dr1 = (dv * s + v * co * dphi) / D
    v1, dv1 = v * co, dv * co - v * s * dphi  # trailer axle speed
    qvel, qacc = np.zeros(model.nv), np.zeros(model.nv)
    qvel[0:3] = [-v * np.sin(th0), v * np.cos(th0), 0.0]
    qacc[0:3] = [-dv * np.sin(th0) - v * w * np.cos(th0), dv * np.cos(th0) - v * w * np.sin(th0),
                 0.0]
    qvel[5], qacc[5] = w, dw
    for wheel, sign in zip(rm.WHEELS, (1, -1), strict=True):
        qvel[_dof(model, wheel)] = (v + sign * E * w) / P
        qacc[_dof(model, wheel)] = (dv + sign * E * dw) / P
    qvel[_dof(model, "hitch1")], qacc[_dof(model, "hitch1")] = r1 - w, dr1 - dw
    for side, sign in zip(SIDES, (1, -1), strict=True):
        dof = _dof(model, f"trailer1_wheel_{side}")
        qvel[dof] = (v1 + sign * Et * r1) / P
        qacc[dof] = (dv1 + sign * Et * dr1) / P
    return qvel, qacc


def test_reduced_dynamics_match_mujocos_inverse_dynamics(model: mujoco.MjModel) -> None:
    """M̄ ν̇ + C̄ ν = B̄ τ (TrailerParams) against mj_inverse along a no-slip trajectory.

    Contact-free formulation (Lagrange–d'Alembert): under rolling without slip the joint
    velocities are q̇ = J(q) ν, and the contact forces (normal and friction at the wheels'
    instantaneously resting contact points) and gravity (vertical; J has no vertical, roll
    or pitch component on the level floor) do no work on any such motion, so the
    generalised force f that MuJoCo's inverse dynamics needs for q̈ = J ν̇ + J̇ ν with the
    contacts disabled satisfies Jᵀ f = Jᵀ (M q̈ + bias) = M̄ ν̇ + C̄ ν, and the wheel
    torques are τ = B̄⁻¹ Jᵀ f (the motors act on the wheel hinges only: Jᵀ of a wheel
    torque pair is B̄ τ). J is checked first: each wheel's contact point (P below its
    centre) is at rest.

    The trajectory: ν(t) of _nu for 8 s, q(t) integrated from rest at φ = 0 by RK4
    (1 ms) with TrailerTrain.qdot, sampled every 0.1 s; it reaches |φ| = 0.77 rad. The
    identity holds at every (q, ν, ν̇), so the integration error does not enter.
    Tolerance 1e-12 N·m on τ (up to ≈ 0.5 N·m here): both sides are sums of O(10²)
    products of doubles of O(1) to O(10²) (m ≈ 13 kg, 1/P = 20 m⁻¹), each rounding
    ≈ 1e-16 relative, so ≈ 1e-14 N·m; 1e-12 leaves 100 ×. A model error far below any
    physical one, J_t off by 1 %, moves τ by up to 3.2e-5 N·m on this trajectory
    (asserted > 1e-5 N·m), 3e7 × the tolerance."""
    robot = rm.robot_params(rm.load_model())  # the tractor alone (identical, see above)
    trailer, Et = rm.trailer_params(model)[0], rm.trailer_half_track(model, 1)
    P = robot.wheel_radius
    free = mujoco.MjModel.from_xml_path(str(SCENES[1]))
    free.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(free)
    kin = TrailerTrain(d=(trailer.d,))
    Binv = np.linalg.inv(input_matrix(robot))
    wheels = (*rm.WHEELS, *(f"trailer1_wheel_{s}" for s in SIDES))
    rolling = [_dof(free, w) for w in wheels]

    def rate(tau: float, state: np.ndarray) -> np.ndarray:
        """d/dt of (q, the four wheel angles) under ν(τ)."""
        nu = _nu(tau)[0]
        qvel = no_slip_motion(free, robot, Et, state[:4], nu, np.zeros(2))[0]
        return np.concatenate([kin.qdot(state[:4], nu), qvel[rolling]])

    state, h = np.array([0.3, -0.2, 0.4, 0.4, 0.0, 0.0, 0.0, 0.0]), 1e-3
    worst, sensitivity, largest_phi, checked = 0.0, 0.0, 0.0, 0
    for step in range(8001):
        t = step * h
        if step % 100 == 0:
            q, (nu, dnu) = state[:4], _nu(t)
            data.qpos[:] = free.qpos0
            data.qpos[0:3] = [q[0], q[1], P]
            data.qpos[3:7] = [np.cos(q[2] / 2), 0.0, 0.0, np.sin(q[2] / 2)]
            data.qpos[free.jnt_qposadr[free.joint("hitch1").id]] = q[3] - q[2]
            for w, angle in zip(wheels, state[4:], strict=True):
                data.qpos[free.jnt_qposadr[free.joint(w).id]] = angle
            data.qvel[:], data.qacc[:] = no_slip_motion(free, robot, Et, q, nu, dnu)
            mujoco.mj_inverse(free, data)
            # J checked: contact points at rest (1e-12 m/s: a few roundings of the O(1)
            # velocities)
            for name in wheels:
                body = free.body(name).id
                jacp = np.zeros((3, free.nv))
                mujoco.mj_jac(free, data, jacp, None, data.xpos[body] - [0.0, 0.0, P], body)
                assert np.max(np.abs(jacp @ data.qvel)) < 1e-12, name
            jv = np.stack([no_slip_motion(free, robot, Et, q, e, np.zeros(2))[0]
                           for e in np.eye(2)], axis=1)
            tau_mujoco = Binv @ (jv.T @ data.qfrc_inverse)
            force = (mass_matrix(q, robot, trailer) @ dnu
                     + coriolis_matrix(q, nu, robot, trailer) @ nu)
            worst = max(worst, float(np.max(np.abs(tau_mujoco - Binv @ force))))
            off = TrailerParams(m_t=trailer.m_t, J_t=1.01 * trailer.J_t, d=trailer.d)
            moved = Binv @ (mass_matrix(q, robot, off) @ dnu
                            + coriolis_matrix(q, nu, robot, off) @ nu - force)
            sensitivity = max(sensitivity, float(np.max(np.abs(moved))))
            largest_phi = max(largest_phi, abs(q[2] - q[3]))
            checked += 1
        k1 = rate(t, state)
        k2 = rate(t + h / 2, state + h / 2 * k1)
        k3 = rate(t + h / 2, state + h / 2 * k2)
        k4 = rate(t + h, state + h * k3)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert checked == 81 and largest_phi > 0.75
    assert worst < 1e-12  # measured 1.4e-15 N·m
    assert sensitivity > 1e-5  # measured 3.2e-5 N·m
