"""The realism ladder's page (docs/realism-ladder.md) is what its JSON renders to, and a
sample of its committed numbers reproduces: a favourable cell and an unfavourable one of
the same rung, and the speed-loop law's odometry drift."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("realism_ladder",
                                               ROOT / "tools" / "realism_ladder.py")
ladder = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(ladder)
DATA = json.loads(ladder.JSON_PATH.read_text())


def test_the_page_is_what_its_json_renders_to():
    assert ladder.PAGE.read_text() == ladder.render(DATA)


@pytest.mark.parametrize(("rung", "laws"), [("driver", ["fu2018", "fu2018_torque"]),
                                            ("odometry", ["kanayama"])])
def test_a_sample_of_the_committed_numbers_reproduces(rung, laws):
    """Rerun as the tool runs them (one batch per rung, here of fewer robots: a robot's
    trajectory does not depend on its batch). Against numbers made on another machine:
    numpy's SIMD kernels differ by ulps, which a saturated start (the clipped transient
    where the wheels slip) amplifies to about 1e-7 relative (docs/sweeps.md): 1e-6."""
    rows = ladder._rows([{"key": "realism", "values": [ladder.RUNGS[rung]]},
                         {"key": "controller.kind", "values": laws}], f"ladder {rung}")
    for law, row in zip(laws, rows, strict=True):
        committed = DATA["ladder"][rung][law]
        assert row["status"] == committed["status"]
        assert bool(row["converged"]) == committed["converged"]
        for name in ("max_e", "pose_seen_err", "peak_I"):
            assert row[name] == pytest.approx(committed[name], rel=1e-6, abs=1e-12), name
