"""The MJCF robot: nominal parameters against the mass matrix, motion, and wheel slip."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from nh_mj.core.params import MotorParams
from nh_mj.sim import robot_model as rm
from nh_mj.sim.build import RobotBuild, build_model
from nh_mj.sim.kernel import RobotIO


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return rm.load_model()


@pytest.fixture(scope="module")
def damped_model() -> mujoco.MjModel:
    """The robot with wheel-bearing damping (the shipped model has none, like the paper's),
    so that the motor balance below has a load to balance."""
    return build_model(RobotBuild(wheel_damping=1e-3))[0]


def place(model: mujoco.MjModel, data: mujoco.MjData, x: float, y: float, theta: float) -> None:
    """Put O at (x, y) on the floor (axle height P) with heading θ, at rest."""
    mujoco.mj_resetData(model, data)
    data.qpos[:3] = [x, y, rm.wheel_radius(model)]
    data.qpos[3:7] = [np.cos(theta / 2), 0, 0, np.sin(theta / 2)]
    mujoco.mj_forward(model, data)


def velocity_map(model: mujoco.MjModel, theta: float) -> np.ndarray:
    """qvel = G v for rolling without slip, written independently of robot_model: free joint
    (world linear velocity of O, local angular velocity) and the two wheel spins."""
    P, E = 0.05, 0.25  # the README's values; checked against the model below
    G = np.zeros((model.nv, 2))
    G[0:3, 0] = [-np.sin(theta), np.cos(theta), 0]
    G[5, 1] = 1.0
    wheels = [model.jnt_dofadr[model.joint(w).id] for w in rm.WHEELS]
    G[wheels, 0] = 1 / P
    G[wheels, 1] = [E / P, -E / P]
    return G


def test_plant_params_match_mass_matrix(model: mujoco.MjModel) -> None:
    # the kinetic energy ½ vᵀ (Gᵀ M G) v of the rolling robot is the reduced model's
    # ½ (m v1² + I0 v2²): m = G1ᵀ M G1, I0 = G2ᵀ M G2, and no cross term (CoM at O)
    params = rm.plant_params(model)
    assert (params.robot.wheel_radius, params.robot.half_axle) == (0.05, 0.25)
    data = mujoco.MjData(model)
    theta = 0.7
    place(model, data, 1.0, -2.0, theta)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    reduced = velocity_map(model, theta).T @ M @ velocity_map(model, theta)
    assert reduced[0, 0] == pytest.approx(params.robot.m, rel=1e-12)
    assert reduced[1, 1] == pytest.approx(params.robot.I0, rel=1e-12)
    assert abs(reduced[0, 1]) < 1e-12
    np.testing.assert_allclose(rm.com_offset(model), 0.0, atol=1e-12)
    # the nominal values of docs/theory.md §8, which the model was built to match
    np.testing.assert_allclose([params.robot.m, params.robot.I0], [10.0, 0.5], rtol=1e-3)
    assert params.motors == (MotorParams(), MotorParams())


def test_pose_and_velocity_readout(model: mujoco.MjModel) -> None:
    """The kernel's readout (θ from the quaternion, v1 and v2 from the free joint's
    velocities) gives back a pose and a velocity set by an independent map (the
    quaternion of a yaw, the velocity map of the no-slip kinematics); 1e-12 is a few ulps
    of the O(1) values."""
    data = mujoco.MjData(model)
    place(model, data, 3.0, 0.5, 2.5)
    data.qvel[:] = velocity_map(model, 2.5) @ [1.5, -0.3]
    qv, _, _ = RobotIO(model).truth_of(data)
    np.testing.assert_allclose(qv[:, 0], [3.0, 0.5, 2.5, 1.5, -0.3], atol=1e-12)
    assert abs(rm.lateral_velocity(model, data)) < 1e-12


def _pose(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """q = (x, y, θ) of O (m, m, rad), by the kernel's readout."""
    return RobotIO(model).truth_of(data)[0][:3, 0]


