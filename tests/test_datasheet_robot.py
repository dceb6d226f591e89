"""The realistic robot of tools/datasheet_robot.py: its derivation against the motor
equations solved separately, the committed doc and model against the script, and the
realistic scenarios against the derived values.

Whether each scenario meets its expect: bounds is tests/test_scenarios.py's (it runs every
shipped scenario). Units SI; heading convention θ = 0 faces +y.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
import sys

import numpy as np
import pytest

from nh_mj.io.scenario import SCENARIO_DIR, load_scenario
from nh_mj.sim import dcmotor
from nh_mj.sim import robot_model as rm
from nh_mj.sim.build import RobotBuild, build_model

ROOT = SCENARIO_DIR.parent
_SPEC = importlib.util.spec_from_file_location("datasheet_robot",
                                               ROOT / "tools" / "datasheet_robot.py")
ds = importlib.util.module_from_spec(_SPEC)
sys.modules["datasheet_robot"] = ds  # dataclasses resolve their module by name
_SPEC.loader.exec_module(ds)

REALISTIC = sorted(SCENARIO_DIR.glob("realistic_*.yaml"))
SMALL_SCENE = ROOT / "models" / ds.MODEL / "scene.xml"

# A few double operations from the figures to the derived values, and the same many back:
# each rounds by ≤ 2⁻⁵³ relative; 1e-12 is some 4000 ulps, far above the ~20 operations.
EXACT = 1e-12
# The scenarios and the model hold SIG = 6 significant digits: each value off by at most
# 5e-6 relative. The steady states below are ratios of sums of products of at most three
# such values (R, Ka, KN, b; the gear is exact), so their relative error is at most
# 3 × 5e-6 per term: 2e-5 bounds it.
ROUNDED = 2e-5

# the data sheet's figures, converted here independently of the script
V = 12.0                                   # V
N = 50.0                                   # gear ratio
OMEGA_FREE_WHEEL = 200.0 * 2.0 * math.pi / 60.0   # rad/s at the output shaft
I_FREE = 0.2                               # A
I_STALL = 5.5                              # A
TAU_STALL = 21.0 * 9.80665 / 100.0         # N·m: 21 kgf·cm


def _steady(R: float, Ka: float, KN: float, gear: float, b: float, volts: float
            ) -> tuple[float, float]:
    """(I in A, wheel speed in rad/s) at steady state: R I + Ka gear ω = V (L İ = 0) and
    gear KN I = b ω (the motor torque at the wheel against the wheel damping), solved as a
    linear system."""
    current, omega = np.linalg.solve(np.array([[R, Ka * gear], [gear * KN, -b]]),
                                     np.array([volts, 0.0]))
    return float(current), float(omega)


def _motor_values() -> tuple[float, float, float, float, float]:
    m = ds.derive_motor()
    return m.R, m.Ka, m.KN, m.gear, m.wheel_damping


def test_free_run_and_stall_of_the_derived_motor_are_the_data_sheets():
    R, Ka, KN, gear, b = _motor_values()
    current, omega = _steady(R, Ka, KN, gear, b, V)
    assert omega == pytest.approx(OMEGA_FREE_WHEEL, rel=EXACT)
    assert current == pytest.approx(I_FREE, rel=EXACT)
    # stall: the wheel held (ω = 0), so R I = V, and the output torque is gear KN I
    stall = V / R
    assert stall == pytest.approx(I_STALL, rel=EXACT)
    assert gear * KN * stall == pytest.approx(TAU_STALL, rel=EXACT)


def test_the_scenarios_rounded_motor_reproduces_the_data_sheet_within_its_rounding():
    v = ds.scenario_values()
    mo, b = v["motors"], v["robot"]["wheel_damping"]
    current, omega = _steady(mo["R"], mo["Ka"], mo["KN"], mo["gear"], b, V)
    assert omega == pytest.approx(OMEGA_FREE_WHEEL, rel=ROUNDED)
    assert current == pytest.approx(I_FREE, rel=ROUNDED)
    assert V / mo["R"] == pytest.approx(I_STALL, rel=ROUNDED)
    assert mo["gear"] * mo["KN"] * V / mo["R"] == pytest.approx(TAU_STALL, rel=ROUNDED)


def test_torque_constant_gap_and_the_other_derived_figures():
    m = ds.derive_motor()
    ka = (V - V / I_STALL * I_FREE) / (N * OMEGA_FREE_WHEEL)
    kn = TAU_STALL / (N * I_STALL)
    assert m.efficiency == pytest.approx(kn / ka, rel=EXACT)
    # a gearbox loses torque: the gap is positive and, for a spur gearbox of several
    # stages, well below half
    assert 0.0 < 1.0 - m.efficiency < 0.5
    assert m.counts_per_wheel_rev == 64 * 50
    assert m.friction_torque == pytest.approx(ka * I_FREE, rel=EXACT)
    tau_e, tau_m = ds.TAU_ELECTRICAL, ds.TAU_MECHANICAL
    electrical = m.L / m.R
    assert electrical == pytest.approx(tau_e, rel=EXACT)
    assert m.rotor * m.R / m.Ka**2 == pytest.approx(tau_m, rel=EXACT)


def test_battery_and_driver():
    p = ds.derive_pack(ds.derive_motor())
    assert p.v_full == pytest.approx(12.6, rel=EXACT)
    # the linear open-circuit model puts the nominal 3 × 3.7 V at half charge
    assert (p.v_full + p.v_empty) / 2.0 == pytest.approx(3 * 3.7, rel=EXACT)
    assert 2.0 * p.r_on == pytest.approx(0.2, rel=EXACT)  # DRV8874 high + low side
    assert p.current_limit < 6.0  # within the DRV8874's peak


def test_committed_doc_is_what_the_script_writes():
    text = ds.DOC_PATH.read_text()
    assert ds.render_doc(text) == text, "run python tools/datasheet_robot.py"
    res = subprocess.run([sys.executable, str(ROOT / "tools" / "datasheet_robot.py"), "--check"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr


def test_render_doc_needs_its_markers():
    with pytest.raises(ValueError, match="markers"):
        ds.render_doc("no markers here")


def test_model_holds_the_derived_motor():
    """models/diffdrive_small's plugin config, gear, supply and armature are the script's,
    rounded as it rounds; its geometry puts the centre of mass at O."""
    model = rm.load_model(SMALL_SCENE)
    v, m = ds.scenario_values()["motors"], ds.derive_motor()
    for name in rm.MOTORS:
        actuator = model.actuator(name).id
        cfg = dcmotor.config(model, actuator)
        assert {k: cfg[k] for k in ("L", "R", "Ka", "KN")} == {k: v[k] for k in
                                                               ("L", "R", "Ka", "KN")}
        assert model.actuator_gear[actuator, 0] == v["gear"]
        assert model.actuator_ctrlrange[actuator, 1] == v["supply"]
        assert model.actuator_armature[actuator] == ds._r(m.rotor)
    np.testing.assert_array_equal(rm.com_offset(model), 0.0)
    c = ds.chassis(ds.MODEL, m)
    geometry = (rm.wheel_radius(model), rm.half_axle(model))
    assert geometry == (c.P, c.E)


def test_model_has_no_builtin_variant():
    """The built-in <dcmotor> has one constant; this motor has KN ≠ Ka."""
    with pytest.raises(ValueError, match="Ka"):
        build_model(RobotBuild(model_path=SMALL_SCENE, motor_model="builtin"))


def test_there_are_realistic_scenarios():
    names = {p.stem for p in REALISTIC}
    assert {"realistic_motors", "realistic_full"} <= names


@pytest.mark.parametrize("path", REALISTIC, ids=lambda p: p.stem)
def test_realistic_scenario_holds_the_derived_values(path):
    scenario, _ = load_scenario(path)
    v = ds.scenario_values()
    assert scenario.robot.model == ds.MODEL
    assert scenario.robot.wheel_damping == v["robot"]["wheel_damping"]
    elements = {e.kind: e for e in scenario.realism}
    motors = dict(v["motors"])
    if "battery" in elements:  # the supply is the pack's, its v_full
        motors["supply"] = v["battery"]["v_full"]
    for key, value in motors.items():
        assert getattr(scenario.motors, key) == value, key
    # the estimator's parameters are not the data sheets' (realistic_estimated's comment)
    assert set(elements) - set(v) <= {"odometry", "pose_fixes"}
    for kind, element in elements.items():
        for key, value in v.get(kind, {}).items():
            assert getattr(element, key) == value, f"{kind}.{key}"
    assert scenario.reference.radius == ds.CIRCLE_RADIUS
    assert scenario.reference.rate == ds.CIRCLE_RATE
    assert scenario.controller.rate == ds.CONTROL_RATE


def test_full_scenario_has_every_realism_element():
    scenario, _ = load_scenario(SCENARIO_DIR / "realistic_full.yaml")
    assert {e.kind for e in scenario.realism} == {"battery", "driver", "latency", "encoders",
                                                   "current_sensor"}
    assert scenario.controller.perfect_state is False


def test_realistic_scenarios_validate_without_warnings():
    res = subprocess.run([sys.executable, "-m", "nh_mj.cli", "validate", "--check",
                          *map(str, REALISTIC)], capture_output=True, text=True, timeout=300,
                         cwd=ROOT)
    assert res.returncode == 0, res.stderr
    assert "warning:" not in res.stderr, res.stderr
