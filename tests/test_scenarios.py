"""Every shipped scenario on the MuJoCo robot meets its expect: bounds; the MuJoCo result
of the paper's scenario is close to the ideal model's; runs are deterministic."""

from __future__ import annotations

import functools
import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

from nh_mj.core.metric_set import Records, expect_time, offline_values
from nh_mj.io.scenario import SCENARIO_DIR, load_scenario, parse_scenario
from nh_mj.run.evaluate import checks_of
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve

SCENARIOS = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def _run(scenario):
    steps = []
    run_closed_loop(resolve(scenario), steps.append)
    return steps


@functools.cache
def _shipped(name: str) -> tuple:
    """A shipped scenario and its run, once per process (tests of one module run in one
    worker: the bounds and the floor below share the run)."""
    scenario, _ = load_scenario(SCENARIO_DIR / f"{name}.yaml")
    return scenario, _run(scenario)


@pytest.mark.parametrize("name", SCENARIOS)
def test_shipped_scenario_meets_its_expect_bounds(name, record_property):
    scenario, steps = _shipped(name)
    assert scenario.expect.max_error, f"{name} states no error bound"
    assert steps[-1].t == pytest.approx(scenario.duration)
    for check in checks_of(scenario, steps):
        record_property(check.name, check.value)
        assert check.passed, f"{name}: {check.name} = {check.value:.3e} > {check.bound:.3e}"
    # the published number (docs/studies/scenarios, the same run) reproduces: exactly on
    # the machine that made it; on another CPU numpy's kernels differ by ulps, which the
    # contracting loops keep far below 1e-6 of the error, and which may change the ideal
    # plant's step sizes: an error at the integrator's tolerance (atol 1e-12) then moves
    # by up to about ten times that
    max_e = offline_values(Records.of(steps, "completed", expect_time(scenario)))["max_e"]
    published = _published("scenarios", name, scenario.controller.kind)["max_e"]
    assert max_e == pytest.approx(published, rel=1e-6, abs=1e-11)


def _published(study: str, block: str, law: str) -> dict:
    """The metrics of law ``law``'s row in block ``block`` of a committed study."""
    doc = json.loads((SCENARIO_DIR.parent / "docs" / "studies" / study / "study.json")
                     .read_text())
    run = next(r for r in doc["runs"] if r["id"] == block)
    return next(r for r in run["rows"] if r["law"] == law)["metrics"]


def test_the_committed_scenarios_page_is_what_its_json_renders_to() -> None:
    """docs/studies/scenarios: the page equals what its study.json renders to, and that
    JSON was made from the committed study file and every scenario it reads."""
    root = SCENARIO_DIR.parent
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "study", "studies/scenarios.yaml",
                          "--check", "docs/studies/scenarios"], cwd=root, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr


def _paper(**changes):
    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data.update(changes)
    return parse_scenario(data, "fu2018_circle.yaml")


def test_mujoco_result_is_close_to_the_ideal_model():
    """Same scenario on both plants. Measured: max |p_mujoco − p_ideal| = 2.2e-3 m (at
    t = 0.57 s, in the transient), and the MuJoCo error settles at 1.2e-3 m while the ideal
    one goes to 1e-11: the gap is the soft wheel contact's sideways creep on the turn (it
    halves with the timestep, see the next test). The peak voltage (at t = 0, same state)
    agrees exactly; with μ = 1.5 the wheels do not spin at the start."""
    mj, ideal = _run(_paper()), _run(_paper(plant="ideal"))
    q_mj, q_id = np.array([s.q for s in mj]), np.array([s.q for s in ideal])
    assert len(mj) == len(ideal)
    assert np.max(np.abs(q_mj[:, :2] - q_id[:, :2])) < 5e-3
    v_mj = np.max(np.abs([s.V for s in mj]))
    v_id = np.max(np.abs([s.V for s in ideal]))
    assert v_mj == pytest.approx(v_id, abs=1e-3)
    e_id = np.max(np.abs([s.e for s in ideal if s.t >= 15.0]))
    assert e_id < 1e-8


