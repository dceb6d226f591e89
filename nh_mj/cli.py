"""The ``nh-mj`` command: argument parsing, messages and exit codes, nothing else.

Exit codes: 0 success; 1 the run diverged or a ``--check`` bound failed (compare: a law
diverged or was refused; study: the page is not what its study.json renders to); 2 bad input
(the message names the file, the key and the fix), or what a run needs is missing (no GL
backend with ``render.optional: false``, no display for ``--viewer``); 130 interrupted
(Ctrl-C).
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def _fail(message: str, code: int) -> int:
    print(f"nh-mj: error: {message}", file=sys.stderr)
    return code


def _scenario_files(directory: Path) -> list[Path]:
    return sorted(directory.glob("*.yaml"))


def cmd_list(_args: argparse.Namespace) -> int:
    from nh_mj.io.scenario import SCENARIO_DIR, ScenarioError, load_scenario

    for path in _scenario_files(SCENARIO_DIR):
        try:
            description = load_scenario(path)[0].description
        except ScenarioError as exc:
            description = f"(invalid: {exc})"
        print(f"{path.stem:<24} {description}")
    return EXIT_OK


def cmd_validate(args: argparse.Namespace) -> int:
    from nh_mj.io.scenario import ScenarioError, load_scenario, scenario_path

    status = EXIT_OK
    for arg in args.scenario:
        path = scenario_path(arg)
        try:  # the same checks as run: the file, then the model, the gains and the LMI
            scenario = load_scenario(path)[0]
            from nh_mj.run.resolve import resolve  # after the file: bad input answers fast

            setup = resolve(scenario, str(path))
            # and what the reference asks of the motors: a warning, an error with --check
            from nh_mj.run.resolve import reference_warning

            warning = reference_warning(scenario, str(path), setup)
        except ScenarioError as exc:
            print(f"nh-mj: error: {exc}", file=sys.stderr)
            status = EXIT_USAGE
            continue
        if warning is not None and args.check:
            print(f"nh-mj: error: {warning}", file=sys.stderr)
            status = EXIT_USAGE
            continue
        if warning is not None:
            _warn(warning)
        if scenario.plugins:
            _warn(f"{path}: plugins: imported {', '.join(scenario.plugins)}, which ran as "
                  "Python code (as any run of this file does; --no-plugins refuses such files)")
        print(f"{path}: ok")
    return status


def cmd_schema(_args: argparse.Namespace) -> int:
    from nh_mj.io.scenario import scenario_model

    print(json.dumps(scenario_model().model_json_schema(), indent=2, ensure_ascii=False))
    return EXIT_OK


def _value(value: float | None, status: str) -> str:
    """A check's value; None: a run that stopped early, or a window after its end."""
    if value is not None:
        return f"{value:.3e}"
    return ("not measured (no record in this window: it begins after the run's end)"
            if status == "completed" else "not measured (the run stopped early)")


def _print_summary(result) -> None:
    if result.lmi is not None:
        print(f"  LMI design: {result.lmi}")
    if any(v is not None for v in result.metrics.values()):
        from nh_mj.core.metric_set import summary_rows

        rows = [*summary_rows(result.metrics, result.status, result.after),
                ("real-time factor", f"{result.real_time_factor:.1f}x")]
        width = max(len(k) for k, _ in rows)
        for key, value in rows:
            print(f"  {key:<{width}}  {value}")
    for c in result.checks:
        mark = "ok  " if c.passed else "FAIL"
        print(f"  [{mark}] {c.name}: {_value(c.value, result.status)} (bound {c.bound:.3e})")
    if result.video is not None:
        print(f"  video: {result.video} ({result.frames} frames)")
    print(f"  run folder: {result.out_dir}")


def cmd_view(args: argparse.Namespace) -> int:
    from nh_mj.io.rerun_view import mcap_to_rrd, resolve_run_path, view

    try:
        mcap = resolve_run_path(args.run)
    except FileNotFoundError as exc:
        return _fail(f"{args.run}: {exc}; give a run folder (with run.mcap) or an .mcap file",
                     EXIT_USAGE)
    if args.save is not None:
        mcap_to_rrd(mcap, args.save)
        print(f"{mcap} -> {args.save}")
        return EXIT_OK
    view(mcap)
    return EXIT_OK


