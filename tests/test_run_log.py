"""The log of a real `nh-mj run`: it holds the run's record exactly, its events and the
MJCF, and survives Ctrl-C, SIGTERM and SIGKILL of the command half way."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from nh_mj.io.mcap_log import EVENTS_TOPIC, read_steps
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.runner import run_scenario

PAPER_PATH = SCENARIO_DIR / "fu2018_circle.yaml"


def _scenario(**changes):
    data = yaml.safe_load(PAPER_PATH.read_text())
    data["render"] = {"enabled": False}  # tests/test_render.py covers frames and video
    data.update(changes)
    return parse_scenario(data, str(PAPER_PATH)), yaml.safe_dump(data)


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    """The paper's scenario, 20 s, run in-process: its record and its log."""
    scenario, source = _scenario()
    out = tmp_path_factory.mktemp("run")
    return run_scenario(scenario, source, out, progress=False), out / "run.mcap"


def test_log_holds_the_runs_record_exactly(full_run):
    result, path = full_run
    assert read_steps(path) == result.steps  # every step, every field, exact floats
    with open(path, "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
        summary = reader.get_summary()
    assert meta["run_end"]["status"] == "completed"
    assert meta["run_end"]["steps"] == "20001"
    assert json.loads(meta["scenario.resolved"]["json"])["duration"] == 20.0
    assert "K = [-2.848" in meta["controller"]["lmi"]
    assert b"nh_mj.dcmotor" in attachments["robot.xml"]
    assert summary.statistics.message_count > 20001 and summary.chunk_indexes


def test_supply_clipping_is_logged_as_a_warning(tmp_path):
    scenario, source = _scenario(duration=2.0, motors={"gear": 3.0, "supply": 12.0})
    result = run_scenario(scenario, source, tmp_path, progress=False)
    from foxglove_schemas_protobuf.Log_pb2 import Log

    with open(tmp_path / "run.mcap", "rb") as f:
        events = []
        for _s, _c, msg in make_reader(f).iter_messages(topics=[EVENTS_TOPIC]):
            log = Log()
            log.ParseFromString(msg.data)
            events.append((msg.log_time, log.level, log.message))
    first_clip = next(s.t for s in result.steps if s.V_applied != s.V)
    warnings = [e for e in events if e[1] == Log.WARNING]
    assert warnings and warnings[0][0] == round(first_clip * 1e9)
    assert "clipped to the 12 V supply" in warnings[0][2]


def _start(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    out = tmp_path / "run"
    child = subprocess.Popen(
        [sys.executable, "-m", "nh_mj.cli", "run", str(PAPER_PATH), "--out", str(out),
         "--quiet", "--no-render"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = out / "run.mcap"
    deadline = time.monotonic() + 120
    # Half way: the 20 s run writes ~6 MB; wait for a third of it to be on disk.
    while not (log.is_file() and log.stat().st_size > 2_000_000):
        assert child.poll() is None, child.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.01)
    return child, out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_leaves_a_valid_log_with_every_step(tmp_path, full_run, sig):
    result, _ = full_run
    child, out = _start(tmp_path)
    child.send_signal(sig)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    logged = read_steps(out / "run.mcap")  # needs the summary: the file was finalised
    assert 1000 < len(logged) < len(result.steps)
    assert logged == result.steps[:len(logged)]  # contiguous from t = 0, same values
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == len(logged)


def test_killed_run_is_recoverable(tmp_path, full_run):
    result, _ = full_run
    child, out = _start(tmp_path)
    child.kill()
    child.communicate(timeout=60)
    recovered = read_steps(out / "run.mcap", recover=True)
    assert len(recovered) > 3000  # all chunks written before the kill (~500 steps each)
    assert recovered == result.steps[:len(recovered)]


def test_same_scenario_gives_the_same_log_bit_for_bit(tmp_path):
    scenario, source = _scenario(duration=3.0)
    for name in ("a", "b"):
        run_scenario(scenario, source, tmp_path / name, progress=False)
    assert (tmp_path / "a" / "run.mcap").read_bytes() == (tmp_path / "b" / "run.mcap").read_bytes()
