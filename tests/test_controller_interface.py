"""The controller interface: records made from declarations, the registry, a user's law
brought by a plugin file, and logs of nh-mj 0.1 read back as fu2018 records."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from stored_records import assert_records_close, tolerances

from nh_mj.core.controllers import REGISTRY, controller_class, register
from nh_mj.core.controllers.base import ControllerContext
from nh_mj.core.controllers.fu2018 import FuController
from nh_mj.core.controllers.fu2018_torque import FuTorqueController
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import Ellipse, make_reference
from nh_mj.core.signals import COMMON_SIGNALS, Signal, record_type, tracking_error
from nh_mj.io.mcap_log import read_steps, stored_signals
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
LEGACY_LOG = Path(__file__).with_name("data") / "fu2018_v0.1.mcap"


def test_record_is_the_common_signals_then_the_declared_diagnostics():
    names = [s.name for s in FuController.Record.SIGNALS]
    assert names[:len(COMMON_SIGNALS)] == ["t", "q", "qd", "e", "V", "V_applied", "I", "omega"]
    assert names[len(COMMON_SIGNALS):] == [s.name for s in FuController.diagnostics]
    assert [f for f in FuController.Record.__dataclass_fields__] == names
    lyap = FuController.Record.SIGNALS[-1]
    assert lyap.element_names == ("lyapunov.V2", "lyapunov.V1", "lyapunov.V_eps",
                                  "lyapunov.V_zeta", "lyapunov.Vf")
    assert FuController.Record is not FuTorqueController.Record


def test_a_diagnostic_may_not_shadow_a_common_signal():
    with pytest.raises(ValueError, match=r"\['V'\] are declared twice"):
        record_type("Bad", (Signal("V", 2, "V", "clash"),))


def test_tracking_error_wraps_the_heading_to_the_nearest_turn():
    e = tracking_error((1.0, 2.0, 3.0 + 4 * math.pi), (0.5, 1.0, -3.0))
    assert e[:2] == (0.5, 1.0)
    assert e[2] == pytest.approx(6.0 - 2 * math.pi, abs=1e-12)  # not 6 + 4π
    assert -math.pi <= e[2] <= math.pi


def test_registry_refuses_an_unknown_kind_and_a_second_law_of_one_kind():
    with pytest.raises(KeyError, match=r"unknown controller kind 'nope'; known: .*fu2018"):
        controller_class("nope")

    class Impostor(FuController):
        kind = "fu2018"

    with pytest.raises(ValueError, match="'fu2018' is registered already"):
        register(Impostor)
    assert REGISTRY["fu2018"] is FuController


def test_torque_law_is_the_static_inversion_of_the_same_desired_current():
    """fu2018_torque's V = R I* + Ka ω with fu2018's I* (same kinematic and dynamic
    levels): checked on random states against the actuator-level law's own record."""
    params = PlantParams()
    reference = make_reference(Ellipse(a=2.0, b=1.5, rate=1.0))
    fu = FuController(ControllerContext(params, reference))
    torque = FuTorqueController(ControllerContext(params, reference))
    rng = np.random.default_rng(3)
    motors = params.motors
    for _ in range(20):
        t = float(rng.uniform(0, 6))
        q = tuple(rng.normal(0, 1.5, 3).tolist())
        v = tuple(rng.normal(0, 0.5, 2).tolist())
        cur = tuple(rng.normal(0, 3, 2).tolist())
        om = tuple(rng.normal(0, 20, 2).tolist())
        a, b = fu.step(t, q, v, cur, om), torque.step(t, q, v, cur, om)
        assert b.I_star == pytest.approx(a.I_star, rel=1e-13, abs=1e-12)
        for i in range(2):
            assert b.V[i] == pytest.approx(motors[i].R * a.I_star[i] + motors[i].Ka * om[i],
                                           rel=1e-13, abs=1e-12)
        assert b.e == a.e and b.qd == a.qd


def test_legacy_log_reads_back_as_the_same_fu2018_records():
    """tests/data/fu2018_v0.1.mcap was written by nh-mj 0.1 (schema nh_mj.ControlStep,
    lyapunov as a plain 5-vector) for the paper's scenario on the ideal plant, 0.05 s, on
    another machine. Read back, it is the fu2018 record type, and equal to a run of
    today's code within the tolerance that ulps times the closed loop's conditioning over
    those 51 steps give (tests/stored_records.py); bit for bit only on one machine."""
    logged = read_steps(LEGACY_LOG)
    kind, signals, schema = stored_signals(LEGACY_LOG)
    assert (kind, schema) == ("fu2018", "nh_mj.ControlStep")
    assert signals == FuController.Record.SIGNALS
    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data.update(duration=0.05, plant="ideal")
    data.pop("render")

    def run(pose: tuple[float, float, float]) -> list:
        steps: list = []
        start = {**data, "initial_state": {**data["initial_state"], "pose": list(pose)}}
        run_closed_loop(resolve(parse_scenario(start, "x.yaml")), steps.append)
        return steps

    pose = tuple(data["initial_state"]["pose"])
    steps = run(pose)
    assert len(logged) == len(steps) == 51
    tol = tolerances(run, pose)
    assert_records_close(logged, steps, tol)
    assert read_steps(LEGACY_LOG, recover=True) == logged  # the same file, read two ways
    # the tolerance is tight enough to see the smallest change a law could make: a gain
    # moved by one part in 1e9
    data["controller"] = {**data["controller"], "fu2018": {"k1": 2.0 * (1 + 1e-9)}}
    with pytest.raises(AssertionError):
        assert_records_close(logged, run(pose), tol)