def _warn(message: str) -> None:
    print(f"nh-mj: warning: {message}", file=sys.stderr)


def cmd_run(args: argparse.Namespace) -> int:
    from nh_mj.io.scenario import ScenarioError, load_scenario, scenario_path

    path = scenario_path(args.scenario)
    try:
        scenario, source = load_scenario(path)
    except ScenarioError as exc:
        return _fail(str(exc), EXIT_USAGE)
    if args.no_render:
        scenario = scenario.model_copy(
            update={"render": scenario.render.model_copy(update={"enabled": False})})
    if scenario.render.enabled:  # the GL backend is fixed when dm_control is imported
        os.environ.setdefault("MUJOCO_GL", scenario.render.backend)
    from nh_mj.run.run import run_scenario
    from nh_mj.sim.render import RenderSetupError, RenderUnavailable, display_problem

    if args.viewer and (problem := display_problem()) is not None:
        return _fail(f"--viewer: {problem}", EXIT_USAGE)
    out_dir = args.out if args.out is not None else Path("runs") / path.stem
    print(f"nh-mj: {path}: {scenario.description}")
    from nh_mj.run.resolve import reference_warning, resolve

    try:
        setup = resolve(scenario, str(path))
        warning = reference_warning(scenario, str(path), setup)
    except ScenarioError as exc:
        return _fail(str(exc), EXIT_USAGE)
    if warning is not None and args.check:  # no run: its bounds could not be met
        return _fail(warning, EXIT_USAGE)
    if warning is not None:
        _warn(warning)
    try:
        result = run_scenario(scenario, source, out_dir, progress=not args.quiet,
                              log=not args.no_log, viewer=args.viewer, warn=_warn,
                              file=str(path), setup=setup)
    except ScenarioError as exc:
        return _fail(str(exc), EXIT_USAGE)
    except RenderUnavailable as exc:
        return _fail(f"{path}: {exc}", EXIT_USAGE)
    except RenderSetupError as exc:
        return _fail(f"{path}: render.{exc}", EXIT_USAGE)
    except KeyboardInterrupt:
        return _fail(f"interrupted; the run so far is in {out_dir}", EXIT_INTERRUPTED)
    _print_summary(result)
    if result.status != "completed":
        return _fail(f"{path}: {result.status}: {result.message}; the run so far is in "
                     f"{out_dir}", EXIT_FAILED)
    if args.check and not all(c.passed for c in result.checks):
        failed = "; ".join(f"{c.name} = {_value(c.value, result.status)} > {c.bound:.3e}"
                           for c in result.checks if not c.passed)
        return _fail(f"{path}: expect: {failed}", EXIT_FAILED)
    return EXIT_OK


def cmd_controllers(args: argparse.Namespace) -> int:
    from nh_mj.core.controllers import DEFAULT_KIND, REGISTRY
    from nh_mj.io.plugins import load_plugins
    from nh_mj.io.scenario import ScenarioError

    try:
        load_plugins([str(Path(p).resolve()) for p in args.plugin], "--plugin")
    except ScenarioError as exc:
        return _fail(str(exc), EXIT_USAGE)
    for kind, cls in sorted(REGISTRY.items()):
        mark = " (default)" if kind == DEFAULT_KIND else ""
        print(f"{kind:<18} {cls.summary}{mark}")
    return EXIT_OK


