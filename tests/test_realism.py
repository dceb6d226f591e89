"""The drive train and the sensing chain in closed loop on the MuJoCo robot (single runs;
tests/test_batch_engine.py's realism cases check that a sweep row is the same run): what
the record shows against what each element must do, the steady state of motor + driver +
battery against its closed form, and the checks of a scenario's realism section."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from scipy.optimize import fsolve

from nh_mj.io.scenario import SCENARIO_DIR, ScenarioError, parse_scenario
from nh_mj.run.loop import make_environment_and_policy, run_closed_loop
from nh_mj.run.resolve import resolve

BASE = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
BASE.update(duration=0.5, render={"enabled": False})


def _setup(**extra):
    return resolve(parse_scenario({**BASE, **extra}, "realism.yaml"), "realism.yaml")


def _records(setup) -> list:
    steps: list = []
    run_closed_loop(setup, steps.append)
    return steps


def test_latency_applies_what_the_law_asked_k_periods_earlier():
    """fu2018 sends what it asks; with a delay of 3 control periods the voltage at the
    motors (the record's V_applied) is the ask of 3 steps before, clipped to the supply,
    and zero before the first arrives."""
    steps = _records(_setup(realism=[{"kind": "latency", "steps": 3}]))
    supply = 48.0
    for k, step in enumerate(steps):
        want = (0.0, 0.0) if k < 3 else tuple(
            min(max(v, -supply), supply) for v in steps[k - 3].V)
        assert step.V_applied == want, k
    assert any(s.V != (0.0, 0.0) for s in steps[:3])  # the delay held a real ask back


def test_the_law_sees_encoder_speeds():
    """With 500-count encoders on the motor shafts, differenced over 2 periods of 1 ms,
    the motor-shaft speeds the law sees are whole multiples of 2π/(500·2·1 ms) (rad/s),
    and its body velocity is the no-slip kinematics of them."""
    setup = _setup(realism=[{"kind": "encoders", "cpr": 500, "window": 2}])
    steps = _records(setup)
    quantum = 2 * math.pi / (500 * 2 * 1e-3)
    omega = np.array([s.omega for s in steps[2:]])
    np.testing.assert_allclose(omega / quantum, np.round(omega / quantum), atol=1e-9)
    assert len(np.unique(omega)) > 20  # it moved


def test_motor_driver_and_battery_reach_their_closed_form_steady_state():
    """Constant 12 V asked of both motors of the robot with wheel damping b, through a
    driver (R_on, dead time) on a battery (V_oc, R_int): it rolls straight, and after
    15 electromechanical time constants current, wheel speed and bus voltage solve

        n KN I = b ω,   V − 2 R_on I − f t_d V_bus = R I + Ka n ω,
        V_bus = V_oc(SoC) − R_int · 2 (V/V_bus) I,

    (fsolve). 1e-3 relative: the rolling radius is P less half the contact's penetration
    (tests/test_robot_model.py's motor balance, 3e-4), and the SoC falls by < 1e-5."""
    setup = _setup(duration=3.0, robot={"wheel_damping": 0.02},
                   initial_state={"pose": [0.0, 0.0, 0.0]},
                   realism=[{"kind": "driver", "r_on": 0.1, "dead_time": 2e-6},
                            {"kind": "battery", "v_full": 48.0, "v_empty": 40.0,
                             "r_internal": 0.5, "capacity": 5.0, "soc0": 0.5}])
    env, _ = make_environment_and_policy(setup)
    env.reset()
    while not env.step(np.array([12.0, 12.0])).last():
        pass
    physics = env.physics
    motor = setup.true_params.motors[0]
    n, R, Ka, KN = motor.gear, motor.R, motor.Ka, motor.KN
    b, f_td, v_oc = 0.02, 20e3 * 2e-6, 40.0 + 8.0 * 0.5

    def equations(x):
        current, w, bus = x
        return [n * KN * current - b * w,
                12.0 - 0.2 * current - f_td * bus - (R * current + Ka * n * w),
                bus - v_oc + 0.5 * 2.0 * (12.0 / bus) * current]

    current, w, bus = fsolve(equations, [0.1, 10.0, 44.0], xtol=1e-12)
    assert np.abs(equations([current, w, bus])).max() < 1e-9
    np.testing.assert_allclose(physics.motor_currents(), [current, current], rtol=1e-3)
    np.testing.assert_allclose(physics.wheel_speeds(), [w, w], rtol=1e-3)
    signals = env.task.drive_signals
    assert signals["V_bus"][0] == pytest.approx(bus, rel=1e-3)
    assert bus < v_oc - 0.01  # the sag is there, and measured
    assert abs(physics.body_velocity()[1]) < 1e-6


def test_coulomb_and_viscous_shaft_friction_reach_their_closed_form_steady_state():
    """Constant 12 V on both motors of the robot with wheel shafts of viscous damping b and
    dry friction τ_c (``robot.wheel_frictionloss``, MuJoCo's joint frictionloss): it rolls
    straight and settles where n KN I = b ω + τ_c and V = R I + Ka n ω, a linear system
    solved here in closed form. The dry friction's constraint force saturates at τ_c
    while the wheel turns, so the balance is exact but for the rolling radius (1e-3, as
    above)."""
    b, tau = 0.02, 0.05
    setup = _setup(duration=3.0, robot={"wheel_damping": b, "wheel_frictionloss": tau},
                   initial_state={"pose": [0.0, 0.0, 0.0]})
    env, _ = make_environment_and_policy(setup)
    env.reset()
    while not env.step(np.array([12.0, 12.0])).last():
        pass
    motor = setup.true_params.motors[0]
    n, R, Ka, KN = motor.gear, motor.R, motor.Ka, motor.KN
    w = (12.0 - R * tau / (n * KN)) / (R * b / (n * KN) + Ka * n)
    current = (b * w + tau) / (n * KN)
    np.testing.assert_allclose(env.physics.motor_currents(), [current, current], rtol=1e-3)
    np.testing.assert_allclose(env.physics.wheel_speeds(), [w, w], rtol=1e-3)
    # without the dry friction the current would be 10 tolerances away: it is measured
    viscous = b * 12.0 / (R * b + Ka * KN * n * n)
    assert abs(current - viscous) > 10 * 1e-3 * current


def test_a_battery_above_the_supply_is_refused_in_one_line():
    with pytest.raises(ScenarioError, match=r"realism\[0\]\.v_full: 60 V is above the "
                       r"supply, 48 V .*set motors.supply to at least it"):
        _setup(realism=[{"kind": "battery", "v_full": 60.0, "v_empty": 40.0,
                         "capacity": 1.0}])
    with pytest.raises(ScenarioError, match=r"realism: not part of plant 'ideal'"):
        parse_scenario({**BASE, "plant": "ideal", "realism": [{"kind": "latency"}]}, "x.yaml")


BAD = {
    "unknown kind": ([{"kind": "flux_capacitor"}], "realism[0].kind: must be 'battery', "
                                                   "'current_sensor', 'driver', 'encoders', "
                                                   "'latency', 'odometry', 'pose_fixes', "
                                                   "got 'flux_capacitor'"),
    "fixes without odometry": ([{"kind": "pose_fixes"}],
                               "realism[0].kind: 'pose_fixes' works on 'odometry'; add "
                               "{kind: odometry} to realism"),
    "fix noise out of range": ([{"kind": "odometry"}, {"kind": "pose_fixes",
                                                       "noise": [0.1, -1.0, 0.0]}],
                               "realism[1].noise[1]: must be >= 0, got -1.0"),
    "unknown key": ([{"kind": "encoders", "cpr": 64, "bits": 8}],
                    "realism[0].bits: unknown key"),
    "given twice": ([{"kind": "latency"}, {"kind": "latency", "steps": 2}],
                    "realism[1].kind: 'latency' is given twice (each element at most once)"),
    "non-finite": ([{"kind": "driver", "r_on": float("nan")}],
                   "realism[0].r_on: must be a finite number, got nan"),
    "out of range": ([{"kind": "current_sensor", "gain_error": 2.0}],
                     "realism[0].gain_error: must be <= 0.5, got 2.0"),
    "empty battery": ([{"kind": "battery", "v_full": 12.0, "v_empty": 13.0, "capacity": 1.0}],
                      "realism[0].v_empty: 13 V must be below v_full = 12 V"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_a_bad_realism_section_is_one_line_and_exit_2(tmp_path, case):
    """As a user meets it: `nh-mj validate` in a subprocess, one line naming the file and
    the key, exit 2, no traceback."""
    import subprocess
    import sys

    realism, expected = BAD[case]
    path = tmp_path / "x.yaml"
    path.write_text(yaml.safe_dump({**BASE, "realism": realism}))
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "validate", str(path)],
                         capture_output=True, text=True, timeout=120)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert lines[0].startswith(f"nh-mj: error: {path}: {expected}"), lines[0]


def test_the_documented_examples_are_valid_scenarios():
    """Each YAML example of docs/realism.md, merged into the paper's scenario, validates
    and names the elements it shows (a YAML 1.1 trap, such as a key ``on`` read as the
    boolean true, would fail here)."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "realism.md").read_text()
    blocks = re.findall(r"```yaml\n(.*?)```", text, re.S)
    assert len(blocks) >= 2
    for block in blocks:
        example = yaml.safe_load(block)
        data = {**BASE, **example, "motors": {**BASE.get("motors", {}),
                                              **example.get("motors", {})}}
        scenario = parse_scenario(data, "docs/realism.md")
        assert [e.kind for e in scenario.realism] == [e["kind"] for e in example["realism"]]
