"""The batched closed loop (nh_mj.sweeps) against single runs of the same scenarios
(``nh_mj.run.loop.run_closed_loop``, dm_control's Environment), one scenario per robot of
one batch: initial pose and velocity, payload, wheel friction and damping, supply, sensor
noise, model mismatch, a 500 Hz controller (2 substeps), another reference, the baseline
laws kanayama (also with sensor noise) and jiang_nijmeijer, and each kind of disturbance.

Trajectories. Both go through the closed-loop kernel (nh_mj.sim.kernel) and step with
``mj_step`` (dm_control's ``legacy_step = False``). With the scalar laws
(``vectorise=False``) the batch evaluates each law as the single run does, so its records
equal the single run's bit for bit, disturbances included. With the vectorised laws
(FuBatch, WheelSpeedBatch) the arithmetic may differ by ulps (numpy's fused complex
multiply in the Fu law's İ*, numpy's sin and cos where they are not libm's), which the
contracting loop keeps at ulps: the records agree to 1e-9 (relative to max(1, |value|)
in SI units) and so do the metrics.

Metrics, against numpy on the single run's records (nh_mj.core.metrics): max |e|, peak
|V| asked and applied, peak |I|, settling times (None for never) exactly; RMS and energy
are sums, taken in time order online and pairwise by numpy: 1e-12 relative (n·2^-53 for
n ≤ 4000 terms is 4.4e-13), the energy relative to Σ|terms|; time clipped by the supply,
the sum of the clipped control intervals, 1e-12. (Vectorised: 1e-9, and a settling time
or a clipped interval may move by one control period where |e| or V sits within ulps
of its threshold.)
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
import yaml

from nh_mj.core.metric_set import Records, offline_values
from nh_mj.core.metrics import electrical_energy, tracking_metrics
from nh_mj.core.plant import DivergenceError
from nh_mj.core.signals import signal_array
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.run.evaluate import checks_of
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve
from nh_mj.sweeps.batch import BatchRun, RobotSpec, run_batch
from nh_mj.sweeps.scenarios import batch_key, checks, robots_from_scenarios, windows_of

BASE = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
BASE["render"] = {"enabled": False}
BASE["duration"] = 0.6
CASES = {
    "paper_4s": {"duration": 4.0, "expect": {"max_error": [{"after": 2.0, "max": 1.0}],
                                             "max_current": 50.0}},
    "moving_start": {"initial_state": {"pose": [2.6, 0.4, 0.3], "velocity": [0.4, 0.3]}},
    "payload": {"robot": {"payload": {"mass": 2.0, "offset": [0.05, 0.02, 0.0]}}},
    "low_friction": {"robot": {"wheel_friction": 0.5}},
    "wheel_damping": {"robot": {"wheel_damping": 0.02}},
    "wheel_frictionloss": {"robot": {"wheel_frictionloss": 0.05, "wheel_damping": 0.005}},
    "supply_15V": {"motors": {"supply": 15.0}},
    "sensor_noise": {"controller": {"perfect_state": False},
                     "sensor_noise": {"seed": 7, "pose": [0.002, 0.002, 0.002],
                                      "velocity": [0.01, 0.01], "motor_speed": 0.2,
                                      "current": 0.02}},
    "mismatch_500Hz": {"controller": {"rate": 500.0, "model_mismatch": {"m": 1.2, "I0": 0.8}}},
    "ellipse": {"reference": {"kind": "ellipse", "a": 2.5, "b": 2.0, "rate": 1.0},
                "initial_state": {"pose": [3.5, 0.0, 0.5]}},
    "kanayama": {"controller": {"kind": "kanayama"}},
    "kanayama_noisy": {"controller": {"kind": "kanayama", "perfect_state": False},
                       "sensor_noise": {"seed": 3, "pose": [0.002, 0.002, 0.002],
                                        "motor_speed": 0.2, "current": 0.02}},
    "jiang_nijmeijer": {"controller": {"kind": "jiang_nijmeijer"},
                        "initial_state": {"pose": [3.0, 0.0, 4.0]}},
    "payload_step": {"disturbances": [{"kind": "payload_step", "t": 0.2, "mass": 3.0,
                                       "offset": [0.0, 0.1, 0.0]}]},
    "friction_change": {"disturbances": [{"kind": "friction_change", "t": 0.15,
                                          "friction": 0.3}]},
    "push": {"disturbances": [{"kind": "push", "t": 0.1, "force": [20.0, -10.0],
                               "duration": 0.05}]},
    "realism": {"motors": {"current_limit": 15.0}, "realism": [
        {"kind": "battery", "v_full": 48.0, "v_empty": 40.0, "r_internal": 0.3,
         "capacity": 0.01},
        {"kind": "driver", "r_on": 0.05, "dead_time": 1e-6},
        {"kind": "latency", "steps": 2},
        {"kind": "encoders", "cpr": 512, "window": 2},
        {"kind": "current_sensor", "noise": 0.02, "seed": 5, "bits": 12, "full_scale": 30.0,
         "cutoff": 300.0}]},
    "realism_kanayama": {"controller": {"kind": "kanayama"}, "realism": [
        {"kind": "encoders", "cpr": 256}, {"kind": "driver", "r_on": 0.1}]},
    "odometry": {"realism": [
        {"kind": "encoders", "cpr": 1024},
        {"kind": "odometry", "gyro": True, "gyro_bias": 0.01, "gyro_noise": 0.005, "seed": 4},
        {"kind": "pose_fixes", "rate": 20.0, "noise": [0.002, 0.002, 0.002], "delay": 3,
         "gain": [0.5, 0.5, 0.5]}]},
    "odometry_jiang": {"controller": {"kind": "jiang_nijmeijer"},
                       "realism": [{"kind": "odometry"}]},
}
SAMPLE_TIMES = (0.0, 0.1, 0.35, 3.0)


def _merge(base: dict, update: dict) -> dict:
    """base with update's keys, merged into base's sections (a reference is replaced)."""
    out = copy.deepcopy(base)
    for key, value in update.items():
        out[key] = (_merge(out[key], value) if isinstance(value, dict) and key != "reference"
                    and isinstance(out.get(key), dict) else value)
    return out


def _scenario(name: str, **extra):
    return parse_scenario(_merge(_merge(BASE, CASES[name]), extra), name)


@pytest.fixture(scope="module")
def scenarios() -> list:
    return [_scenario(name) for name in CASES]


@pytest.fixture(scope="module")
def single_runs(scenarios) -> list[tuple[list, list]]:
    """Each scenario's single run: its records, and its /realism records (empty where it
    has none)."""
    out = []
    for sc in scenarios:
        steps: list = []
        realism: list = []
        run_closed_loop(resolve(sc), steps.append, on_realism=realism.append)
        out.append((steps, realism))
    return out


@pytest.fixture(scope="module")
def singles(single_runs) -> list[list]:
    return [steps for steps, _ in single_runs]


@pytest.fixture(scope="module", params=[False, True], ids=["scalar", "vectorised"])
def batch(request, scenarios):
    model, robots = robots_from_scenarios(scenarios, list(CASES))
    result = run_batch(model, robots, vectorise=request.param,
                       windows=(*windows_of(scenarios), 0.3), sample_times=SAMPLE_TIMES)
    return request.param, result


def _record_at(steps: list, t: float):
    return next((s for s in steps if s.t >= t), None)


def _close(a, b, vectorised: bool) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if not vectorised:
        return bool(np.array_equal(a, b))
    return bool(np.all(np.abs(a - b) <= 1e-9 * np.maximum(1.0, np.abs(b))))


def test_sampled_states_equal_the_single_runs(batch, singles):
    vectorised, result = batch
    fields = ("q", "I", "omega", "V", "V_applied", "e")
    for name, r, steps in zip(CASES, result.robots, singles, strict=True):
        assert r.status == "completed", (name, r.reason)
        assert r.records == len(steps)
        assert r.t_end == steps[-1].t
        for ts, sample in zip(SAMPLE_TIMES, r.samples, strict=True):
            ref = _record_at(steps, ts)
            assert (sample is None) == (ref is None), (name, ts)
            if ref is not None:
                assert sample.t == ref.t
                for f in fields:
                    assert _close(getattr(sample, f), getattr(ref, f), vectorised), (name, ts, f)
        for f in fields:
            assert _close(getattr(r.last, f), getattr(steps[-1], f), vectorised), (name, f)


def test_online_metrics_equal_the_records_metrics(batch, singles):
    vectorised, result = batch
    for name, r, steps in zip(CASES, result.robots, singles, strict=True):
        t, e, V, Va, current = (signal_array(steps, n) for n in ("t", "e", "V", "V_applied",
                                                                 "I"))
        ref = tracking_metrics(t, e, Va, current)
        period = t[1] - t[0]

        def same(value, expected, rel=0.0):
            if vectorised:
                rel = max(rel, 1e-9)
            return abs(value - expected) <= rel * max(abs(expected), 1.0 if vectorised else 0)

        for w, a in enumerate(r.windows):
            sel = t >= a
            if not sel.any():  # a window after the run's end (8 s, from the base's expect)
                assert np.isnan(r.rms_e[w]).all() and np.isnan(r.max_e[w]).all()
                continue
            rms = np.sqrt(np.mean(e[sel] ** 2, axis=0))
            assert all(same(x, y, 1e-12) for x, y in zip(r.rms_e[w], rms, strict=True)), name
            assert all(same(x, y) for x, y in zip(r.max_e[w], np.max(np.abs(e[sel]), axis=0),
                                                   strict=True)), name
        assert r.rms_e[0] == pytest.approx(ref.rms_e, rel=1e-12 if not vectorised else 1e-9)
        for got, expected in zip(r.settling, (ref.settling_1e2, ref.settling_1e3),
                                 strict=True):
            if expected is None or math.isinf(expected):  # never settled
                assert got is None, name
            else:  # a 1e-13 change can move a crossing of the threshold by one sample
                assert got is not None and abs(got - expected) <= (period if vectorised
                                                                    else 0.0), name
        assert same(r.peak_V, float(np.max(np.abs(V))))
        assert same(r.peak_V_applied, ref.peak_V)
        assert same(r.peak_I, ref.peak_I)
        terms = np.sum(Va[:-1] * 0.5 * (current[:-1] + current[1:]), axis=1) * np.diff(t)
        energy = electrical_energy(t, Va, current)
        assert abs(r.energy - energy) <= (1e-9 if vectorised else 1e-12) * np.sum(np.abs(terms))
        clipped = float(np.sum(np.diff(t)[np.any(Va[:-1] != V[:-1], axis=1)]))
        if vectorised:
            assert abs(r.clipped_time - clipped) <= period  # one interval may flip at the bound
        else:
            assert r.clipped_time == pytest.approx(clipped, rel=1e-12, abs=0.0)
    # the cases exercise what they are for
    by_name = dict(zip(CASES, result.robots, strict=True))
    for name in ("sensor_noise", "kanayama_noisy", "odometry", "odometry_jiang"):
        assert by_name[name].seen_error > 1e-4, name  # noise of 2 mm, or odometry's drift
    assert by_name["paper_4s"].seen_error == 0.0 and by_name["realism"].seen_error == 0.0
    assert by_name["supply_15V"].clipped_time > 0.0 and by_name["paper_4s"].clipped_time == 0.0
    assert by_name["paper_4s"].settling[0] is not None and by_name["paper_4s"].settling[1] is None
    assert by_name["mismatch_500Hz"].records == 301


def test_the_error_of_the_pose_the_law_saw_equals_the_single_runs(batch, single_runs):
    """pose_seen_err online (the batch's accumulator) and offline (the single run's
    /realism records against its records): the same max, exactly without vectorisation
    (a max of the same numbers), to the vectorised trajectories' 1e-9 with it."""
    vectorised, result = batch
    for name, r, (steps, realism) in zip(CASES, result.robots, single_runs, strict=True):
        seen = [x.q_seen for x in realism] if realism and hasattr(realism[0], "q_seen") \
            else False
        expected = offline_values(Records.of(steps, "completed", 0.0, seen))["pose_seen_err"]
        assert _close(r.seen_error, expected, vectorised), name