def _velocity(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """v = (v1, v2) (m/s, rad/s), by the kernel's readout."""
    return RobotIO(model).truth_of(data)[0][3:, 0]


def motor_speed_balance(model: mujoco.MjModel, V: float) -> float:
    """Steady wheel speed (rad/s) on voltage V with no load but the joint damping b:
    n KN (V − Ka n ω)/R = b ω."""
    motor = rm.motor_params(model, 0)
    b = model.dof_damping[model.jnt_dofadr[model.joint(rm.WHEELS[0]).id]]
    n = motor.gear
    return n * motor.KN * V / (motor.R * b + n * n * motor.KN * motor.Ka)


def run(model: mujoco.MjModel, data: mujoco.MjData, voltages: np.ndarray, T: float) -> None:
    data.ctrl[:] = voltages
    mujoco.mj_step(model, data, round(T / model.opt.timestep))


def test_equal_voltages_roll_straight(damped_model: mujoco.MjModel) -> None:
    model = damped_model
    V, theta = 6.0, 0.5
    data = mujoco.MjData(model)
    place(model, data, 3.0, 0.0, theta)
    run(model, data, np.array([V, V]), 3.0)  # 15 electromechanical time constants
    predicted = rm.wheel_radius(model) * motor_speed_balance(model, V)
    v = _velocity(model, data)
    q = _pose(model, data)
    # the rolling radius is P less half the contact penetration (6 µm): 1e-4 relative
    assert v[0] == pytest.approx(predicted, rel=3e-4)
    assert abs(v[1]) < 1e-6
    assert abs(q[2] - theta) < 1e-6
    heading = np.array([-np.sin(theta), np.cos(theta)])
    travelled = q[:2] - [3.0, 0.0]
    assert abs(heading[0] * travelled[1] - heading[1] * travelled[0]) < 1e-6  # no side drift
    # steady current: the torque that balances the joint damping, b ω = n KN I
    motor = rm.motor_params(model, 0)
    b = model.dof_damping[model.jnt_dofadr[model.joint(rm.WHEELS[0]).id]]
    np.testing.assert_allclose(rm.motor_currents(model, data),
                               b * rm.wheel_speeds(model, data) / (motor.gear * motor.KN),
                               rtol=1e-3)


def test_opposite_voltages_turn_in_place(damped_model: mujoco.MjModel) -> None:
    model = damped_model
    V = 3.0
    data = mujoco.MjData(model)
    place(model, data, 0.0, 0.0, 0.0)
    run(model, data, np.array([V, -V]), 3.0)
    P, E = rm.wheel_radius(model), rm.half_axle(model)
    predicted = P * motor_speed_balance(model, V) / E  # wheel 1 forward: counter-clockwise
    v = _velocity(model, data)
    assert v[1] == pytest.approx(predicted, rel=3e-4)
    assert abs(v[0]) < 1e-6
    assert np.hypot(*_pose(model, data)[:2]) < 1e-4  # O stays put


def test_wheels_neither_slip_nor_creep_on_the_circle(model: mujoco.MjModel) -> None:
    # The paper's reference from rest at q = (3, 0, 0.5): open-loop feedforward currents of
    # a ramp of v to (2 m/s, 1 rad/s) over 2 s, then the circle of radius 2 m.
    data = mujoco.MjData(model)
    place(model, data, 3.0, 0.0, 0.5)
    params = rm.plant_params(model)
    r, motor = params.robot, params.motors[0]
    n, b = motor.gear, model.dof_damping[model.jnt_dofadr[model.joint(rm.WHEELS[0]).id]]
    wheel_map = np.array([[1, r.half_axle], [1, -r.half_axle]]) / r.wheel_radius
    v_end, ramp, dt = np.array([2.0, 1.0]), 2.0, model.opt.timestep

    def feedforward_current(t: float) -> tuple[np.ndarray, np.ndarray]:
        v, dv = v_end * min(t / ramp, 1.0), v_end / ramp * (t < ramp)
        P, E = r.wheel_radius, r.half_axle
        total, diff = P * r.m * dv[0], P * r.I0 * dv[1] / E  # τ1 + τ2, τ1 − τ2
        w = wheel_map @ v
        tau = np.array([total + diff, total - diff]) / 2 + b * w
        return tau / (n * motor.KN), w

    lateral, slip = [], []
    while data.time < 6.0:
        current, w = feedforward_current(data.time)
        next_current, _ = feedforward_current(data.time + dt)
        data.ctrl[:] = (motor.L * (next_current - current) / dt + motor.R * current
                        + motor.Ka * n * w)
        mujoco.mj_step(model, data)
        if data.time > ramp + 0.5:  # on the circle
            v = _velocity(model, data)
            wheel = r.wheel_radius * rm.wheel_speeds(model, data)
            lateral.append(rm.lateral_velocity(model, data))
            E = r.half_axle
            slip.append((wheel - np.array([v[0] + E * v[1], v[0] - E * v[1]])) / wheel)
    v = _velocity(model, data)
    np.testing.assert_allclose(v, v_end, rtol=1e-3)
    # What limits it: MuJoCo's contact velocity constraint is a damper, a_ref = −B·v_slip/dmax,
    # and omits the centripetal J̇·q̇ term, so on a turn the contact lags sideways at
    # v1·v2·dmax/B (the wheels' solref = (−K, −B), solimp dmax). Measured: 1.98e-3 m/s
    # against 1.98e-3 predicted, i.e. 0.1 % of v1; friction settings (impratio, noslip, μ)
    # do not change it.
    geom = model.geom(rm.WHEEL_GEOMS[0])
    lag = v[0] * v[1] * geom.solimp[1] / -geom.solref[1]
    assert np.max(np.abs(lateral)) == pytest.approx(lag, rel=0.05)
    # Longitudinal: the wheels roll on P less half their penetration (≈ 6 µm): slip ratio
    # ≈ 6e-5; measured 1.4e-4 to 1.6e-4 with the soft-friction creep under the drive torque.
    assert np.max(np.abs(slip)) < 3e-4


def test_chassis_axes_match_mujocos_rotation_matrix() -> None:
    rng = np.random.default_rng(4)
    for quat in rng.normal(size=(20, 4)):
        quat /= np.linalg.norm(quat)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, quat)
        rot = rot.reshape(3, 3)
        axle, forward, z_row = rm.chassis_axes(quat)
        np.testing.assert_allclose(axle, rot[:, 0], atol=1e-12)
        np.testing.assert_allclose(forward, rot[:, 1], atol=1e-12)
        np.testing.assert_allclose(z_row, rot[2], atol=1e-12)