def test_mujoco_steady_error_is_the_contact_creep_and_scales_with_the_timestep():
    """The wheel contact damping is B = 1/timestep, so the sideways creep v1 v2 dmax / B
    and the steady error it causes are proportional to the timestep (1.2e-3 m at 1 ms)."""
    tail = {}
    for dt in (1e-3, 5e-4):
        steps = _run(_paper(physics={"timestep": dt}, duration=10.0))
        tail[dt] = max(max(abs(s.e[0]), abs(s.e[1])) for s in steps if s.t >= 8.0)
    assert tail[1e-3] == pytest.approx(1.2e-3, rel=0.1)
    assert tail[1e-3] / tail[5e-4] == pytest.approx(2.0, rel=0.05)


def test_low_friction_boundary():
    """At wheel friction 0.5 the law recovers from the initial wheel spin (a shipped
    scenario); at 0.4 it loses the robot: the law assumes rolling without slip."""
    data = yaml.safe_load((SCENARIO_DIR / "low_friction.yaml").read_text())
    data["robot"]["wheel_friction"] = 0.4
    steps = _run(parse_scenario(data, "low_friction.yaml"))
    assert max(max(abs(s.e[0]), abs(s.e[1])) for s in steps if s.t >= 15.0) > 1.0


def test_same_scenario_gives_the_same_record_bit_for_bit():
    a = _run(load_scenario(SCENARIO_DIR / "sensor_noise.yaml")[0])
    b = _run(load_scenario(SCENARIO_DIR / "sensor_noise.yaml")[0])
    assert a == b  # dataclass equality: every field of every step, exact floats


def test_episodes_of_one_environment_are_identical():
    """reset() undoes the previous episode's disturbances (payload, friction)."""
    import nh_mj

    env, policy = nh_mj.load(SCENARIO_DIR / "payload_step.yaml")
    records = []
    for _ in range(2):
        steps = []
        policy.on_step = steps.append
        time_step = env.reset()
        while not time_step.last():
            time_step = env.step(policy(time_step))
        records.append(steps)
    assert records[0] == records[1]
    assert env.physics.model.body_mass[env.physics.model.name2id("payload_drop", "body")] == 3.0


def test_trailer_floor_is_the_contact_creep():
    """trailer_sine's error after 10 s is the wheel contacts' sideways creep c v θ̇
    (c = 0.99 ms, models/diffdrive/README.md) at the reference's peak speed and tractor
    yaw rate, scaled by the paper's scenario (2 m/s · 1 rad/s · c leaving 1.2e-3 m,
    asserted above): within ±25 % (the two references differ in how long the creep lasts
    at its peak). The published number (docs/studies/trailer, the same run) reproduces:
    on another CPU numpy's kernels differ by ulps in the law's sin, cos and complex
    arithmetic, which the contracting loop keeps far below 1e-6 of the error."""
    scenario, steps = _shipped("trailer_sine")
    floor = max(max(abs(c) for c in s.e) for s in steps if s.t >= 10.0)
    ref = resolve(scenario).reference.curve
    t = np.linspace(0.0, ref.period, 2001)
    speed = max(ref.sample(x).vd[0] for x in t[::40])
    creep = 0.99e-3 * speed * np.abs(ref.heading_rate(t)).max()
    assert floor == pytest.approx(creep * 1.2e-3 / (0.99e-3 * 2.0 * 1.0), rel=0.25)
    assert floor == pytest.approx(_published("trailer", "with_trailer", "fu2018_trailer")["max_e"],
                                  rel=1e-6)


def test_a_cross_law_number_reproduces():
    """docs/studies/cross_law's far start with fu2018_bounded is large_initial_error's own
    run (its block sets nothing else that moves the physics): its published max |e|
    reproduces, to the tolerance of the shipped scenarios' numbers above."""
    scenario, steps = _shipped("large_initial_error")
    max_e = offline_values(Records.of(steps, "completed", expect_time(scenario)))["max_e"]
    published = _published("cross_law", "far_start", "fu2018_bounded")["max_e"]
    assert max_e == pytest.approx(published, rel=1e-6, abs=1e-11)
