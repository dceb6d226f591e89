"""nh-mj sweep as a user runs it: bad sweep files, --dry-run and --expand, results that
match single runs (converged verdicts too, and the rule without a bound), do not depend
on the workers or the chunks, survive a killed worker, a crash and a SIGKILL (--resume),
from the CLI and from Python. Clusters bind to 127.0.0.1. The kills land at a place the
test knows (tests/sweep_gate.py), never after a sleep."""

from __future__ import annotations

import contextlib
import copy
import json
import math
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from sweep_gate import blocked, preload_env, wait_for

import nh_mj
from nh_mj.core.metric_set import METRIC_NAMES, METRICS
from nh_mj.io.sweep_spec import parse_sweep
from nh_mj.run.run import run_scenario
from nh_mj.sweeps import cluster
from nh_mj.sweeps.run import run_sweep

SMALL = {
    "description": "start positions around the paper's circle",
    "base": "fu2018_circle",
    "set": {"duration": 3.0, "render.enabled": False,
            "expect.max_error": [{"after": 2.5, "max": 0.05}]},
    "axes": [{"key": "initial_state.pose[0]", "linspace": [2.0, 4.0, 3]},
             {"key": "initial_state.pose[1]", "linspace": [-1.0, 1.0, 3]}],
    "chunk": 4,
}


def _cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nh_mj.cli", *args], capture_output=True,
                          text=True, timeout=timeout)