def test_expect_checks_equal_the_runners(batch, scenarios, singles):
    vectorised, result = batch
    for i, (sc, steps) in enumerate(zip(scenarios, singles, strict=True)):
        expected = [(c.name, c.bound, c.value) for c in
                    checks_of(sc, steps)]
        got = checks(sc, result, i)
        assert [(n, b) for n, b, _ in got] == [(n, b) for n, b, _ in expected]
        for (_, _, value), (_, _, ref) in zip(got, expected, strict=True):
            assert (value is None) == (ref is None)
            if ref is not None:
                assert _close(value, ref, vectorised)


@pytest.mark.parametrize("vectorised", [False, True], ids=["scalar", "vectorised"])
def test_builtin_dcmotor_model_too(vectorised):
    """MuJoCo's built-in <dcmotor> (the current in data.act) in place of the plugin: a
    moving start and a payload, against their single runs."""
    scs = [_scenario(name, motors={"model": "builtin"}) for name in ("moving_start", "payload")]
    model, robots = robots_from_scenarios(scs)
    result = run_batch(model, robots, vectorise=vectorised, sample_times=(0.001, 0.3))
    for sc, r in zip(scs, result.robots, strict=True):
        steps: list = []
        run_closed_loop(resolve(sc), steps.append)
        assert r.records == len(steps)
        for sample in (*r.samples, r.last):
            ref = _record_at(steps, sample.t)
            for f in ("q", "I", "omega", "V", "e"):
                assert _close(getattr(sample, f), getattr(ref, f), vectorised), (sc, f)


