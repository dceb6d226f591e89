"""The log of a real `nh-mj run`: it holds the run's record exactly, its events and the
MJCF, and survives Ctrl-C, SIGTERM and SIGKILL of the command half way."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from blocking_child import (
    BLOCKED,
    max_steps_in_open_chunk,
    steps_in_finished_chunks,
    wait_for_line,
)
from mcap.reader import make_reader

from nh_mj.io.mcap_log import EVENTS_TOPIC, read_steps
from nh_mj.io.scenario import SCENARIO_DIR, parse_scenario
from nh_mj.run.resolve import resolve
from nh_mj.run.run import run_scenario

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
    # the design the run used, as this machine solves it (the LMI's K differs by ulps
    # between machines, so no digits are typed here; test_lmi checks the design itself)
    setup = resolve(_scenario()[0], str(PAPER_PATH))
    assert meta["controller"]["lmi"] == setup.controller.design.report()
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


BLOCK_AT = 5000  # the child stops at this step of the 20001, steps 0 … 4999 logged
DRIVER = Path(__file__).with_name("blocking_child.py")


def _start(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    """``nh-mj run`` of the paper's scenario in a child, blocked at step BLOCK_AT (see
    blocking_child.py: the runner has logged the steps before it)."""
    out = tmp_path / "run"
    child = subprocess.Popen(
        [sys.executable, str(DRIVER), str(BLOCK_AT), "run", str(PAPER_PATH), "--out",
         str(out), "--quiet", "--no-render"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    line = wait_for_line(child, BLOCKED)
    assert line.split()[1] == str(BLOCK_AT), line
    return child, out


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_leaves_a_valid_log_with_every_step(tmp_path, full_run, sig):
    """The signal lands while the child is blocked at step BLOCK_AT; the runner defers it
    to the end of that step (logged, then the stop), so the log holds exactly steps
    0 … BLOCK_AT."""
    result, _ = full_run
    child, out = _start(tmp_path)
    child.send_signal(sig)
    _, err = child.communicate(input=b"go\n", timeout=120)  # unblock: the step goes on
    err = err.decode()
    assert child.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    logged = read_steps(out / "run.mcap")  # needs the summary: the file was finalised
    assert logged == result.steps[:BLOCK_AT + 1]  # contiguous from t = 0, same values
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and summary["steps"] == BLOCK_AT + 1


def test_killed_run_is_recoverable(tmp_path, full_run):
    """SIGKILL while blocked at step BLOCK_AT: recovery gives exactly the steps of the
    chunks finished by then, all but the one being filled."""
    result, full_log = full_run
    child, out = _start(tmp_path)
    child.kill()
    child.communicate(timeout=120)
    assert child.returncode == -signal.SIGKILL
    recovered = read_steps(out / "run.mcap", recover=True)
    expected = steps_in_finished_chunks(full_log, result.steps, BLOCK_AT)
    print(f"recovered {len(recovered)} steps after SIGKILL at step {BLOCK_AT}, "
          f"{expected} in complete chunks")
    assert BLOCK_AT - max_steps_in_open_chunk(result.steps[0]) <= expected <= BLOCK_AT
    assert recovered == result.steps[:expected]


def test_same_scenario_gives_the_same_log_bit_for_bit(tmp_path):
    scenario, source = _scenario(duration=3.0)
    for name in ("a", "b"):
        run_scenario(scenario, source, tmp_path / name, progress=False)
    assert (tmp_path / "a" / "run.mcap").read_bytes() == (tmp_path / "b" / "run.mcap").read_bytes()