def _write(tmp_path: Path, doc: dict, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


@pytest.fixture(scope="module")
def serial(tmp_path_factory) -> pd.DataFrame:
    """The small sweep run in this process, one chunk after another."""
    out = tmp_path_factory.mktemp("serial")
    return run_sweep(parse_sweep(copy.deepcopy(SMALL), "small.yaml"), out, workers=1)


BAD = {
    "unknown key path": (lambda d: d["axes"][0].update(key="initial_state.pos[0]"),
                         "axes[0].key: initial_state has no field 'pos'"),
    "string for a number": (lambda d: d["axes"][1].update(linspace=[0.0, "far", 3]),
                            "axes[1].linspace[1]: must be a number, got 'far'"),
    "empty axis": (lambda d: d["axes"][0].update(linspace=None, values=[]),
                   "axes[0].values: is empty: give at least one value"),
    "10^9 runs": (lambda d: d["set"].update({"controller.perfect_state": False})
                  or d["axes"].extend(
        [{"key": "robot.wheel_friction", "linspace": [0.5, 1.5, 1000]},
         {"key": "motors.supply", "linspace": [12, 48, 1000]},
         {"key": "sensor_noise.seed", "values": list(range(120))}]),
        "axes: 1,080,000,000 runs (more than 100,000); check the axes, or pass --yes"),
    "a value the schema refuses": (lambda d: d["axes"][0].update(linspace=[-1.0, 1.0, 2],
                                                                 key="motors.supply"),
                                   "run 0: motors.supply: must be > 0, got -1.0"),
    "unknown top-level key": (lambda d: d.update(axis=[]), "axis: unknown key"),
    "random axis without draws": (lambda d: d["axes"][0].update(linspace=None,
                                                                uniform=[0, 1]),
                                  "axes[0].draws: is required with uniform"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_sweep_file_is_one_line_and_exit_2(tmp_path, case):
    change, expected = BAD[case]
    doc = copy.deepcopy(SMALL)
    change(doc)
    path = _write(tmp_path, doc)
    res = _cli("sweep", str(path), "--dry-run")
    assert res.returncode == 2, res.stdout + res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert expected in res.stderr, res.stderr


def test_a_billion_runs_are_counted_with_yes(tmp_path):
    doc = copy.deepcopy(SMALL)
    BAD["10^9 runs"][0](doc)
    sweep = parse_sweep(doc, "big.yaml", yes=True)
    assert sweep.count == 1_080_000_000  # counted, never listed: values(i) is arithmetic
    assert sweep.values(sweep.count - 1) == (4.0, 1.0, 1.5, 48.0, 119)


def test_dry_run_lists_the_runs_and_expand_prints_a_runnable_scenario(tmp_path):
    path = _write(tmp_path, SMALL)
    res = _cli("sweep", str(path), "--dry-run")
    assert res.returncode == 0 and res.stdout.strip().endswith("9 runs")
    assert "initial_state.pose[0] = 4.0  initial_state.pose[1] = 1.0" in res.stdout
    res = _cli("sweep", str(path), "--expand", "5")
    assert res.returncode == 0, res.stderr
    doc = yaml.safe_load(res.stdout)
    assert doc["initial_state"]["pose"] == [3.0, 1.0, 0.5]  # θ kept from the base
    assert _cli("sweep", str(path), "--expand", "9").returncode == 2


def _single_run_summary(tmp_path: Path, path: Path, i: int) -> dict:
    scenario = tmp_path / f"run{i}.yaml"
    scenario.write_text(_cli("sweep", str(path), "--expand", str(i)).stdout)
    res = _cli("run", str(scenario), "--out", str(tmp_path / f"r{i}"), "--no-log", "--quiet")
    assert res.returncode in (0, 1), res.stderr
    return json.loads((tmp_path / f"r{i}" / "summary.json").read_text())


def _judged(summary: dict) -> tuple[bool, float | None]:
    """The single run's verdict on SMALL's one error bound (t >= 2.5 s, also its expect
    time): converged as the sweep defines it (completed, and every ``expect.max_error``
    check passed; the voltage check is not the sweep's to judge), and max |e| over the
    bound's window, as nh-mj run reports it."""
    bounds = [c for c in summary["checks"] if c["name"].startswith("max |e|")]
    assert [c["name"] for c in bounds] == ["max |e| for t >= 2.5 s"]
    return (summary["status"] == "completed" and all(c["passed"] for c in bounds),
            bounds[0]["value"])


AGREE = {  # four runs of SMALL's robot (zip): one of each outcome, one clipped
    "initial_state.pose[0]": [2.0, 3.0, 3.0, 4.0],
    "initial_state.pose[1]": [1.0, 1.0, 0.0, 0.0],
    "motors.supply": [48.0, 48.0, 12.0, 48.0],
    "expect.max_error": [[{"after": 2.5, "max": 0.05}], [{"after": 2.5, "max": 0.05}],
                         [{"after": 2.0, "max": 0.05}], []],
}
U = 2.0 ** -53  # the unit roundoff of float64


def _agree(name: str, got: float | None, want: float | None, summary: dict) -> bool:
    """Whether the sweep's and the single run's values of metric ``name`` are equal as
    its declaration's ``rounding`` says they must be (see the test)."""
    if got is None or want is None:
        return got is None and want is None
    if BY_ROUNDING[name] == "exact":
        return got == want
    n = summary["steps"]
    m = summary["metrics"]
    if name.startswith("rms_e"):
        bound = (n + 3) * U * max(abs(got), abs(want))
    elif name == "energy_J":  # Σ|terms| <= 2 · peak |V| applied · peak |I| · t_end
        bound = 2 * n * U * 2 * m["peak_V_applied"] * m["peak_I"] * summary["sim_time"]
    else:  # clipped_s: terms >= 0
        bound = 2 * n * U * max(abs(got), abs(want))
    return abs(got - want) <= bound


BY_ROUNDING = {m.name: m.rounding for m in METRICS}


def test_a_sweep_row_is_nh_mj_run_of_its_expanded_scenario(tmp_path):
    """Every metric column of an exact sweep's row against ``nh-mj run`` of the row's
    ``--expand``ed scenario (its summary.json, the same names), for one run of each
    outcome: converged (run 0), diverged (run 1: |e| reaches abort_error = 5 m at
    t = 1.77 s, before its window: its errors are null in both), supply-clipped (run 2:
    a 12 V supply, clipped from the start, never catching up) and not judged (run 3: no
    bound, errors over the second half).

    exact: true makes the records the single runs' bit for bit, so each metric is equal
    as its declaration's ``rounding`` says. "exact" (max_e, the settling times, the
    peaks: a max over, or a time of, the same records): equal. "sum": the same n terms
    added in another order (online in time order, offline by numpy's pairwise sum). With
    u = 2⁻⁵³, a float64 sum of n terms in any order is within (n − 1)·u·Σ|x_i| of the
    exact sum (first order), so two orders differ by at most 2n·u·Σ|x_i|:
    clipped_s (terms ≥ 0, Σ|x_i| = the value): 2n·u relative; energy_J (signed terms
    V_j·(I_k + I_{k+1})/2·Δt): 2n·u·Σ|x_i| with Σ|x_i| ≤ 2·peak_V_applied·peak_I·t_end;
    the RMS values sqrt(S/m) (S a sum of m ≤ n squares): the root halves S's 2n·u, the
    division and the root round once each on either side (1.5u): (n + 3)·u relative.
    n is the run's record count (3001 here: 3.3e-13 relative)."""
    doc = copy.deepcopy(SMALL)
    doc.update(exact=True, combine="zip",
               axes=[{"key": k, "values": v} for k, v in AGREE.items()])
    doc["set"].update({"expect.abort_error": 5.0, "outputs.plots": False})
    path = _write(tmp_path, doc)
    table = run_sweep(parse_sweep(doc, "agree.yaml"), tmp_path / "out", workers=1)
    assert list(table["status"]) == ["completed", "diverged", "completed", "completed"]
    assert table["converged"].tolist() == [True, False, False, pd.NA]
    assert table.iloc[2]["clipped_s"] > 1.0  # 12 V: clipped most of the run
    assert pd.isna(table.iloc[1]["max_e"]) and pd.isna(table.iloc[1]["rms_e"])
    for i, row in table.iterrows():
        summary = _single_run_summary(tmp_path, path, i)
        assert list(summary["metrics"]) == list(METRIC_NAMES)
        assert (row["status"], row["controller"]) == (summary["status"],
                                                      summary["controller"]["kind"])
        if row["status"] == "diverged":
            assert row["stop_time"] == summary["sim_time"]
        for name in METRIC_NAMES:
            got = None if pd.isna(row[name]) else float(row[name])
            want = summary["metrics"][name]
            assert _agree(name, got, want, summary), (i, name, got, want)
        bounds = [c for c in summary["checks"] if c["name"].startswith("max |e|")]
        if bounds:
            assert row["converged"] == (summary["status"] == "completed"
                                        and all(c["passed"] for c in bounds))
        else:
            assert pd.isna(row["converged"])


def test_a_sweep_with_disturbances_is_nh_mj_run_of_its_expanded_scenarios(tmp_path):
    """Disturbances run in a sweep: a payload step, a friction change and a push (one per
    run, swept as the ``disturbances`` key) act in the batch as in ``nh-mj run`` (both
    through the closed-loop kernel), so every metric of an exact sweep's row equals the
    single run's as its declaration's rounding allows (the previous test derives it), and
    each disturbance changes the run (its max |e| differs from the undisturbed one's)."""
    events = [[], [{"kind": "payload_step", "t": 1.0, "mass": 3.0, "offset": [0.0, 0.1, 0.0]}],
              [{"kind": "friction_change", "t": 0.5, "friction": 0.2}],
              [{"kind": "push", "t": 1.0, "force": [30.0, -20.0], "duration": 0.2}]]
    doc = copy.deepcopy(SMALL)
    doc.update(exact=True, axes=[{"key": "disturbances", "values": events}])
    doc["set"].update({"outputs.plots": False, "initial_state.pose": [2.0, 0.0, 0.0]})
    path = _write(tmp_path, doc)
    table = run_sweep(parse_sweep(doc, "events.yaml"), tmp_path / "out", workers=1)
    assert list(table["status"]) == ["completed"] * 4
    assert len(set(table["max_e"])) == 4  # each disturbance moved its run
    for i, row in table.iterrows():
        summary = _single_run_summary(tmp_path, path, i)
        for name in METRIC_NAMES:
            got = None if pd.isna(row[name]) else float(row[name])
            assert _agree(name, got, summary["metrics"][name], summary), (i, name)


def test_vectorised_sweep_runs_match_their_single_runs_to_1e9(tmp_path, serial):
    """The vectorised Fu law differs from the scalar one by ulps (numpy's fused complex
    multiply and its arctan2, tests/test_fu2018_batch.py). In a run that the supply does
    not clip the closed loop contracts them: the single run's metrics equal the sweep's
    to 1e-9 (measured ~1e-13). In a saturated transient the wheels slip and the loop
    amplifies them: run 0 (asks 158 V of a 48 V supply) differs by ~1e-7 in its energy,
    which is what exact: true is for (previous test). max |e| after the expect time too
    (1e-9), and the verdict is the same: the nearest to the 0.05 bound, run 4's 0.040, is
    0.2 of it away, far beyond 1e-9."""
    path = _write(tmp_path, SMALL)
    unclipped = [i for i in range(9) if serial.iloc[i]["clipped_s"] == 0.0]
    assert unclipped, "the sample must hold runs the supply does not clip"
    for i in unclipped:
        summary = _single_run_summary(tmp_path, path, i)
        row = serial.iloc[i]
        assert (row["status"], row["converged"]) == (summary["status"], _judged(summary)[0])
        assert row["max_e"] == pytest.approx(_judged(summary)[1], rel=1e-9)
        assert row["max_e"] == pytest.approx(summary["metrics"]["max_e"], rel=1e-9)
        for name in ("rms_e", "rms_e_x", "rms_e_y", "rms_e_theta", "peak_V_asked",
                     "peak_V_applied", "peak_I", "energy_J"):
            assert summary["metrics"][name] == pytest.approx(row[name], rel=1e-9), name


BOUND = [{"after": 2.5, "max": 0.05}]
VERDICTS = {  # four runs of SMALL's robot (zip), one of each outcome
    "initial_state.pose[0]": [2.0, 4.0, 3.0, 4.0],
    "initial_state.pose[1]": [1.0, -1.0, 1.0, 0.0],
    "expect.max_error": [BOUND, BOUND, BOUND, []],
}


def test_converged_status_and_errors_are_their_single_runs(tmp_path):
    """The sweep's verdicts checked against single runs (nh-mj run's runner on each
    --expand'ed scenario), one run of each outcome: converged (max |e| 0.0087 m after
    2.5 s, bound 0.05), not converged (0.081), diverged (|e| reaches abort_error = 5 m at
    t = 1.77 s, before the window: max |e| and the RMS are null, as the single run's
    check value is), and not judged (no bound: converged is NA, the errors are taken over
    the second half of the run). exact: true makes the records the single runs' bit for
    bit, so the status, the stop time, max |e| and the verdict are equal exactly, and the
    RMS to its summation order: n·2⁻⁵³ ≈ 3.3e-13 relative for n ≤ 3000 records (online
    sum against numpy's pairwise mean), bound 1e-12. The test computes the RMS, max |e|
    and the verdict from the single run's records itself, not with the package's metrics.
    The CLI's summary counts over the judged runs only, and says why."""
    doc = copy.deepcopy(SMALL)
    doc.update(exact=True, combine="zip",
               axes=[{"key": k, "values": v} for k, v in VERDICTS.items()])
    doc["set"].update({"expect.abort_error": 5.0, "outputs.plots": False})
    path = _write(tmp_path, doc)
    res = _cli("sweep", str(path), "--out", str(tmp_path / "out"), "--workers", "1",
               "--quiet")
    assert res.returncode == 0, res.stderr
    assert ("fu2018: 1 / 3 converged (1 runs without a bound not judged), 1 diverged"
            in res.stdout), res.stdout
    table = pd.read_parquet(tmp_path / "out" / "results.parquet")
    assert list(table["status"]) == ["completed", "completed", "diverged", "completed"]
    assert table["converged"].tolist() == [True, False, False, pd.NA]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (summary["runs"], summary["judged"], summary["converged"]) == (4, 3, 1)
    assert summary["success_rate"] == pytest.approx(1 / 3)
    assert summary["convergence"] == "1 of 4 runs not judged: no expect.max_error bound"
    sweep = parse_sweep(doc, str(path))
    for i, row in table.iterrows():
        scenario = sweep.scenario(i)
        single = run_scenario(scenario, yaml.safe_dump(sweep.scenario_data(i)),
                              tmp_path / f"single{i}", progress=False, log=False)
        t = np.array([s.t for s in single.steps])
        e = np.array([s.e for s in single.steps])
        assert row["status"] == single.status
        if single.status == "diverged":
            assert row["stop_time"] == t[-1] and "exceeds" in row["reason"]
        else:
            assert pd.isna(row["stop_time"]) and t[-1] == pytest.approx(3.0, abs=1e-9)
        after = min((b["after"] for b in VERDICTS["expect.max_error"][i]), default=1.5)
        tail = e[t >= after]
        if len(tail) == 0:
            assert all(pd.isna(row[n]) for n in ("max_e", "rms_e", "rms_e_x", "rms_e_y",
                                                  "rms_e_theta"))
        else:
            rms = np.sqrt(np.mean(tail * tail, axis=0))
            mag = np.abs(tail).max(axis=1)
            assert row["max_e"] == np.abs(tail).max()
            assert row["rms_e"] == pytest.approx(math.sqrt(np.mean(mag * mag)), rel=1e-12)
            for n, value in zip(("rms_e_x", "rms_e_y", "rms_e_theta"), rms, strict=True):
                assert row[n] == pytest.approx(value, rel=1e-12)
        bounds = scenario.expect.max_error
        if not bounds:
            assert pd.isna(row["converged"])
        else:
            met = [len(e[t >= b.after]) > 0 and np.abs(e[t >= b.after]).max() <= b.max
                   for b in bounds]
            assert row["converged"] == (single.status == "completed" and all(met))
            assert row["converged"] == (single.status == "completed" and all(
                c.passed for c in single.checks if c.name.startswith("max |e|")))


def test_convergence_is_not_judged_without_a_bound():
    """No run with an expect.max_error bound: converged, the success rate and its interval
    are null (not the 100 % that all([]) would give), and the summary says why (a mixed
    sweep, through the CLI and its map: the previous test)."""
    from nh_mj.sweeps.results import convergence

    none = convergence(pd.Series([pd.NA] * 3, dtype="boolean"))
    assert none == {"judged": 0, "converged": None, "success_rate": None,
                    "success_rate_ci95": None,
                    "convergence": "3 of 3 runs not judged: no expect.max_error bound"}
    some = convergence(pd.Series([True, False, True, False], dtype="boolean"))
    assert "convergence" not in some and some["success_rate"] == 0.5


def test_results_do_not_depend_on_the_workers_or_the_chunks(tmp_path, serial):
    doc = copy.deepcopy(SMALL)
    doc["chunk"] = 9  # one chunk of all nine robots
    two = run_sweep(parse_sweep(doc, "small.yaml"), tmp_path / "two", workers=2)
    pd.testing.assert_frame_equal(two, serial)
    assert list(serial["run"]) == list(range(9))
    assert serial["converged"].sum() >= 1  # the map has both kinds of points
    assert (~serial["converged"]).sum() >= 1


def test_local_cluster_binds_to_loopback(monkeypatch):
    client, local = cluster._client(1, None)
    try:
        info = client.scheduler_info()
        assert client.scheduler.address.startswith("tcp://127.0.0.1:")
        assert all(a.startswith("tcp://127.0.0.1:") for a in info["workers"])
        assert local.dashboard_link.startswith("http://127.0.0.1:")  # loopback too
    finally:
        client.close()
        local.close()


def _dask(*args: str, env: dict[str, str] | None = None,
          log: Path | None = None) -> subprocess.Popen:
    """A ``dask`` command of this environment (its own process group, killed whole)."""
    out = open(log, "w") if log else subprocess.DEVNULL  # noqa: SIM115 (closed with it)
    return subprocess.Popen([str(Path(sys.executable).with_name("dask")), *args],
                            stdout=out, stderr=subprocess.STDOUT, start_new_session=True,
                            env={**os.environ, **(env or {})})


def test_a_real_cluster_runs_the_sweep_and_a_killed_worker_loses_nothing(tmp_path, serial):
    """What docs/sweeps.md tells a user: ``dask scheduler`` and two ``dask worker``
    processes (on 127.0.0.1 here), then ``nh-mj sweep --scheduler``. The worker running
    chunk 1 (runs 4..7) is killed (SIGKILL) mid-chunk, at a known place: a gate
    (tests/sweep_gate.py, which each worker loads as a Dask preload) holds the first task
    of that chunk until the test, which polls for the gate's marker, kills it. The
    scheduler saw that worker die while it processed the task (its remove-worker event),
    the chunk ran a second time in another process, and results.parquet equals the
    serial (in-process, one chunk after another) table. Nothing here depends on timing:
    the polls only wait, with a timeout as a guard against a hang."""
    from dask.distributed import Client

    gate, address_file = tmp_path / "gate", tmp_path / "scheduler.json"
    gate.mkdir()
    procs = [_dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                   "--scheduler-file", str(address_file), log=tmp_path / "scheduler.log")]
    try:
        wait_for(address_file.is_file, "the scheduler's address file")
        address = wait_for(lambda: json.loads(address_file.read_text() or "{}").get("address"),
                           "the scheduler's address")
        assert address.startswith("tcp://127.0.0.1:")
        env = preload_env(gate, held=[4], once=True)
        procs += [_dask("worker", address, "--nthreads", "1", "--host", "127.0.0.1",
                        "--no-dashboard", "--name", f"w{i}", env=env,
                        log=tmp_path / f"worker{i}.log") for i in range(2)]
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=120)
            workers = client.scheduler_info()["workers"]
            assert all(a.startswith("tcp://127.0.0.1:") for a in workers)
            sweep = subprocess.Popen(
                [sys.executable, "-m", "nh_mj.cli", "sweep", str(_write(tmp_path, SMALL)),
                 "--scheduler", address, "--out", str(tmp_path / "k"), "--quiet"],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            held = wait_for(lambda: sweep.poll() is not None or blocked(gate).get(4),
                            "chunk 1 to reach the gate")
            assert sweep.poll() is None, sweep.stdout.read()
            os.kill(held["pid"], signal.SIGKILL)
            output, _ = sweep.communicate(timeout=240)
            assert sweep.returncode == 0, output
            events = [msg for _, msg in client.get_events("all")
                      if msg.get("action") == "remove-worker"
                      and msg.get("worker") == held["worker"]]
    finally:
        for proc in reversed(procs):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=60)
    assert events and not events[0]["expected"], events
    assert held["key"] in events[0]["processing-tasks"]
    starts = [p.name for p in gate.glob("started-4-*")]
    assert len(starts) == 2 and f"started-4-{held['pid']}" in starts, starts
    pd.testing.assert_frame_equal(pd.read_parquet(tmp_path / "k" / "results.parquet"), serial)


def test_resume_skips_the_chunks_already_done(tmp_path, serial, monkeypatch):
    """A crash (here an exception in the second chunk; a Ctrl-C ends the same way) after
    the first chunk; --resume runs only the other two, and the table is the uninterrupted
    one. A folder of another sweep is refused."""
    sweep = parse_sweep(copy.deepcopy(SMALL), "small.yaml")
    out = tmp_path / "r"
    calls: list[tuple[int, ...]] = []
    crash = [True]
    real = cluster.run_chunk

    def counted(data, file, runs):
        calls.append(runs)
        if len(calls) == 2 and crash[0]:
            raise RuntimeError("simulated crash")
        return real(data, file, runs)

    monkeypatch.setattr(cluster, "run_chunk", counted)
    with pytest.raises(RuntimeError, match="simulated crash"):
        run_sweep(sweep, out, workers=1)
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["chunk_00000.parquet"]
    calls.clear()
    crash[0] = False
    table = run_sweep(sweep, out, workers=1, resume=True)
    assert calls == [(4, 5, 6, 7), (8,)]
    pd.testing.assert_frame_equal(table, serial)
    other = copy.deepcopy(SMALL)
    other["set"]["duration"] = 2.9
    with pytest.raises(cluster.SweepResumeError, match="different sweep"):
        run_sweep(parse_sweep(other, "other.yaml"), out, workers=1, resume=True)


def test_cli_resume_after_a_sigkill_on_dask(tmp_path, serial):
    """nh-mj sweep --workers 2 (a LocalCluster) killed with SIGKILL once exactly one chunk
    file is written. A gate (tests/sweep_gate.py, that every worker loads as a Dask
    preload) holds each of the three chunks as it starts; the test lets the first one
    held go on, polls until its file is written, and kills the sweep: the other chunks are
    held or waiting behind a held one, so none can have finished (no timing involved,
    whichever worker got which chunk). Then what a crash can leave beyond what the atomic
    write allows: a temp file cut short, and a chunk file whose data a power cut lost (the
    first half of the done chunk's bytes, under another chunk's name). --resume (without
    the gate) keeps the done chunk (its file untouched), redoes the other two, and
    results.parquet equals the uninterrupted serial run's exactly (neither the chunks nor
    the workers change a result: test_results_do_not_depend_on_the_workers_or_the_chunks)."""
    path = _write(tmp_path, SMALL)
    out, gate = tmp_path / "out", tmp_path / "gate"
    chunks = out / "chunks"
    names = [f"chunk_{c:05d}.parquet" for c in range(3)]  # runs 0..3, 4..7, 8
    gate.mkdir()
    with open(tmp_path / "killed.log", "w") as log:
        proc = subprocess.Popen(
            [sys.executable, "-m", "nh_mj.cli", "sweep", str(path), "--out", str(out),
             "--workers", "2", "--quiet"], stdout=log, stderr=subprocess.STDOUT,
            env={**os.environ, **preload_env(gate, held=[0, 4, 8], once=False)},
            start_new_session=True)  # its own process group: its workers die with it
        try:
            wait_for(lambda: proc.poll() is not None or blocked(gate), "a chunk held")
            assert proc.poll() is None, (tmp_path / "killed.log").read_text()
            first = min(blocked(gate))
            (gate / f"release-{first}").touch()
            done = chunks / names[first // SMALL["chunk"]]
            wait_for(lambda: proc.poll() is not None or done.is_file(), "its chunk file")
            os.kill(proc.pid, signal.SIGKILL)
            assert proc.wait(timeout=60) == -signal.SIGKILL
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)  # the orphaned workers, still held
            proc.wait(timeout=60)
    assert sorted(p.name for p in chunks.iterdir()) == [done.name]
    assert not (out / "results.parquet").exists()
    kept = (done.read_bytes(), done.stat().st_mtime_ns, done.stat().st_ino)
    lost, cut = (n for n in names if n != done.name)
    (chunks / lost).write_bytes(kept[0][:len(kept[0]) // 2])
    (chunks / cut).with_suffix(".tmp").write_bytes(kept[0][:100])
    res = _cli("sweep", str(path), "--out", str(out), "--workers", "2", "--resume",
               "--quiet")
    assert res.returncode == 0, res.stdout + res.stderr
    assert (done.read_bytes(), done.stat().st_mtime_ns, done.stat().st_ino) == kept
    assert sorted(p.name for p in chunks.iterdir()) == names
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), serial)


def test_cli_and_python_give_the_same_table_and_pictures(tmp_path, serial):
    path = _write(tmp_path, SMALL)
    out = tmp_path / "cli"
    res = _cli("sweep", str(path), "--out", str(out), "--workers", "1", "--log-runs", "4")
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr and "INFO" not in res.stderr
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet"), serial)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 9 and summary["converged"] == int(serial["converged"].sum())
    lo, hi = summary["success_rate_ci95"]
    assert lo <= summary["success_rate"] <= hi
    assert (out / "map.png").stat().st_size > 0
    assert (out / "runs" / "run_00004" / "run.mcap").is_file()
    table = nh_mj.sweep(path, out_dir=tmp_path / "py")
    pd.testing.assert_frame_equal(table, serial)


def test_wilson_interval_against_its_formula():
    """The 95 % Wilson interval of 9/10 successes, by hand: (0.5958, 0.9821)."""
    from nh_mj.sweeps.results import wilson_interval

    lo, hi = wilson_interval(9, 10)
    assert (lo, hi) == pytest.approx((0.59585, 0.98212), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
