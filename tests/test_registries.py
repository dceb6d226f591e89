"""References and disturbances are registries, like the laws: a user's plug-in file
registers its own kind with one class and one call, and it goes through the same schema,
validation and closed loop as a shipped kind. Registering is checked loudly."""

from __future__ import annotations

import sys
from dataclasses import dataclass
from typing import Literal

import pytest
import yaml

from nh_mj.core.reference import Ellipse
from nh_mj.io.reference_specs import REFERENCES, ReferenceKind, register_reference
from nh_mj.io.scenario import ScenarioError, parse_scenario, scenario_model
from nh_mj.run.loop import run_closed_loop
from nh_mj.run.resolve import resolve
from nh_mj.sim.disturbances import DISTURBANCES, Push, register_disturbance

PLUGIN = '''
from dataclasses import dataclass
from typing import Literal

from nh_mj.core.options import option
from nh_mj.core.reference import Ellipse
from nh_mj.io.reference_specs import ReferenceKind, register_reference
from nh_mj.sim.disturbances import Push, register_disturbance


@register_reference
class SlowCircle(ReferenceKind):
    """A circle about the origin at 1 rad/s, given by its diameter."""

    kind: Literal["slow_circle"]
    diameter: float

    def curve(self):
        return Ellipse(a=self.diameter / 2, b=self.diameter / 2, rate=1.0)


@register_disturbance("shove")
@dataclass(frozen=True, kw_only=True)
class Shove(Push):
    """A push along world x, given by its magnitude."""

    force: tuple[float, float] = (0.0, 0.0)
    magnitude: float = option(doc="N along world x", ge=0.0, le=100.0)

    def apply(self, target, row):
        target.push(row, (self.magnitude, 0.0))
'''


def _scenario(reference: dict, disturbance: dict) -> dict:
    return {"description": "registries", "plugins": ["kinds.py"], "duration": 0.3,
            "reference": reference, "initial_state": {"pose": [2.2, 0.0, 0.1]},
            "disturbances": [disturbance], "outputs": {"log": False, "plots": False}}


@pytest.fixture
def plugin_dir(tmp_path):
    """A plug-in file beside the scenario; the registries as they were afterwards."""
    refs, dists, modules = dict(REFERENCES), dict(DISTURBANCES), set(sys.modules)
    (tmp_path / "kinds.py").write_text(PLUGIN)
    yield tmp_path
    REFERENCES.clear(), REFERENCES.update(refs)
    DISTURBANCES.clear(), DISTURBANCES.update(dists)
    for name in set(sys.modules) - modules:
        if name.startswith("nh_mj_plugin_"):
            del sys.modules[name]


def _run(data: dict, file: str) -> list:
    steps: list = []
    run_closed_loop(resolve(parse_scenario(data, file), file), steps.append)
    return steps


def test_a_plugin_kind_runs_as_the_shipped_kind_it_equals(plugin_dir):
    """The user's slow_circle of diameter 4 is the shipped circle of radius 2 at 1 rad/s,
    and their 'shove' of 3 N is a push of (3, 0) N: the closed loops are equal bit for bit
    (the same curve, the same events, through the same path), and differ from the run
    without the shove (so the user's disturbance acts)."""
    file = str(plugin_dir / "s.yaml")
    mine = _run(_scenario({"kind": "slow_circle", "diameter": 4.0},
                          {"kind": "shove", "t": 0.1, "magnitude": 3.0, "duration": 0.1}), file)
    shipped = _run(_scenario({"kind": "circle", "radius": 2.0, "rate": 1.0},
                             {"kind": "push", "t": 0.1, "force": [3.0, 0.0],
                              "duration": 0.1}), file)
    calm = _run(_scenario({"kind": "circle", "radius": 2.0, "rate": 1.0},
                          {"kind": "push", "t": 0.1, "force": [0.0, 0.0]}), file)
    assert [s.q for s in mine] == [s.q for s in shipped]
    assert [s.V for s in mine] == [s.V for s in shipped]
    assert mine[-1].q != calm[-1].q


def test_the_schema_lists_the_registered_kinds_and_refuses_others(plugin_dir):
    file = str(plugin_dir / "s.yaml")
    parse_scenario(_scenario({"kind": "slow_circle", "diameter": 4.0},
                             {"kind": "shove", "t": 0.1, "magnitude": 3.0}), file)
    schema = yaml.safe_dump(scenario_model().model_json_schema())
    assert "slow_circle" in schema and "shove" in schema
    with pytest.raises(ScenarioError, match=r"s\.yaml: reference\.kind: must be .*'slow_circle'"
                       r".*got 'spiral'"):
        parse_scenario(_scenario({"kind": "spiral"}, {"kind": "shove", "t": 0.1,
                                                      "magnitude": 1.0}), file)
    # the user's bound, by its key path (the tag dropped from the path)
    with pytest.raises(ScenarioError, match=r"disturbances\[0\]\.magnitude: must be <= 100, "
                       r"got 1000"):
        parse_scenario(_scenario({"kind": "slow_circle", "diameter": 4.0},
                                 {"kind": "shove", "t": 0.1, "magnitude": 1000}), file)


def test_registering_is_checked(plugin_dir):
    class NoCurve(ReferenceKind):
        kind: Literal["no_curve"]

    with pytest.raises(ValueError, match="NoCurve has no curve"):
        register_reference(NoCurve)

    class Circle2(ReferenceKind):
        kind: Literal["circle"]

        def curve(self) -> Ellipse:
            return Ellipse(a=1.0, b=1.0, rate=1.0)

    with pytest.raises(ValueError, match="reference kind 'circle' is registered already"):
        register_reference(Circle2)

    @dataclass(frozen=True, kw_only=True)
    class Push2(Push):
        pass

    with pytest.raises(ValueError, match="disturbance kind 'push' is registered already"):
        register_disturbance("push")(Push2)
    with pytest.raises(ValueError, match="must be an identifier"):
        register_disturbance("a b")(Push2)
    assert set(REFERENCES) >= {"circle", "ellipse", "tabulated", "line", "figure8"}