def cmd_compare(args: argparse.Namespace) -> int:
    from nh_mj.core.controllers import REGISTRY
    from nh_mj.io.scenario import ScenarioError, load_scenario, scenario_path

    path = scenario_path(args.scenario)
    try:  # Assumption 1 and the LMI are checked per law, as each is built (its row)
        scenario, source = load_scenario(path, kinds=())
    except ScenarioError as exc:
        return _fail(str(exc), EXIT_USAGE)
    kinds = [k.strip() for k in args.controllers.split(",") if k.strip()]
    unknown = [k for k in kinds if k not in REGISTRY]
    if not kinds or unknown:
        return _fail(f"--controllers: unknown {', '.join(map(repr, unknown)) or 'empty'}; "
                     f"known: {', '.join(sorted(REGISTRY))} (`nh-mj controllers`)", EXIT_USAGE)
    if len(set(kinds)) != len(kinds):
        return _fail("--controllers: a law is named twice", EXIT_USAGE)
    from nh_mj.core.metric_set import window_note
    from nh_mj.run.compare import compare, table_rows
    from nh_mj.run.resolve import reference_warning

    out_dir = args.out if args.out is not None else Path("runs") / f"{path.stem}_compare"
    print(f"nh-mj: {path}: {scenario.description}; laws: {', '.join(kinds)}")
    try:
        warning = reference_warning(scenario, str(path))
    except ScenarioError:  # the model does not compile: each law's row says so
        warning = None
    if warning is not None:
        _warn(warning)
    try:
        rows = compare(scenario, source, kinds, out_dir, file=str(path),
                       log=not args.no_log)
    except KeyboardInterrupt:
        return _fail(f"interrupted; the runs so far are in {out_dir}", EXIT_INTERRUPTED)
    cells = table_rows(rows)
    widths = [max(len(row[i]) for row in cells) for i in range(len(cells[0]))]
    for row in cells:
        print("  " + "  ".join(c.ljust(w) for c, w in zip(row, widths, strict=True)))
    for r in rows:
        if r.message:
            print(f"  {r.kind}: {r.status}: {r.message}")
    print(f"  {window_note(rows[0].after)}; folder: {out_dir}")
    return EXIT_OK if all(r.status == "completed" for r in rows) else EXIT_FAILED


def _runs(text: str) -> list[int]:
    try:
        out = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a list of run indices like 0,5,9") from None
    if any(i < 0 for i in out):
        raise argparse.ArgumentTypeError("run indices are >= 0")
    return out


def cmd_sweep(args: argparse.Namespace) -> int:
    from nh_mj.io.sweep_spec import SweepError, load_sweep

    try:
        sweep, _ = load_sweep(args.sweep, yes=args.yes)
    except SweepError as exc:
        return _fail(str(exc), EXIT_USAGE)
    if args.expand is not None:
        import yaml

        if not 0 <= args.expand < sweep.count:
            return _fail(f"--expand: run {args.expand} is not in 0..{sweep.count - 1}",
                         EXIT_USAGE)
        try:
            sweep.scenario(args.expand)
        except SweepError as exc:
            return _fail(str(exc), EXIT_USAGE)
        print(f"# {args.sweep}, run {args.expand} of {sweep.count}: "
              + ", ".join(f"{k} = {v!r}" for k, v in zip(sweep.keys, sweep.values(args.expand),
                                                         strict=True)))
        print(yaml.safe_dump(sweep.scenario_data(args.expand), sort_keys=False), end="")
        return EXIT_OK
    if args.dry_run:
        for i in range(sweep.count):
            print(f"{i:>7}  " + "  ".join(f"{k} = {v!r}" for k, v in
                                          zip(sweep.keys, sweep.values(i), strict=True)))
        print(f"{sweep.count} runs")
        return EXIT_OK
    if args.workers is not None and args.workers < 1:
        return _fail("--workers: must be at least 1", EXIT_USAGE)
    bad = [i for i in args.log_runs if i >= sweep.count]
    if bad:
        return _fail(f"--log-runs: run {bad[0]} is not in 0..{sweep.count - 1}", EXIT_USAGE)
    from nh_mj.io.scenario import ScenarioError
    from nh_mj.sweeps.cluster import SweepResumeError
    from nh_mj.sweeps.run import run_sweep

    out_dir = args.out if args.out is not None else Path("runs") / Path(args.sweep).stem
    print(f"nh-mj: {args.sweep}: {sweep.spec.description}; {sweep.count} runs")
    try:
        table = run_sweep(sweep, out_dir, workers=args.workers, scheduler=args.scheduler,
                          resume=args.resume, progress=not args.quiet, log_runs=args.log_runs)
    # a SweepError, or a run whose law cannot be built (an infeasible LMI): one line
    except (ScenarioError, SweepResumeError) as exc:
        return _fail(str(exc), EXIT_USAGE)
    except KeyboardInterrupt:
        return _fail(f"interrupted; the chunks done are in {out_dir} (--resume goes on)",
                     EXIT_INTERRUPTED)
    except OSError as exc:  # e.g. no scheduler at --scheduler
        return _fail(f"--scheduler {args.scheduler}: {exc}", EXIT_USAGE)
    for kind, g in table.groupby("controller", sort=True):
        judged = int(g["converged"].notna().sum())  # NA: no expect.max_error bound
        print(f"  {kind}: " + (f"{int(g['converged'].sum())} / {judged} converged"
                               if judged else "convergence not judged (no expect.max_error "
                               "bound)")
              + (f" ({len(g) - judged} runs without a bound not judged)"
                 if 0 < judged < len(g) else "")
              + f", {int((g['status'] == 'diverged').sum())} diverged")
    print(f"  results: {out_dir / 'results.parquet'}")
    return EXIT_OK