def test_a_disturbance_acts_from_the_control_step_at_its_time(singles):
    """With ``mj_step`` a change made at a control step acts from that step's first
    physics step on: the record at the disturbance's time equals the undisturbed run's
    (it is taken before), the next one differs (0.1 s after the push starts, and right
    after it ends the robot still feels it through its velocity)."""
    names = list(CASES)
    plain = singles[names.index("paper_4s")]
    for name, t in (("push", 0.1), ("payload_step", 0.2), ("friction_change", 0.15)):
        steps = singles[names.index(name)]
        k = next(i for i, s in enumerate(steps) if s.t >= t - 1e-12)
        assert steps[k].q == plain[k].q and steps[k].I == plain[k].I, name
        assert steps[k + 1].q != plain[k + 1].q or steps[k + 1].I != plain[k + 1].I, name


def test_divergent_robots_stop_with_their_time_and_reason_and_the_others_go_on():
    sc = _scenario("paper_4s", duration=0.3)
    setup = resolve(sc)

    class Wild:  # asks 1e30 V, which a 1e30 V supply lets through: MuJoCo's qacc blows up
        @classmethod
        def vectorised_form(cls) -> None:  # a stand-in for a scalar Controller
            return None

        def step(self, t, q, v, current, omega):
            return type("R", (), {"V": (1e30, -1e30), "V_applied": (1e30, -1e30),
                                  "e": (0.0, 0.0, 0.0)})()

    good = RobotSpec(setup.controller, pose=(3.0, 0.0, 0.5), duration=0.3, abort_error=10.0)
    robots = [good,
              RobotSpec(setup.controller, pose=(3.0, 0.0, 0.5), duration=0.3, abort_error=0.5),
              RobotSpec(setup.controller, pose=(math.nan, 0.0, 0.5), duration=0.3),
              RobotSpec(Wild(), pose=(3.0, 0.0, 0.5), duration=0.3, supply=1e30)]
    result = run_batch(setup.model, robots)
    ok, aborted, nan, wild = result.robots
    assert ok.status == "completed" and ok.records == 301
    assert aborted.status == "diverged" and aborted.stop_time == 0.0 and aborted.records == 1
    assert "exceeds expect.abort_error = 0.5" in aborted.reason
    assert nan.status == "diverged" and nan.reason.startswith("non-finite state")
    assert wild.status == "diverged" and wild.reason.startswith("MuJoCo warning")
    assert wild.stop_time == pytest.approx(0.001) and wild.records == 1
    # the single run stops the same way, after recording that step
    steps: list = []
    with pytest.raises(DivergenceError, match=r"exceeds expect\.abort_error = 0\.5"):
        run_closed_loop(resolve(_scenario("paper_4s", duration=0.3,
                                          expect={"abort_error": 0.5})), steps.append)
    assert len(steps) == aborted.records
    # the healthy robot is unaffected by the others: the same as alone
    alone = run_batch(setup.model, [good])[0]
    assert (alone.max_e, alone.energy, alone.last) == (ok.max_e, ok.energy, ok.last)


