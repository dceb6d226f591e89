"""The tractor–trailer through the testbed's runners (issue 20): the chained reference as
a curve for every law, the registered law fu2018_trailer in the single run and the batch,
the placement and read-out of the trailers, what validation refuses, the log and viewer.

Frames and units as nh_mj.core.trailer: world frame, SI, θ = 0 faces +y (a unit of
heading θ drives along (−sin θ, cos θ)); φ_i = θ_(i−1) − θ_i the hitch angles.

Independent computations: closed-form derivatives of the elementary functions (for the
jets); the complex step of the inverse chained transformation (the reference's velocity);
central differences with their truncation bound (its higher derivatives); the trailer law
and plant called directly (the registered kind on the ideal plant); the single run (the
batch engine, bit for bit); MuJoCo's own body velocities (the placement); the train's
kinetic energy (what its reference asks of the motors). The MuJoCo floor of the shipped
scenario is tests/test_scenarios.py's (it shares that run).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import subprocess
import sys

import mujoco
import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from rerun.chunk import RrdReader

from nh_mj.core import feasibility
from nh_mj.core.jet import Jet
from nh_mj.core.plant import DivergenceError
from nh_mj.core.trailer import TrailerTrain
from nh_mj.core.trailer_law import TrailerLaw
from nh_mj.core.trailer_plant import TrailerPlant, initial_state, simulate
from nh_mj.core.trailer_reference import ChainedSine, TrainReference
from nh_mj.io import mcap_log
from nh_mj.io.rerun_view import mcap_to_rrd
from nh_mj.io.scenario import SCENARIO_DIR, ScenarioError, parse_scenario
from nh_mj.run.loop import make_environment_and_policy, run_closed_loop
from nh_mj.run.resolve import initial_train_state, reference_warning, resolve
from nh_mj.run.run import run_scenario
from nh_mj.sim import robot_model as rm
from nh_mj.sweeps.batch import run_batch
from nh_mj.sweeps.scenarios import robots_from_scenarios

H = 1e-20  # complex step
BASE = yaml.safe_load((SCENARIO_DIR / "trailer_sine.yaml").read_text())
BASE["render"] = {"enabled": False}
BASE.pop("expect")


def _scenario(**changes):
    data = copy.deepcopy(BASE)
    for key, value in changes.items():
        node = data
        *path, last = key.split(".")
        for seg in path:
            node = node.setdefault(seg, {})
        node[last] = value
    return parse_scenario(data, "trailer_sine.yaml")


# ------------------------------------------------------------------------- jets

def _atan_derivatives(t: float) -> list[float]:
    """arctan and its derivatives 1..5 at t, in closed form."""
    s = 1.0 + t * t
    return [math.atan(t), 1 / s, -2 * t / s**2, (6 * t * t - 2) / s**3,
            24 * t * (1 - t * t) / s**4, 24 * (5 * t**4 - 10 * t * t + 1) / s**5]


def _tan_derivatives(t: float) -> list[float]:
    """tan and its derivatives 1..4 at t, as polynomials in T = tan t."""
    T = math.tan(t)
    s = 1 + T * T
    return [T, s, 2 * T * s, 2 * s * (1 + 3 * T * T), 8 * T * s * (2 + 3 * T * T)]


@pytest.mark.parametrize("t0", [-0.8, 0.37, 1.1])
def test_jets_give_exact_derivatives(t0: float) -> None:
    """Order-4 jets of sin(2t), tan t, arctan t, 1/(1 + t²) (= arctan', a quotient) and
    sin(2t)·tan t (by Leibniz on the closed forms) against closed forms. Tolerance
    1e-13 (|value| + 1): each coefficient is a few dozen roundings of terms of that
    size (the largest derivative here is |tan''''(1.1)| ≈ 3e3, its coefficient 130)."""
    t = Jet.variable(t0, 4)
    sin2 = [2**k * math.sin(2 * t0 + k * math.pi / 2) for k in range(5)]
    tan_, atan_ = _tan_derivatives(t0), _atan_derivatives(t0)
    leibniz = [sum(math.comb(k, j) * sin2[j] * tan_[k - j] for j in range(k + 1))
               for k in range(5)]
    cases = {"sin": (np.sin(2.0 * t), sin2), "tan": (np.tan(t), tan_),
             "arctan": (np.arctan(t), atan_[:5]), "quotient": (1.0 / (1.0 + t * t), atan_[1:]),
             "product": (np.sin(2.0 * t) * np.tan(t), leibniz)}
    for name, (jet, exact) in cases.items():
        got = jet.derivatives() / np.array([math.factorial(k) for k in range(5)])
        want = np.array(exact) / np.array([math.factorial(k) for k in range(5)])
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * (np.abs(want).max() + 1),
                                   err_msg=name)


# ------------------------------------------------------------- the reference as a curve

REFERENCES = {1: TrainReference(ChainedSine(4, 0.6, 0.2, 0.6, 0.3, -0.1), TrailerTrain((0.5,))),
              2: TrainReference(ChainedSine(5, 0.8, 0.15, 0.7, 0.0, 0.2),
                                TrailerTrain((0.5, 0.4)))}
TIMES = (0.0, 1.3, 4.7, 8.2)


@pytest.mark.parametrize("k", [1, 2])
def test_reference_pose_and_velocity_are_the_trains(k: int) -> None:
    """The curve's pose is the tractor's on the chained reference (from_chained); its
    velocity (v0, ω0) is the complex step of that pose along t, which also has no side
    slip (the tractor's heading is its path's direction). 1e-13 relative to the speed:
    the jets and the complex step each round a few dozen terms of that size."""
    ref = REFERENCES[k]
    for t in TIMES:
        s = ref.sample(t)
        q = ref.state(t)
        q_dot = ref.train.from_chained(ref.chained.states(np.asarray(t + 1j * H))).imag / H
        th = q[2]
        np.testing.assert_allclose(s.qd, q[:3], rtol=0, atol=1e-14 * (1 + np.abs(q[:3]).max()))
        forward = -q_dot[0] * math.sin(th) + q_dot[1] * math.cos(th)
        side = q_dot[0] * math.cos(th) + q_dot[1] * math.sin(th)
        scale = 1e-13 * abs(forward)
        assert abs(side) < scale
        assert s.vd[0] == pytest.approx(forward, abs=scale)
        assert s.vd[1] == pytest.approx(q_dot[2], abs=scale)
        assert ref.heading_rate(np.array([t]))[0] == pytest.approx(q_dot[2], abs=scale)


@pytest.mark.parametrize("k", [1, 2])
def test_reference_higher_derivatives_by_central_differences(k: int) -> None:
    """u̇d and üd (the robot's chained inputs, from the path's derivatives 1..4) against
    central differences of ud and u̇d with h = 1e-4 s: truncation h²/6 |f'''|, below
    2e-9 · 100 for these references (their inputs' third derivatives are below 100,
    checked by the same differences one level up), rounding eps |f| / h ~ 1e-11: 3e-7."""
    ref = REFERENCES[k]
    h = 1e-4
    for t in TIMES[1:]:
        lo, mid, hi = ref.sample(t - h), ref.sample(t), ref.sample(t + h)
        for i in range(2):
            assert mid.ud_dot[i] == pytest.approx((hi.ud[i] - lo.ud[i]) / (2 * h), abs=3e-7)
            assert mid.ud_ddot[i] == pytest.approx((hi.ud_dot[i] - lo.ud_dot[i]) / (2 * h),
                                                   abs=3e-7)
            third = (hi.ud_ddot[i] - lo.ud_ddot[i]) / (2 * h)
            assert abs(third) < 100.0


def test_reference_refuses_a_train_driving_backwards() -> None:
    with pytest.raises(ValueError, match="must drive forward"):
        TrainReference(ChainedSine(4, -0.5), TrailerTrain((0.5,)))
    with pytest.raises(ValueError, match="chained order 5"):
        TrainReference(ChainedSine(5, 0.5), TrailerTrain((0.5,)))
    # (A/w)(c/w)² = 1e-3 · (1e4)² = 1e5: allowed; at c/w = 1e5 it is 1e7: refused
    TrainReference(ChainedSine(4, 1.0, 1e-7, 1e-4), TrailerTrain((0.5,)))
    with pytest.raises(ValueError, match="lower the amplitude"):
        TrainReference(ChainedSine(4, 10.0, 1e-7, 1e-4), TrailerTrain((0.5,)))


# ------------------------------------------------------------- validation and resolve

@pytest.mark.parametrize(("changes", "key", "words"), [
    ({"robot.model": "diffdrive"}, "robot.model", "tows none"),
    ({"reference": {"kind": "circle", "radius": 2.0, "rate": 1.0}}, "reference",
     "chained_sine"),
    ({"reference.d": [0.6]}, "reference.d", "set reference.d"),
    ({"initial_state.hitch": [0.1, 0.1]}, "initial_state.hitch", "towing 1 trailer"),
    ({"initial_state.pose": [0.0, 0.3, 1.7]}, "initial_state", "last trailer heading"),
    ({"initial_state.hitch": [1.6]}, "initial_state.hitch[0]", "must be < 1.5708"),
    ({"reference.speed": -0.5}, "reference.speed", "must be > 0"),
    ({"controller.kind": "fu2018"}, "reference", "kanayama"),
])
def test_validation_refuses_what_the_train_cannot_do(changes, key, words) -> None:
    """One line naming the file and the key: a law of the train on a robot without
    trailers, a reference that is not the train's (or of another train), a hitch list
    of another length, a start on the far side of the singular set (θ1 = 1.7 rad), a
    jackknifed hitch, a train driving backwards; and the robot's own Assumption 1 on the
    tractor's heading rate, which a snaking train's changes sign (kanayama needs none)."""
    with pytest.raises(ScenarioError) as info:
        resolve(_scenario(**changes), "trailer_sine.yaml")
    message = str(info.value)
    assert message.startswith(f"trailer_sine.yaml: {key}:"), message
    assert words in message and "\n" not in message


def test_resolve_gives_the_tractor_and_its_trailers() -> None:
    """The law's model is the tractor (models/diffdrive's parameters) and the trailer of
    the MJCF (tests/test_trailer_model.py checks those against the README); the LMI of
    order 4 for the band of u1d."""
    setup = resolve(_scenario())
    law = setup.controller
    assert law.trailers == 1 and law.design.n == 4
    assert law.design.D == 0.6 and pytest.approx(0.15) == law.design.T
    assert setup.true_params.robot == rm.robot_params(rm.load_model())
    assert setup.trailers == rm.trailer_params(setup.model)
    assert law.model.trailers == setup.trailers


# ------------------------------------------------------------- what the reference asks

def test_train_demand_is_the_trains_power_and_the_robots_without_mass() -> None:
    """What the train's reference asks of the motors (nh_mj.core.feasibility.train_demand):
    the wheel torques' power equals the rate of the train's kinetic energy (the complex
    step of TrailerPlant.kinetic_energy along q̇, v̇: no subtraction), to 1e-12 of the
    largest power; with massless trailers it is the robot's own demand (the same
    products, to 1e-15); İ against central differences of I at h = 1 ms (truncation
    h²/6 times the third derivative of I, below 10 A/s³ here: 2e-6 A/s)."""
    ref = REFERENCES[1]
    setup = resolve(_scenario())
    plant = TrailerPlant(setup.true_params, setup.trailers)
    t = np.linspace(0.5, 3.25, 2751)
    d = feasibility.train_demand(ref.sample, ref.state, t, plant)
    q, v = ref.state(t), d.v
    q_dot = ref.train.qdot(q, v)
    energy_rate = plant.kinetic_energy(q + 1j * H * q_dot, v + 1j * H * d.v_dot).imag / H
    b = np.array([m.gear * m.KN for m in plant.params.motors])
    power = np.sum(b * d.current * d.wheel_speed, axis=1)
    np.testing.assert_allclose(power, energy_rate, rtol=0, atol=1e-12 * np.abs(power).max())
    assert np.abs(power).max() > 0.1  # the trailers do load the motors
    current_rate = (d.current[2:] - d.current[:-2]) / (t[2] - t[0])
    L = np.array([m.L for m in plant.params.motors])
    np.testing.assert_allclose(d.inductive[1:-1] / L, current_rate, rtol=0, atol=2e-6)
    light = TrailerPlant(setup.true_params, tuple(
        dataclasses.replace(tr, m_t=0.0, J_t=0.0) for tr in setup.trailers))
    alone = feasibility.demand(*feasibility.reference_motion(ref.sample, t), t,
                               setup.true_params)
    np.testing.assert_allclose(feasibility.train_demand(ref.sample, ref.state, t, light).voltage,
                               alone.voltage, rtol=1e-15, atol=1e-15)


def test_a_supply_too_low_for_the_train_is_reported() -> None:
    """nh-mj's feasibility warning, for the train's reference: one line naming the file
    and the reference, with the voltage the train needs above the supply."""
    sc = _scenario(**{"motors.supply": 2.0})
    warning = reference_warning(sc, "trailer_sine.yaml")
    assert warning is not None and warning.startswith("trailer_sine.yaml: reference: needs ")
    assert "above the 2 V supply" in warning and "\n" not in warning
    assert reference_warning(_scenario(), "trailer_sine.yaml") is None


# ------------------------------------------------------------------- the ideal plant

def test_registered_law_on_the_ideal_plant_is_the_trailer_law() -> None:
    """The kind through nh-mj's runner (plant: ideal) and TrailerLaw on TrailerPlant called
    directly, from the same start: the same voltages and chained errors bit for bit (the
    same operations on the same floats); the record's q, qd, e are the tractor's."""
    sc = _scenario(plant="ideal", duration=0.3, **{"initial_state.hitch": [0.2]})
    setup = resolve(sc)
    steps: list = []
    run_closed_loop(setup, steps.append)
    plant = TrailerPlant(setup.true_params, setup.trailers, supply=setup.supply)
    law = TrailerLaw(plant, setup.reference.curve.chained, sc.controller.rate,
                     sc.controller.options_of("fu2018_trailer"), setup.controller.design)
    direct = simulate(plant, law, initial_state(initial_train_state(sc, 1)), sc.duration,
                      sc.controller.rate)
    assert len(steps) == len(direct.steps)
    assert np.array_equal(np.array([s.V for s in steps]), direct.signal("V"))
    assert np.array_equal(np.array([s.y for s in steps]), direct.signal("y"))
    np.testing.assert_array_equal(np.array([s.q for s in steps]), direct.states[:, :3])
    qd = np.array([setup.reference.curve.state(s.t)[:3] for s in steps])
    assert np.array_equal(np.array([s.qd for s in steps]), qd)
    assert np.array_equal(np.array([s.trailer_theta for s in steps])[:, 0], direct.states[:, 3])


# ------------------------------------------------------------------- MuJoCo: placement

def test_placement_rolls_every_wheel_without_side_slip() -> None:
    """A train placed at hitch 0.3 rad moving at (0.5 m/s, 0.2 rad/s): MuJoCo's own body
    velocities show the trailer's heading θ0 − φ, its axle midpoint moving along its
    heading only, and its wheels rolling (contact points at rest). 1e-12 m/s: the
    kinematics' roundings on speeds of 1 m/s."""
    sc = _scenario(**{"initial_state.hitch": [0.3], "initial_state.velocity": [0.5, 0.2]})
    env, _ = make_environment_and_policy(resolve(sc))
    env.reset()
    m, d = env.physics.model.ptr, env.physics.data.ptr
    mujoco.mj_forward(m, d)
    theta0 = sc.initial_state.pose[2]
    body = m.body("trailer1").id
    quat = d.xquat[body]
    heading = 2 * math.atan2(quat[3], quat[0])
    assert heading == pytest.approx(theta0 - 0.3, abs=1e-12)
    vel = np.zeros(6)
    axle = 0.5 * (d.xpos[m.body("trailer1_wheel_right").id]
                  + d.xpos[m.body("trailer1_wheel_left").id])
    offset = axle - d.xipos[body]  # the axle midpoint is the trailer's CoM
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    v_axle = vel[3:] + np.cross(vel[:3], offset)
    assert np.hypot(*offset[:2]) < 1e-12
    side = v_axle[0] * math.cos(heading) + v_axle[1] * math.sin(heading)
    assert abs(side) < 1e-12
    for side_name in ("right", "left"):
        wheel = m.body(f"trailer1_wheel_{side_name}").id
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, wheel, vel, 0)
        contact = np.array([0.0, 0.0, -rm.trailer_wheel_radius(m, 1)])  # below the hub
        v_contact = vel[3:] + np.cross(vel[:3], contact)
        assert np.abs(v_contact[:2]).max() < 1e-12, side_name


