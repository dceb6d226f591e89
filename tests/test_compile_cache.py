"""One compiled model per distinct physics: the supply is not physics. A scenario's
supply is applied to a copy of the model compiled without it (nh_mj.sim.build.with_supply),
which must be the model compiled with it, byte for byte; and a sweep over the supply then
compiles once (nh_mj.run.resolve's cache)."""

from __future__ import annotations

import mujoco
import numpy as np
import yaml

from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.run import resolve as rs
from nh_mj.sim.build import MotorOverrides, RobotBuild, compile_build, robot_xml, with_supply


def _binary(model: mujoco.MjModel) -> np.ndarray:
    """The model as MuJoCo saves it (every field, names and plugin data included)."""
    buffer = np.empty(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return buffer


def test_a_supply_on_a_copy_is_the_model_compiled_with_it() -> None:
    """Byte for byte, for the plugin motors and MuJoCo's built-in <dcmotor> alike (24 V,
    and the shipped 48 V itself); the copy leaves the cached model untouched."""
    for motor_model in ("plugin", "builtin"):
        base = compile_build(RobotBuild(motor_model=motor_model))
        before = _binary(base).copy()
        for supply in (24.0, 48.0):
            made = compile_build(RobotBuild(motors=MotorOverrides(supply=supply),
                                            motor_model=motor_model))
            assert np.array_equal(_binary(with_supply(base, supply)), _binary(made))
        assert np.array_equal(_binary(base), before)


def test_a_supply_sweep_compiles_once_and_logs_its_own_supply() -> None:
    """Five scenarios that differ in the supply only: one compile; each Setup's model has
    its own ctrlrange, and its log's MJCF text says that supply."""
    data = yaml.safe_load((SCENARIO_DIR / "fu2018_circle.yaml").read_text())
    data["render"] = {"enabled": False}
    rs._compiled.cache_clear()
    supplies = (20.0, 24.0, 30.0, 36.0, 48.0)
    setups = []
    for v in supplies:
        data["motors"] = {"supply": v}
        setups.append(rs.resolve(parse_scenario(data, "circle.yaml"), "circle.yaml"))
    assert rs._compiled.cache_info().misses == 1
    for v, setup in zip(supplies, setups, strict=True):
        assert setup.supply == v
        assert np.all(setup.model.actuator_ctrlrange == [-v, v])
        assert setup.mjcf == robot_xml(setup.build)
        assert f'ctrlrange="-{v:g} {v:g}"' in setup.mjcf