def test_a_batch_refuses_what_one_model_cannot_hold():
    with pytest.raises(ValueError, match="plant: a batch runs the MuJoCo robot only"):
        robots_from_scenarios([_scenario("paper_4s", plant="ideal")])
    with pytest.raises(ValueError, match="differ from"):
        robots_from_scenarios([_scenario("paper_4s"),
                               _scenario("paper_4s", motors={"gear": 3.0})])
    assert batch_key(_scenario("supply_15V")) == batch_key(_scenario("payload"))
    assert batch_key(_scenario("paper_4s", motors={"gear": 3.0})) != batch_key(
        _scenario("paper_4s"))
    sc = _scenario("kanayama")
    setup = resolve(sc)
    twice = [RobotSpec(setup.controller, pose=(3.0, 0.0, 0.5))] * 2  # a stateful law shared
    with pytest.raises(ValueError, match="share a stateful controller"):
        BatchRun(setup.model, twice)
    # from scenarios, one resolve per law, and a stateful law copied for each robot
    _, robots = robots_from_scenarios([sc, _scenario("kanayama", initial_state={
        "pose": [2.9, 0.1, 0.4]})])
    assert robots[0].controller is not robots[1].controller
    _, robots = robots_from_scenarios([_scenario("payload"), _scenario("payload", duration=1)])
    assert robots[0].controller is robots[1].controller  # stateless: shared


def test_bytes_per_robot_counts_the_state_row_and_the_accumulators(scenarios):
    model, robots = robots_from_scenarios(scenarios)
    run = BatchRun(model, robots)
    sizes = run.bytes_per_robot()
    assert sizes["state row (mjSTATE_INTEGRATION)"] == 8 * run.batch.nstate
    assert sizes["expanded model fields"] > 0  # payload, friction, damping, supply
    assert sizes["online metrics"] == run.metrics.nbytes / len(robots)
    assert sizes["total"] == pytest.approx(sum(v for k, v in sizes.items() if k != "total"))