def cmd_study(args: argparse.Namespace) -> int:
    from nh_mj.studies.render import check, render_dir
    from nh_mj.studies.template import TemplateError

    if args.render is not None:
        try:
            print(f"nh-mj: {render_dir(args.render)}")
        except (OSError, ValueError, KeyError) as exc:  # TemplateError is a ValueError
            return _fail(f"--render {args.render}: {exc}", EXIT_USAGE)
        return EXIT_OK
    from nh_mj.io.scenario import ScenarioError
    from nh_mj.studies.spec import StudyError, load_study

    try:
        study = load_study(args.study)
    except StudyError as exc:
        return _fail(str(exc), EXIT_USAGE)
    if args.check is not None:
        problems = check(args.check, study.digest)
        for problem in problems:
            print(f"nh-mj: error: {problem}", file=sys.stderr)
        if not problems:
            print(f"nh-mj: {args.check}: the page is what its study.json renders to")
        return EXIT_FAILED if problems else EXIT_OK
    if args.workers < 1:
        return _fail("--workers: must be at least 1", EXIT_USAGE)
    from nh_mj.studies.engine import run_study, write_study

    name = Path(args.study).stem + ("_short" if args.short else "")
    out_dir = args.out if args.out is not None else Path("runs") / "studies" / name
    runs_dir = args.runs if args.runs is not None else Path("runs") / "studies" / name
    form = "short form" if args.short else "full form"
    print(f"nh-mj: {args.study}: {study.spec.description} ({form}, "
          f"{len(study.spec.runs)} run blocks)")

    def done(block: dict) -> None:
        print(f"  {block['id']}: {block['count']} runs, {block['wall_time_s']:.1f} s")

    try:
        doc = run_study(study, runs_dir, short=args.short, workers=args.workers,
                        on_block=done)
        json_path, page = write_study(doc, out_dir)
    except (ScenarioError, TemplateError) as exc:  # a law a sweep's batch cannot build
        return _fail(str(exc), EXIT_USAGE)
    except KeyboardInterrupt:
        return _fail(f"interrupted; the blocks' runs so far are in {runs_dir}",
                     EXIT_INTERRUPTED)
    for c in doc["claims"]:
        print(f"  [{c['verdict']}] {c['id']}: {c['passed']} / {c['count']} rows pass")
    print(f"  {json_path}, {page}")
    return EXIT_OK