# --------------------------------------------------------- the batch is the single run

def test_batch_rows_equal_the_single_runs() -> None:
    """Three robots on the one-trailer model in one batch (robot by robot, the laws'
    scalar forms, then the vectorised ones): the law of the train from two hitch angles,
    and kanayama (a robot's law, unaware of the trailer) tracking the tractor's path.
    Robot by robot each equals its single run bit for bit (the kernel is shared);
    vectorised, to 1e-9 relative to max(1, |value|) (numpy may pick other SIMD kernels
    for arrays of N robots than of one on another CPU: ulps, which the contracting loop
    keeps at ulps, as tests/batch_twins.py's engine_agrees allows)."""
    scenarios = [_scenario(duration=1.0, **{"initial_state.hitch": [0.2]}),
                 _scenario(duration=1.0, **{"initial_state.hitch": [-0.4]}),
                 _scenario(duration=1.0, **{"controller.kind": "kanayama"})]
    singles = []
    for sc in scenarios:
        steps: list = []
        run_closed_loop(resolve(sc), steps.append)
        singles.append(steps)
    model, robots = robots_from_scenarios(scenarios)
    for vectorise in (False, True):
        result = run_batch(model, robots, vectorise=vectorise)
        for steps, r in zip(singles, result.robots, strict=True):
            assert r.status == "completed" and r.records == len(steps)
            max_e = np.abs([s.e for s in steps]).max(axis=0)
            pairs = [(getattr(r.last, name), getattr(steps[-1], name))
                     for name in ("q", "V", "V_applied", "I", "omega", "e")]
            pairs.append((r.max_e[0], max_e))
            for got, want in pairs:
                got, want = np.asarray(got, float), np.asarray(want, float)
                if vectorise:
                    assert np.all(np.abs(got - want) <= 1e-9 * np.maximum(1.0, np.abs(want)))
                else:
                    assert np.array_equal(got, want)