def _nh_mj(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, timeout=300)


def test_a_users_law_is_one_file_run_by_run_and_compare(tmp_path):
    """examples/lookahead_law.py registers itself; its scenario names it in plugins.
    Its option section is validated like the rest, and it tracks the circle to the bound
    its scenario states (measured 5.2e-4 m after 6 s)."""
    scenario = EXAMPLES / "lookahead_circle.yaml"
    res = _nh_mj("run", str(scenario), "--out", str(tmp_path / "run"), "--check",
                 "--no-log")
    assert res.returncode == 0, res.stderr
    res = _nh_mj("compare", str(scenario), "--controllers", "fu2018,lookahead",
                 "--out", str(tmp_path / "cmp"), "--no-log")
    assert res.returncode == 0, res.stderr
    assert "lookahead" in res.stdout
    res = _nh_mj("controllers", "--plugin", str(EXAMPLES / "lookahead_law.py"))
    assert res.returncode == 0 and "lookahead" in res.stdout
    data = yaml.safe_load(scenario.read_text())
    data["controller"]["lookahead"]["bee"] = 1.0
    data["plugins"] = [str(EXAMPLES / "lookahead_law.py")]
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump(data))
    res = _nh_mj("validate", str(bad))
    assert res.returncode == 2
    assert res.stderr.strip() == (f"nh-mj: error: {bad}: controller.lookahead.bee: unknown "
                                  "key (check its spelling; `nh-mj schema` lists the keys)")
    data["plugins"] = ["missing.py"]
    bad.write_text(yaml.safe_dump(data))
    res = _nh_mj("validate", str(bad))
    assert res.returncode == 2 and "plugins[0]: no file" in res.stderr


@pytest.fixture
def own_registry():
    """The law registry and the imported plug-ins as they were, afterwards: a plug-in
    loaded in this process must not change what other tests see (their schema, their
    messages' lists of laws)."""
    laws, modules = dict(REGISTRY), set(sys.modules)
    yield
    REGISTRY.clear(), REGISTRY.update(laws)
    for name in set(sys.modules) - modules:
        if name.startswith("nh_mj_plugin_"):
            del sys.modules[name]


def test_a_users_vectorised_form_runs_a_sweep_as_its_scalar_law_does(own_registry):
    """The example's optional ``batch_form``: a batch of lookahead robots (different
    gains, poses, one stopping early) run vectorised equals the same batch run robot by
    robot through the scalar law. Both call one function on floats or on arrays; numpy's
    sin/cos may differ from the C library's by an ulp (2.2e-16 relative), and the loop is
    contracting over these 0.5 s, so every number agrees to 1e-12 of its scale."""
    from nh_mj.sweeps.batch import BatchRun, RobotSpec, run_batch

    scenario = EXAMPLES / "lookahead_circle.yaml"
    data = yaml.safe_load(scenario.read_text())
    data["plugins"] = [str(EXAMPLES / "lookahead_law.py")]
    setups = []
    for b, k in ((0.2, 2.0), (0.3, 1.0), (0.1, 4.0)):
        data["controller"]["lookahead"] = {"b": b, "k": k}
        setups.append(resolve(parse_scenario(data, str(scenario))))
    law = type(setups[0].controller)
    assert getattr(law.vectorised_form(), "__name__", None) == "LookaheadBatch"
    robots = [RobotSpec(s.controller, pose=(3.0 - 0.2 * i, 0.1 * i, 0.5),
                        duration=0.3 if i == 2 else 0.5) for i, s in enumerate(setups)]
    assert BatchRun(setups[0].model, robots).blocks[0].vectorised
    fast = run_batch(setups[0].model, robots, sample_times=(0.1, 0.25))
    slow = run_batch(setups[0].model, robots, vectorise=False, sample_times=(0.1, 0.25))
    for a, b in zip(fast.robots, slow.robots, strict=True):
        assert (a.status, a.records) == (b.status, b.records)
        for x, y in ((a.last, b.last), *zip(a.samples, b.samples, strict=True),
                     (a.rms_e, b.rms_e), ((a.peak_V, a.energy), (b.peak_V, b.energy))):
            x, y = (np.hstack([np.ravel(v) for v in dataclasses.astuple(z)])
                    if dataclasses.is_dataclass(z) else np.asarray(z, float) for z in (x, y))
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * max(1.0, np.abs(y).max()))
    assert fast.robots[2].records < fast.robots[0].records  # the early stop was exercised
