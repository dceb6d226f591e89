"""The sensor path (controller.perfect_state: false) against an independent computation:
the observation the law gets, rebuilt from MuJoCo's raw state (qpos, qvel, the motor
state) and an independent generator drawing the same standard normals in the documented
order (pose 3, motor speeds 2, velocity 2, currents 2 per control step)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import yaml

from nh_mj.core.signals import tracking_error
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.run.loop import make_environment_and_policy
from nh_mj.run.resolve import resolve
from nh_mj.sim import robot_model as rm

STD = {"pose": [0.002, 0.003, 0.004], "velocity": [0.01, 0.02], "current": 0.05,
       "motor_speed": 0.2}


def _env(noise: dict | None, duration: float = 2.0):
    data = yaml.safe_load((SCENARIO_DIR / "sensor_noise.yaml").read_text())
    data["duration"] = duration
    if noise is None:
        data.pop("sensor_noise")
    else:
        data["sensor_noise"] = {"seed": 11, **noise}
    setup = resolve(parse_scenario(data, "sensor_noise.yaml"))
    env, policy = make_environment_and_policy(setup)
    return setup, env, policy


def _raw(env) -> dict:
    """The true state from MuJoCo's arrays, by name, with our own quaternion algebra."""
    named = env.physics.named.data
    x, y, _z, *quat = named.qpos["root"]  # the chassis' free joint
    # θ: the heading of the chassis' forward axis (its local +y, θ = 0 facing world +y),
    # rotated into the world by MuJoCo's own quaternion routine.
    forward = np.zeros(3)
    mujoco.mju_rotVecQuat(forward, np.array([0.0, 1.0, 0.0]), np.array(quat))
    theta = math.atan2(-forward[0], forward[1])
    model = env.physics.model
    gear = model.actuator_gear[:, 0]
    wheel = np.array([named.qvel["wheel1"], named.qvel["wheel2"]]).ravel()
    return {"pose": np.array([x, y, theta]), "omega": gear * wheel, "gear": gear}


def _wheel_contacts(env) -> list:
    """(contact point − wheel centre distance r_i, slip s_i of the wheel's material point
    at the contact along the horizontal forward direction ẑ × axle) of wheels 1, 2, from
    MuJoCo's contacts and its own kinematics, at the state after the last step (``mj_step``
    leaves the derived quantities at the step's start: they are computed here on a copy,
    so that the run is untouched)."""
    m = env.physics.model.ptr
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, env.physics.data.ptr)
    mujoco.mj_forward(m, d)
    out = []
    axle, _, _ = rm.chassis_axes(np.array(env.physics.named.data.qpos["root"][3:7]))
    forward = np.array([-axle[1], axle[0], 0.0]) / math.hypot(axle[0], axle[1])
    vel = np.zeros(6)
    for name in rm.WHEEL_GEOMS:
        g = m.geom(name).id
        c = next(c for c in d.contact[:d.ncon] if g in (c.geom1, c.geom2))
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_GEOM, g, vel, 0)
        arm = c.pos - d.geom_xpos[g]
        out.append((float(np.linalg.norm(arm)),
                    float((vel[3:] + np.cross(vel[:3], arm)) @ forward)))
    return out


def test_noise_free_encoder_velocity_is_the_no_slip_kinematics_of_the_true_motion():
    """Without noise, v from the encoders is P(w1 + w2)/2, P(w1 − w2)/(2E) of the wheel
    joint speeds (to 1e-12), and once the robot rolls on the circle it differs from the
    chassis' true body velocity by what the no-slip kinematics leaves out, each read from
    MuJoCo's state: the wheel joint speed is w_i = (c_i − s_i)/r_i + ω_x, with c_i = V ±
    E v2 the wheel centre's horizontal forward speed (V = v1/cos φ: v1 is measured along
    the chassis' forward axis, pitched by φ), r_i the distance from the centre to the
    contact point (P less half the ≈1 µm penetration), s_i the horizontal forward slip of
    the wheel's material point at the contact, and ω_x the chassis' angular velocity about
    the axle (it pitches freely between its casters: its centre of mass is on the axle), so

        v1,enc = Σ_i P (c_i − s_i)/(2 r_i) + P ω_x,
        v2,enc = [P (c_1 − s_1)/r_1 − P (c_2 − s_2)/r_2]/(2E).

    The slip is the bound's one physics term: the contact's velocity constraint leaves out
    J̇q̇, so the yaw rate turning the sideways creep v_lat into the forward direction leaves
    a forward slip |s| ≤ |v2 v_lat| dmax/B (the same mechanism as the creep, one order
    down: 2e-6 m/s here, the slip measured ≈ 1e-6). Checked: the difference less the
    radius and pitch terms within P/r_min·|s|max (v1) and P/(E r_min)·|s|max (v2), the
    difference itself being up to 2.9e-4 m/s (mostly P ω_x) and 1.4e-5 rad/s (the wheels'
    unequal penetration). The old bound, rel 5e-4, was not derived."""
    setup, env, policy = _env({"pose": [0, 0, 0], "velocity": [0, 0], "current": 0,
                               "motor_speed": 0}, duration=9.0)
    P, E = setup.true_params.robot.wheel_radius, setup.true_params.robot.half_axle
    model = env.physics.model.ptr
    wheel = model.geom(rm.WHEEL_GEOMS[0])
    damper = float(wheel.solimp[1]) / float(-wheel.solref[1])  # dmax/B (s)
    ts = env.reset()
    for k in range(9000):
        obs = ts.observation
        raw = _raw(env)
        w = raw["omega"] / raw["gear"]
        assert obs["velocity"] == pytest.approx([P * (w[0] + w[1]) / 2,
                                                 P * (w[0] - w[1]) / (2 * E)], abs=1e-12)
        assert obs["pose"][:2] == pytest.approx(raw["pose"][:2], abs=1e-12)
        assert math.remainder(obs["pose"][2] - raw["pose"][2], 2 * math.pi) == \
            pytest.approx(0.0, abs=1e-12)
        if k >= 8000:  # settled on the circle (1e-2 after 3.3 s): the true velocity
            v1, v2 = env.physics.body_velocity()
            qvel = env.physics.named.data.qvel["root"]
            axle, _, _ = rm.chassis_axes(np.array(env.physics.named.data.qpos["root"][3:7]))
            v_lat = float(np.dot(axle, qvel[:3]))
            (r1, s1), (r2, s2) = _wheel_contacts(env)
            _, forward, _ = rm.chassis_axes(np.array(env.physics.named.data.qpos["root"][3:7]))
            V = v1 / math.sqrt(1.0 - forward[2] ** 2)
            c1, c2 = V + E * v2, V - E * v2
            pitch = P * float(qvel[3])  # free joint: angular velocity in the body frame
            slip = abs(v2 * v_lat) * damper
            assert max(abs(s1), abs(s2)) <= slip
            d1 = obs["velocity"][0] - (P * c1 / r1 + P * c2 / r2) / 2 - pitch
            d2 = obs["velocity"][1] - (P * c1 / r1 - P * c2 / r2) / (2 * E)
            assert abs(d1) <= P / min(r1, r2) * slip + 1e-12
            assert abs(d2) <= P / (E * min(r1, r2)) * slip + 1e-12
        ts = env.step(policy(ts))