def test_a_train_leaving_the_chained_domain_stops_as_diverged() -> None:
    """Where the state is on the singular set the law has no chained coordinates: it
    asks NaN and says why. A 300 N sideways push on the tractor (from hitch 1.2 rad)
    jackknifes the trailer: the run stops there as diverged with that reason, in the
    single run and in the batch alike (at the same control step)."""
    law = resolve(_scenario()).controller
    step = law.step(0.0, (0.0, 0.3, 1.7, 1.7), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    assert all(math.isnan(v) for v in step.V)
    assert "last trailer heading θ1 = 1.7" in law.problem
    law.step(0.0, (0.0, 0.3, 0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    assert law.problem is None
    sc = _scenario(duration=1.0, **{"initial_state.hitch": [1.2], "disturbances": [
        {"kind": "push", "t": 0.3, "force": [300.0, 0.0], "duration": 0.3}]})
    steps: list = []
    with pytest.raises(DivergenceError) as info:
        run_closed_loop(resolve(sc), steps.append)
    reason = str(info.value)
    assert reason.startswith("non-finite voltage at t = ")
    assert "outside the chained form's domain: hitch angle θ0 − θ1" in reason
    model, robots = robots_from_scenarios([sc])
    row = run_batch(model, robots).robots[0]
    assert (row.status, row.reason, row.records) == ("diverged", reason, len(steps))


# ------------------------------------------------------------------ the log and Rerun

def test_log_holds_the_trailers_and_rerun_shows_them(tmp_path) -> None:
    """run.mcap of a two-trailer run: the law's records (n = 5 sizes) read back equal the
    run's; /trailers/pose holds each trailer's axle midpoint and heading at the pose
    rate; Rerun's conversion draws them on the x-y view (/xy/trailers)."""
    data = yaml.safe_load((SCENARIO_DIR / "trailer2_line_ideal.yaml").read_text())
    data.update(plant="mujoco", duration=0.2)
    data["controller"]["rate"] = 1000.0
    data.pop("expect")
    sc = parse_scenario(data, "trailer2")
    result = run_scenario(sc, "trailer2", tmp_path, progress=False)
    logged = mcap_log.read_steps(tmp_path / "run.mcap")
    assert len(logged) == len(result.steps)
    for a, b in zip(logged, result.steps, strict=True):
        for name in ("t", "q", "trailer_theta", "hitch", "trailer_xy", "y"):
            assert getattr(a, name) == getattr(b, name), name
    assert len(result.steps[0].y) == 5 and len(result.steps[0].trailer_xy) == 4
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f)
        poses = [m for _, ch, m in reader.iter_messages(topics=[mcap_log.TRAILERS_POSE_TOPIC])]
    assert len(poses) == 21  # every 10 ms of 0.2 s, both ends
    rrd = tmp_path / "run.rrd"
    mcap_to_rrd(tmp_path, rrd)
    entities = {chunk.entity_path for chunk in RrdReader(rrd).stream()}
    assert "/xy/trailers" in entities


# ------------------------------------------------------------------ the study page

ROOT = SCENARIO_DIR.parent
STUDY, PAGE = ROOT / "studies" / "trailer.yaml", ROOT / "docs" / "studies" / "trailer"


def test_the_committed_trailer_page_is_what_its_json_renders_to() -> None:
    """docs/studies/trailer: the page equals what its study.json renders to, and that
    JSON was made from the committed study file and the scenarios it reads."""
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "study", str(STUDY), "--check",
                          str(PAGE)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr


def test_trailer_study_short_form_runs_every_block(tmp_path) -> None:
    """The short form (CI's): every block runs and yields rows, the refused law says why."""
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "study", str(STUDY), "--short",
                          "--out", str(tmp_path / "page"), "--runs", str(tmp_path / "runs")],
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    doc = json.loads((tmp_path / "page" / "study.json").read_text())
    rows = {r["id"]: r["rows"] for r in doc["runs"]}
    assert list(rows) == ["with_trailer", "without_trailer", "hitch_roa", "ideal_sine",
                          "ideal_line"]
    assert all(rows.values())
    refused = [r for r in rows["without_trailer"] if r["law"] == "fu2018_trailer"]
    assert refused[0]["status"] == "refused" and "tows none" in refused[0]["message"]
    assert all(r["status"] == "completed" for b, rs in rows.items() for r in rs
               if r["law"] != "fu2018_trailer" or b != "without_trailer")