def _no_plugins_flag(p: argparse.ArgumentParser) -> None:
    p.add_argument("--no-plugins", action="store_true",
                   help="refuse a scenario or sweep whose plugins: would import Python files "
                        "(a file from someone else runs its code otherwise)")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="nh-mj", description="MuJoCo testbed for the actuator-level tracking controller "
        "of Fu et al. (IEEE TSMC 2018).")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("run", help="run a scenario headless into a run folder")
    p.add_argument("scenario", help="a scenario YAML file, or the name of a shipped one")
    p.add_argument("--out", type=Path, help="run folder (default: runs/<scenario name>)")
    p.add_argument("--check", action="store_true",
                   help="exit 1 unless the scenario's expect: bounds hold; exit 2, without "
                        "running, if the reference asks more of the motors than the supply "
                        "or the current limit gives")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--no-log", action="store_true", help="do not write run.mcap")
    p.add_argument("--no-render", action="store_true",
                   help="no video.mp4 and no camera frames, whatever the scenario's render:")
    p.add_argument("--viewer", action="store_true",
                   help="also show the run in MuJoCo's interactive viewer, at real time "
                        "(needs a display; exit 2 without one)")
    _no_plugins_flag(p)
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("compare", help="run one scenario with several laws, one table")
    p.add_argument("scenario", help="a scenario YAML file, or the name of a shipped one")
    p.add_argument("--controllers", default="fu2018,fu2018_torque,kanayama",
                   help="comma-separated registered laws (default: %(default)s)")
    p.add_argument("--out", type=Path,
                   help="folder (default: runs/<scenario name>_compare)")
    p.add_argument("--no-log", action="store_true", help="do not write the runs' run.mcap")
    _no_plugins_flag(p)
    p.set_defaults(func=cmd_compare)
    p = sub.add_parser("sweep", help="many runs of one scenario, batched, on a Dask cluster")
    p.add_argument("sweep", help="a sweep YAML file (sweeps/*.yaml)")
    p.add_argument("--out", type=Path, help="results folder (default: runs/<sweep name>)")
    p.add_argument("--workers", type=int,
                   help="local worker processes (default: one per core; 1: in this process)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="submit to a running Dask scheduler instead of a local cluster")
    p.add_argument("--resume", action="store_true",
                   help="skip the chunks already done in --out (after a Ctrl-C or a crash)")
    p.add_argument("--dry-run", action="store_true", help="list the runs and their count")
    p.add_argument("--expand", type=int, metavar="I", help="print run I as a scenario")
    p.add_argument("--log-runs", type=_runs, default=[], metavar="I,J,...",
                   help="also write these runs' full run folders (MCAP log, plots)")
    p.add_argument("--yes", action="store_true", help="allow more than 100,000 runs")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _no_plugins_flag(p)
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser("study", help="run a study file (studies/*.yaml): study.json, and "
                       "the page study.md rendered from it")
    p.add_argument("study", help="a study YAML file (docs/studies.md)")
    p.add_argument("--short", action="store_true",
                   help="run the reduced form the file declares (short:), for CI")
    p.add_argument("--out", type=Path,
                   help="folder of study.json and study.md (default: runs/studies/<name>)")
    p.add_argument("--runs", type=Path, help="folder of the compare and sweep outputs, one "
                   "subfolder per run block (default: runs/studies/<name>)")
    p.add_argument("--workers", type=int, default=1,
                   help="a sweep block's local worker processes (default: 1, in this process)")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--render", type=Path, metavar="DIR",
                      help="re-render DIR/study.md and its figures from DIR/study.json; "
                           "nothing runs")
    mode.add_argument("--check", type=Path, metavar="DIR",
                      help="exit 1 unless DIR/study.md is what DIR/study.json renders to, "
                           "its figures exist, and that JSON was made from this study file; "
                           "nothing runs")
    _no_plugins_flag(p)
    p.set_defaults(func=cmd_study)
    p = sub.add_parser("controllers", help="list the registered tracking laws")
    p.add_argument("--plugin", action="append", default=[], metavar="FILE.py",
                   help="also import this Python file (a user's law registers itself)")
    p.set_defaults(func=cmd_controllers)
    p = sub.add_parser("view", help="open a run in the Rerun viewer, or save it as .rrd")
    p.add_argument("run", help="a run folder (with run.mcap) or an .mcap file")
    p.add_argument("--save", type=Path, metavar="OUT.rrd",
                   help="write the Rerun recording instead of opening a viewer (headless)")
    p.set_defaults(func=cmd_view)
    p = sub.add_parser("list", help="list the shipped scenarios")
    p.set_defaults(func=cmd_list)
    p = sub.add_parser("validate", help="check scenario files without running them")
    p.add_argument("scenario", nargs="+")
    p.add_argument("--check", action="store_true",
                   help="a reference that asks more of the motors than the supply or the "
                        "current limit gives is an error (exit 2), not a warning")
    _no_plugins_flag(p)
    p.set_defaults(func=cmd_validate)
    p = sub.add_parser("schema", help="print the scenario schema (JSON Schema)")
    p.set_defaults(func=cmd_schema)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    # dm_control logs MuJoCo's warnings through absl; the run's own one-line message names
    # them, so the log line would only repeat it
    logging.getLogger("absl").setLevel(logging.ERROR)
    if getattr(args, "no_plugins", False):
        from nh_mj.io.plugins import NO_PLUGINS_ENV

        os.environ[NO_PLUGINS_ENV] = "1"  # inherited by a sweep's local workers too
    try:
        return int(args.func(args))
    except BrokenPipeError:  # output piped into e.g. `head`, which stopped reading
        sys.stderr.close()
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
