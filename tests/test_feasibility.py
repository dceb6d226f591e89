"""What a reference asks of the motors (nh_mj.core.feasibility) against closed forms, and
the warning of validate, run and compare for a reference the supply cannot drive."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from nh_mj.core import feasibility as fz
from nh_mj.core.params import MotorParams, PlantParams, RobotParams
from nh_mj.core.reference import Ellipse, Tabulated
from nh_mj.io.scenario import SCENARIO_DIR

ROOT = SCENARIO_DIR.parent
# two different motors and a robot that is not the default, so no term can hide
PARAMS = PlantParams(robot=RobotParams(m=12.0, I0=0.7, wheel_radius=0.06, half_axle=0.2),
                     motors=(MotorParams(L=4e-3, R=1.5, Ka=0.04, KN=0.06, gear=6.0),
                             MotorParams(L=6e-3, R=0.8, Ka=0.05, KN=0.05, gear=5.0)))


def nh_mj(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, timeout=300, cwd=ROOT)


@pytest.mark.parametrize("direction", [1.0, -1.0])
def test_circle_needs_exactly_the_back_emf_of_its_wheel_speeds(direction):
    """A circle of radius ρ at rate Ω: v = ρ|Ω|, yaw rate Ω, no acceleration, so the
    friction-free current is 0 and V = Ka n ω exactly, ω = (v ± E Ω)/P."""
    rho, omega = 1.7, 0.9 * direction
    d = fz.reference_demand(Ellipse(a=rho, b=rho, rate=omega).sample, 7.0, PARAMS)
    P, E = PARAMS.robot.wheel_radius, PARAMS.robot.half_axle
    v = rho * abs(omega)
    wheel = np.array([(v + E * omega) / P, (v - E * omega) / P])
    np.testing.assert_allclose(d.v, np.tile([v, omega], (len(d.t), 1)), rtol=1e-12)
    np.testing.assert_allclose(d.wheel_speed, np.tile(wheel, (len(d.t), 1)), rtol=1e-12)
    assert np.abs(d.current).max() < 1e-10 and np.abs(d.inductive).max() < 1e-10
    emf = np.array([m.Ka * m.gear for m in PARAMS.motors]) * wheel
    np.testing.assert_allclose(d.voltage, np.tile(emf, (len(d.t), 1)), rtol=1e-10, atol=1e-10)
    # above the supply by a hair: the peak is on the outer wheel, from t = 0
    supply = 0.999 * float(np.abs(emf).max())
    (x,) = fz.excesses(d, supply)
    assert (x.what, x.motor, x.first) == ("voltage", 1 if omega > 0 else 2, 0.0)
    assert x.need == pytest.approx(float(np.abs(emf).max()), rel=1e-10)
    assert fz.excesses(d, 1.001 * float(np.abs(emf).max())) == []


def test_ellipse_motion_against_its_closed_form():
    """v1 = |w| g^½, v2 = w a b / g with g = a² sin² s + b² cos² s, and their time
    derivatives, against the chained-form computation of reference_motion."""
    a, b, w, s0 = 3.0, 1.5, 0.7, 0.3
    t = np.linspace(0.0, 9.0, 301)
    v, v_dot, v_ddot = fz.reference_motion(Ellipse(a=a, b=b, rate=w, phase=s0).sample, t)
    s = s0 + w * t
    g = a * a * np.sin(s) ** 2 + b * b * np.cos(s) ** 2
    g1 = (a * a - b * b) * np.sin(2 * s) * w          # dg/dt
    g2 = 2 * (a * a - b * b) * np.cos(2 * s) * w * w  # d²g/dt²
    np.testing.assert_allclose(v[:, 0], w * np.sqrt(g), rtol=1e-12)
    np.testing.assert_allclose(v[:, 1], w * a * b / g, rtol=1e-12)
    np.testing.assert_allclose(v_dot[:, 0], w * 0.5 * g1 / np.sqrt(g), atol=1e-11)
    np.testing.assert_allclose(v_dot[:, 1], -w * a * b * g1 / g**2, atol=1e-11)
    np.testing.assert_allclose(v_ddot[:, 1], w * a * b * (2 * g1**2 / g**3 - g2 / g**2),
                               atol=1e-10)
    np.testing.assert_allclose(
        v_ddot[:, 0], w * (0.5 * g2 / np.sqrt(g) - 0.25 * g1**2 / g**1.5), atol=1e-10)


def test_accelerating_turn_needs_the_current_of_the_reduced_dynamics():
    """v1 = α t + c, v2 = Ω + β t: m v̇1 = (τ1 + τ2)/P, I0 v̇2 = E (τ1 − τ2)/P,
    τi = ni KNi Ii solved by hand; V = R I + Ka n ω (İ = 0)."""
    alpha, beta, c, omega = 0.8, 0.3, 0.5, -0.4
    t = np.linspace(0.0, 2.0, 5)
    v = np.column_stack([alpha * t + c, omega + beta * t])
    d = fz.demand(v, np.tile([alpha, beta], (5, 1)), np.zeros((5, 2)), t, PARAMS)
    r, (m1, m2) = PARAMS.robot, PARAMS.motors
    P, E = r.wheel_radius, r.half_axle
    tau_sum, tau_diff = P * r.m * alpha, P * r.I0 * beta / E
    I1 = 0.5 * (tau_sum + tau_diff) / (m1.gear * m1.KN)
    I2 = 0.5 * (tau_sum - tau_diff) / (m2.gear * m2.KN)
    np.testing.assert_allclose(d.current, np.tile([I1, I2], (5, 1)), rtol=1e-12)
    w1, w2 = (v[:, 0] + E * v[:, 1]) / P, (v[:, 0] - E * v[:, 1]) / P
    np.testing.assert_allclose(d.voltage[:, 0], m1.R * I1 + m1.Ka * m1.gear * w1, rtol=1e-12)
    np.testing.assert_allclose(d.voltage[:, 1], m2.R * I2 + m2.Ka * m2.gear * w2, rtol=1e-12)
    (x,) = fz.excesses(d, supply=1e3, current_limit=0.9 * max(abs(I1), abs(I2)))
    assert x.what == "current" and x.motor == (1 if abs(I1) > abs(I2) else 2)
    assert "A current limit" in fz.describe(d, [x]) and "motors.current_limit" in \
        fz.describe(d, [x])


def test_tabulated_motion_is_consistent_with_its_own_derivatives():
    """The derivatives of a tabulated reference's v (chained form) match v's numerical
    gradient: the same motion, differentiated two ways."""
    tt = np.arange(0.0, 10.01, 0.5)
    curve = Tabulated(t=tuple(tt), u1d=tuple(np.cos(0.48 * tt)), u2d=(0.3,) * len(tt),
                      qd0=(0.0, 0.0, 0.0))
    t = np.linspace(0.5, 9.5, 9001)
    v, v_dot, v_ddot = fz.reference_motion(curve.sample, t)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(v, dt, axis=0)[1:-1], v_dot[1:-1], atol=1e-5)
    np.testing.assert_allclose(np.gradient(v_dot, dt, axis=0)[1:-1], v_ddot[1:-1], atol=1e-3)


def test_sample_times_cover_the_run():
    t = fz.sample_times(20.0)
    assert t[0] == 0.0 and t[-1] == 20.0 and np.diff(t).max() <= fz.SAMPLE_PERIOD + 1e-12
    assert len(fz.sample_times(600.0)) == fz.MAX_SAMPLES


# ---------------------------------------------------------------- the command

def _sign_change_24v(duration: float = 20.0) -> dict:
    """The case of issue 15: a tabulated ud(t) whose heading rate changes sign, at 24 V;
    its speed grows until the back-EMF alone is above the supply (from 14.3 s)."""
    t = np.arange(0.0, 20.01, 0.5)
    return {"description": "tabulated ud(t), heading rate changing sign, 24 V",
            "duration": duration, "motors": {"supply": 24.0},
            "controller": {"kind": "kanayama"},
            "reference": {"kind": "tabulated", "pose0": [0.0, 0.0, 0.0],
                          "t": t.tolist(), "u1d": [round(math.cos(0.48 * x), 6) for x in t],
                          "u2d": [0.3] * len(t)},
            "initial_state": {"pose": [0.0, 0.0, 0.0]}}


def _fast_circle() -> dict:
    """r = 2 m at 2.5 rad/s on 24 V: the outer wheel needs 0.25·(5 + 0.625)/0.05 =
    28.125 V of back-EMF."""
    return {"description": "too fast for 24 V", "duration": 0.3, "motors": {"supply": 24.0},
            "controller": {"kind": "kanayama"},
            "reference": {"kind": "circle", "radius": 2.0, "rate": 2.5},
            "initial_state": {"pose": [2.0, 0.0, 0.0]}, "outputs": {"log": False,
                                                                   "plots": False}}


def _write(tmp_path: Path, data: dict, name: str = "x.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def _warnings(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if "warning:" in line and "reference:" in line]


def test_validate_warns_of_the_issue_reference_and_refuses_it_with_check(tmp_path):
    path = _write(tmp_path, _sign_change_24v())
    res = nh_mj("validate", str(path))
    assert res.returncode == 0, res.stderr
    (line,) = _warnings(res.stderr)
    assert line.startswith(f"nh-mj: warning: {path}: reference: needs 31.6 V at t = 20.00 s "
                           "(motor 2: back-EMF 26.2 V + R·I 5.4 V) above the 24 V supply "
                           "(from t = 14.34 s)"), line
    assert "speed 4.99 m/s" in line and "motors.supply" in line
    res = nh_mj("validate", "--check", str(path))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert res.stderr.startswith(f"nh-mj: error: {path}: reference: needs 31.6 V")
    # within its first 14 s the same table is drivable: no warning
    res = nh_mj("validate", "--check", str(_write(tmp_path, _sign_change_24v(14.0), "y.yaml")))
    assert res.returncode == 0 and not _warnings(res.stderr), res.stderr


def test_run_warns_and_run_check_refuses_before_running(tmp_path):
    path = _write(tmp_path, _fast_circle())
    res = nh_mj("run", str(path), "--check", "--no-render", "--out", str(tmp_path / "r1"))
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip() == res.stderr.strip().splitlines()[0]
    assert "reference: needs 28.1 V at t = 0.00 s (motor 1: back-EMF 28.1 V + R·I 0 V) " \
           "above the 24 V supply" in res.stderr
    assert not (tmp_path / "r1").exists()
    res = nh_mj("run", str(path), "--no-render", "--quiet", "--out", str(tmp_path / "r2"))
    assert res.returncode in (0, 1), res.stderr  # it runs (and may lose the robot)
    assert len(_warnings(res.stderr)) == 1 and (tmp_path / "r2" / "summary.json").is_file()


def test_compare_warns_once(tmp_path):
    path = _write(tmp_path, _fast_circle())
    res = nh_mj("compare", str(path), "--controllers", "kanayama,jiang_nijmeijer", "--no-log",
                "--out", str(tmp_path / "c"))
    assert res.returncode in (0, 1), res.stderr
    assert len(_warnings(res.stderr)) == 1 and "28.1 V" in res.stderr


def test_no_shipped_scenario_asks_more_than_its_motors_give():
    files = sorted(str(p.relative_to(ROOT)) for p in
                   [*(ROOT / "scenarios").glob("*.yaml"), *(ROOT / "examples").glob("*.yaml")])
    res = nh_mj("validate", "--check", *files)
    assert res.returncode == 0, res.stderr
    assert not _warnings(res.stderr), res.stderr