def test_noisy_observation_is_the_true_state_plus_seeded_gaussian_draws():
    setup, env, policy = _env(STD)
    P, E = setup.true_params.robot.wheel_radius, setup.true_params.robot.half_axle
    rng = np.random.default_rng(11)  # independent: the same seed, the documented order
    ts = env.reset()
    residuals = []
    for _ in range(400):
        obs = ts.observation
        raw = _raw(env)
        z_pose, z_omega = rng.normal(0, 1, 3), rng.normal(0, 1, 2)
        z_vel, z_cur = rng.normal(0, 1, 2), rng.normal(0, 1, 2)
        pose = raw["pose"] + z_pose * STD["pose"]
        omega = raw["omega"] + z_omega * STD["motor_speed"]
        w = omega / raw["gear"]
        v = np.array([P * (w[0] + w[1]) / 2, P * (w[0] - w[1]) / (2 * E)]) \
            + z_vel * STD["velocity"]
        current = np.array(env.physics.motor_currents()) + z_cur * STD["current"]
        assert obs["pose"][:2] == pytest.approx(pose[:2], abs=1e-12)
        assert math.remainder(obs["pose"][2] - pose[2], 2 * math.pi) == \
            pytest.approx(0.0, abs=1e-12)
        assert obs["motor_speed"] == pytest.approx(omega, abs=1e-12)
        assert obs["velocity"] == pytest.approx(v, abs=1e-12)
        assert obs["current"] == pytest.approx(current, abs=1e-12)
        residuals.append(obs["pose"] - raw["pose"])
        ts = env.step(policy(ts))
    # the draws are what the scenario asks: sample std within 4 standard errors (n = 400)
    std = np.std(residuals, axis=0)
    assert std == pytest.approx(STD["pose"], rel=4 / math.sqrt(2 * 400))


def test_the_ideal_plant_measures_through_the_same_sensors():
    """plant: ideal with perfect_state false: the law sees q + σ_q z, the encoders' v of
    ω̂ = ω + σ_ω z, I + σ_I z, drawn as on MuJoCo. Without noise its records equal the
    perfect-state run's to rounding (the ideal plant's encoders invert its own wheel
    kinematics: ~1e-15 relative per step, kept small by the contracting loop: 1e-9);
    with noise the law's pose is the truth plus the first draw of the seeded generator at
    t = 0 exactly, while the record keeps the true pose and its error (the law's error
    corrected by what it mis-measured: equal to the truth's to rounding, 1e-15 m); a rerun
    is identical bit for bit, and another seed differs."""
    from nh_mj.run.loop import run_closed_loop

    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data.update(plant="ideal", duration=0.3, render={"enabled": False})
    seen: list = []  # the poses the law was given, for the last run of records()

    def records(**extra) -> list:
        steps: list = []
        setup = resolve(parse_scenario({**data, **extra}, "ideal.yaml"))
        law = setup.controller.step
        seen.clear()

        def step(t, q, *args):
            seen.append(q)
            return law(t, q, *args)

        setup.controller.step = step
        run_closed_loop(setup, steps.append)
        return steps

    perfect = records()
    quiet = records(controller={"perfect_state": False})
    for a, b in zip(perfect, quiet, strict=True):
        np.testing.assert_allclose(b.V, a.V, rtol=0, atol=1e-9 * max(1.0, np.abs(a.V).max()))
    noise = {"seed": 3, "pose": [0.01, 0.01, 0.01], "motor_speed": 0.5, "current": 0.05}
    noisy = records(controller={"perfect_state": False}, sensor_noise=noise)
    z = np.random.default_rng(3).standard_normal(9)
    pose0 = np.array(data["initial_state"]["pose"])
    np.testing.assert_array_equal(seen[0], pose0 + 0.01 * z[:3])
    np.testing.assert_array_equal(noisy[0].q, pose0)
    for s in noisy:
        np.testing.assert_allclose(s.e, tracking_error(s.q, s.qd), rtol=0, atol=1e-14)
    assert [s.V for s in records(controller={"perfect_state": False},
                                 sensor_noise=noise)] == [s.V for s in noisy]
    other = records(controller={"perfect_state": False}, sensor_noise={**noise, "seed": 4})
    assert other[5].V != noisy[5].V
