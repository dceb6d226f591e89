"""One scenario → one run folder: summary.json, PNG plots, run.mcap and video.mp4.

The flow is one-way (see README): the validated Scenario gives the compiled robot, the
nominal parameters, the reference and the gains; the closed loop runs on the chosen plant
(the MuJoCo robot through dm_control, or the ideal model); every control step's
:class:`ControlStep` goes to the log and the in-memory record; the summary and plots are
computed from that record when the run ends, however it ends.

With ``render.enabled`` the physics is rendered after the steps at which a frame is due
(frame k at sim time k / fps, taken at the first control step with t ≥ k / fps), each
frame going to ``video.mp4`` and, as a JPEG, to the log's ``/camera`` topic at its sim
time. Rendering only reads the physics: the signals are the same with and without it.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from nh_mj.core.controller import ControllerGains, ControlStep, FuController, signal_array
from nh_mj.core.lmi import LMIInfeasibleError, LMIOptions, LMISolverError
from nh_mj.core.metrics import TrackingMetrics, tracking_metrics
from nh_mj.core.params import PlantParams
from nh_mj.core.plant import DivergenceError, IdealPlant, initial_state, simulate
from nh_mj.core.reference import Reference, make_reference
from nh_mj.io.lmi_cache import cached_design
from nh_mj.io.mcap_log import RunLog, run_metadata
from nh_mj.io.plots import write_plots
from nh_mj.io.scenario import (
    Render,
    Scenario,
    ScenarioError,
    curve_of,
    load_scenario,
    scenario_path,
)
from nh_mj.io.video import VideoWriter, encode_jpeg
from nh_mj.sim import robot_model
from nh_mj.sim.build import MotorOverrides, RobotBuild, build_model
from nh_mj.sim.policy import ControllerPolicy
from nh_mj.sim.render import (
    Renderer,
    RenderSettings,
    RenderSetupError,
    RenderUnavailable,
    Viewer,
    check_settings,
    gl_problem,
)
from nh_mj.sim.task import (
    DiffDrivePhysics,
    Environment,
    Event,
    PhysicsError,
    Sensors,
    TrackingTask,
    make_environment,
)

REPO_ROOT = Path(__file__).resolve().parents[1]
MODELS_DIR = robot_model.MODEL_DIR.parent  # models/ of the checkout, or of the installed package


@dataclass
class Check:
    """One ``expect:`` bound and whether the run met it."""

    name: str
    bound: float
    value: float

    @property
    def passed(self) -> bool:
        return self.value <= self.bound


@dataclass
class RunResult:
    """What a run produced. status: completed, diverged or interrupted."""

    out_dir: Path
    status: str
    message: str
    steps: list[ControlStep]
    metrics: TrackingMetrics | None
    energy: float
    wall_time: float
    checks: list[Check] = field(default_factory=list)
    video: Path | None = None
    frames: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def real_time_factor(self) -> float:
        sim_time = self.steps[-1].t if self.steps else 0.0
        return sim_time / self.wall_time if self.wall_time > 0 else math.inf


@dataclass(frozen=True)
class Setup:
    """Everything a run is made of, resolved from a Scenario."""

    scenario: Scenario
    model: mujoco.MjModel
    mjcf: str
    true_params: PlantParams
    controller_params: PlantParams
    reference: Reference
    controller: FuController
    supply: float


def model_path_of(scenario: Scenario) -> Path:
    """The MJCF scene of a scenario: a model folder name under models/, or a path."""
    name = scenario.robot.model
    folder = MODELS_DIR / name
    if folder.is_dir():
        return folder / "scene.xml"
    return Path(name)


def _known_models() -> str:
    return ", ".join(sorted(d.name for d in MODELS_DIR.iterdir() if (d / "scene.xml").is_file()))


def current_loop_bound(L: float, R: float, rate: float) -> float:
    """The largest stable Λ (Ω) of the current loop sampled at ``rate`` (Hz) with a
    zero-order hold: 2R / (1 − e^(−R Ts/L)) (controller notes §6)."""
    return 2.0 * R / -math.expm1(-R / (L * rate))


def resolve(scenario: Scenario, file: str = "scenario") -> Setup:
    """Build the robot and the controller of a scenario (no stepping).

    Raises ScenarioError, one line naming ``file`` and the key, for what only the compiled
    model, the sampled current loop or the LMI can tell (a missing model, a gain above the
    sampling bound, an infeasible LMI, a camera the model lacks).
    """
    path = model_path_of(scenario)
    if not path.is_file():
        raise ScenarioError(file, "robot.model", f"no model folder {scenario.robot.model!r} "
                            f"under models/ and no file {path}; known models: {_known_models()}")
    m = scenario.motors
    build = RobotBuild(
        model_path=path, payload_mass=scenario.robot.payload.mass,
        payload_offset=scenario.robot.payload.offset,
        wheel_friction=scenario.robot.wheel_friction,
        wheel_damping=scenario.robot.wheel_damping,
        motors=MotorOverrides(L=m.L, R=m.R, Ka=m.Ka, KN=m.KN, gear=m.gear, supply=m.supply),
        timestep=scenario.physics.timestep)
    try:
        model, mjcf = build_model(build)
        true_params = robot_model.plant_params(model)
    except ValueError as exc:
        raise ScenarioError(file, "robot.model", f"{path} does not compile: "
                            f"{str(exc).strip().splitlines()[0]}") from None
    mismatch = scenario.controller.model_mismatch.model_dump()
    controller_params = true_params.scaled(**{k: v for k, v in mismatch.items() if v != 1.0})
    lmi = scenario.controller.lmi
    reference = make_reference(curve_of(scenario.reference), D=lmi.D, T=lmi.T)
    g = scenario.controller.gains
    rate = scenario.controller.rate
    for motor in (*controller_params.motors, *true_params.motors):
        if motor.L <= 0.0:
            raise ScenarioError(file, "motors.L", "the actuator-level law (48) needs L > 0")
        bound = current_loop_bound(motor.L, motor.R, rate)
        if g.current_bandwidth * motor.L >= bound:
            raise ScenarioError(
                file, "controller.gains.current_bandwidth",
                f"Λ = {g.current_bandwidth:g} × L = {g.current_bandwidth * motor.L:.3g} Ω is "
                f"not below the sampled current loop's stability bound {bound:.3g} Ω at "
                f"{rate:g} Hz (controller notes §6); use less than {bound / motor.L:.0f}")
    gains = ControllerGains(k1=g.k1, gamma=g.gamma, eps_bandwidth=g.eps_bandwidth,
                            current_bandwidth=g.current_bandwidth,
                            lmi=LMIOptions(alpha=lmi.alpha, eps=lmi.eps, solver=lmi.solver))
    supply = float(np.min(model.actuator_ctrlrange[:, 1]))
    try:
        design = cached_design(3, reference.band.D, reference.band.T, gains.lmi)
        controller = FuController(controller_params, reference, gains, supply=supply,
                                  design=design)
    except LMISolverError as exc:
        raise ScenarioError(file, "controller.lmi.solver", str(exc)) from None
    except LMIInfeasibleError as exc:
        raise ScenarioError(file, "controller.lmi", str(exc)) from None
    if scenario.render.enabled and scenario.plant == "mujoco":
        try:
            check_settings(model, render_settings_of(scenario.render))
        except RenderSetupError as exc:
            key, _, problem = str(exc).partition(": ")
            raise ScenarioError(file, f"render.{key}", problem) from None
    return Setup(scenario=scenario, model=model, mjcf=mjcf,
                 true_params=true_params, controller_params=controller_params,
                 reference=reference, controller=controller, supply=supply)


def _events(scenario: Scenario) -> tuple[Event, ...]:
    out = []
    for d in scenario.disturbances:
        if d.kind == "payload_step":
            out.append(Event(t=d.t, kind=d.kind, value=(d.mass, *d.offset)))
        elif d.kind == "friction_change":
            out.append(Event(t=d.t, kind=d.kind, value=(d.friction,)))
        else:
            out.append(Event(t=d.t, kind=d.kind, value=tuple(d.force), duration=d.duration))
    return tuple(out)


def _sensors(scenario: Scenario) -> Sensors:
    n = scenario.sensor_noise
    if n is None:
        return Sensors(perfect_state=scenario.controller.perfect_state)
    return Sensors(perfect_state=scenario.controller.perfect_state, seed=n.seed,
                   pose_std=n.pose, velocity_std=n.velocity, current_std=n.current,
                   motor_speed_std=n.motor_speed)


def make_environment_and_policy(setup: Setup,
                                on_step: Callable[[ControlStep], None] | None = None
                                ) -> tuple[Environment, ControllerPolicy]:
    """The scenario's dm_control Environment on the MuJoCo robot, and the controller as
    its policy (``on_step`` receives every ControlStep)."""
    sc = setup.scenario
    task = TrackingTask(reference=setup.reference, initial_pose=sc.initial_state.pose,
                        initial_velocity=sc.initial_state.velocity, sensors=_sensors(sc),
                        events=_events(sc))
    env = make_environment(setup.model, task, sc.duration, sc.substeps)
    return env, ControllerPolicy(setup.controller, on_step=on_step)


def load(scenario: str | Path) -> tuple[Environment, ControllerPolicy]:
    """dm_control-style entry point: a shipped scenario's name or a YAML path →
    (Environment, policy). ScenarioError for a bad file."""
    path = scenario_path(scenario)
    return make_environment_and_policy(resolve(load_scenario(path)[0], str(path)))


def render_settings_of(render: Render) -> RenderSettings:
    """The renderer's parameters of a scenario's ``render:`` section."""
    return RenderSettings(camera=render.camera, width=render.width, height=render.height,
                          shadows=render.shadows)


VIDEO_FILE = "video.mp4"


class _Recorder:
    """Renders the physics when a frame is due: to ``video.mp4``, to the log's /camera
    topic, and to MuJoCo's viewer when one is asked for.

    Frame k is due at sim time k / fps and is taken at the first call with t ≥ k / fps
    (so stamps are within one control period of the ideal times). The renderer and the
    viewer are made at the first call, when the physics exists. A renderer that cannot be
    made (no GL backend) raises RenderUnavailable unless ``render.optional``; then the
    run goes on without video and ``warn`` and the log say why.
    """

    VIEWER_FPS = 60.0

    def __init__(self, setup: Setup, out_dir: Path, log: RunLog | None, *, render: bool,
                 viewer: bool, warn: Callable[[str, str], None]) -> None:
        self.setup, self.log, self.warn = setup, log, warn
        self.render = setup.scenario.render
        self.settings = render_settings_of(self.render)
        self.video_path = out_dir / VIDEO_FILE
        self.want_frames, self.want_viewer = render, viewer
        self.renderer: Renderer | None = None
        self.video: VideoWriter | None = None
        self.viewer: Viewer | None = None
        self.frame_index = 0
        self.viewer_index = 0
        self.started = False

    def _start(self, physics: DiffDrivePhysics) -> None:
        self.started = True
        if self.want_frames:
            try:
                self.renderer = Renderer(physics, self.setup.reference, self.settings)
            except RenderUnavailable as exc:
                if not self.render.optional:
                    raise
                self.warn("warning", f"render: {exc}; render.optional is true, so the run "
                                     "goes on without video")
            else:
                self.video = VideoWriter(self.video_path, self.settings.width,
                                         self.settings.height, self.render.fps)
        if self.want_viewer:
            self.viewer = Viewer(physics, self.setup.reference, self.settings)

    def __call__(self, physics: DiffDrivePhysics) -> None:
        if not self.started:
            self._start(physics)
        t = physics.data.time
        if self.renderer is not None and t * self.render.fps >= self.frame_index - 1e-6:
            self.frame_index += 1
            rgb = self.renderer.render()
            self.video.write(rgb)
            if self.log is not None:
                self.log.write_frame(t, encode_jpeg(rgb), self.settings.camera)
        if self.viewer is not None and t * self.VIEWER_FPS >= self.viewer_index - 1e-6:
            self.viewer_index += 1
            if self.viewer.is_running:
                self.viewer.sync()
            else:  # closed by the user: the run goes on headless, at full speed
                self.viewer = None

    @property
    def frames(self) -> int:
        return self.video.frames if self.video is not None else 0

    def close(self) -> Path | None:
        """Finish the video (and close the viewer); the video's path, or None."""
        if self.renderer is not None:
            self.renderer.close()
        if self.viewer is not None:
            self.viewer.close()
        if self.video is None:
            return None
        self.video.close()
        return self.video_path


def run_closed_loop(setup: Setup, on_step: Callable[[ControlStep], None],
                    on_physics: Callable[[DiffDrivePhysics], None] | None = None) -> None:
    """Run the scenario's closed loop, calling ``on_step`` at every control step.

    ``on_physics`` (MuJoCo plant only) receives the physics after the reset and after every
    control step, before that step's record goes to ``on_step``: the place to render.
    Raises DivergenceError when the simulation becomes invalid (NaN, a MuJoCo warning) or
    a tracking error exceeds ``expect.abort_error``.
    """
    sc = setup.scenario
    bound = sc.expect.abort_error

    def guarded(step: ControlStep) -> None:
        on_step(step)
        worst = max(abs(step.e[0]), abs(step.e[1]), abs(step.e[2]))
        if not worst <= bound:  # also catches NaN
            raise DivergenceError(f"tracking error {worst:.3g} exceeds expect.abort_error = "
                                  f"{bound:g} at t = {step.t:.3f} s")

    if sc.plant == "ideal":
        plant = IdealPlant(setup.true_params, supply=setup.supply)
        s0 = initial_state(sc.initial_state.pose, sc.initial_state.velocity)
        simulate(plant, setup.controller, s0, sc.duration, control_rate=sc.controller.rate,
                 on_step=guarded)
        return
    env, policy = make_environment_and_policy(setup, on_step=guarded)
    after = on_physics if on_physics is not None else (lambda _physics: None)
    time_step = env.reset()
    try:
        after(env.physics)
        while not time_step.last():
            time_step = env.step(policy(time_step))
            after(env.physics)
        policy(time_step)  # the record at t = duration
    except PhysicsError as exc:
        t = env.physics.data.time
        raise DivergenceError(f"MuJoCo reports an invalid state at t = {t:.3f} s "
                              f"({exc}); lower physics.timestep or the gains") from None


def electrical_energy(steps: list[ControlStep]) -> float:
    """∫ Σ Vi Ii dt over the run (J): each applied voltage held over its control interval
    (zero-order hold), the current by the trapezoidal rule over that interval."""
    if len(steps) < 2:
        return 0.0
    t, V, current = (signal_array(steps, n) for n in ("t", "V_applied", "I"))
    held = np.sum(V[:-1] * 0.5 * (current[:-1] + current[1:]), axis=1)
    return float(np.sum(held * np.diff(t)))


def checks_of(scenario: Scenario, steps: list[ControlStep],
              metrics: TrackingMetrics | None) -> list[Check]:
    """Evaluate the scenario's ``expect:`` bounds on a run's record."""
    checks: list[Check] = []
    t, e = signal_array(steps, "t"), np.abs(signal_array(steps, "e"))
    for b in scenario.expect.max_error:
        sel = t >= b.after
        value = float(np.max(e[sel])) if sel.any() else math.inf
        checks.append(Check(f"max |e| for t >= {b.after:g} s", b.max, value))
    if scenario.expect.max_voltage is not None:
        asked = max((max(abs(s.V[0]), abs(s.V[1])) for s in steps), default=math.inf)
        checks.append(Check("peak |V| asked by the law", scenario.expect.max_voltage, asked))
    if scenario.expect.max_current is not None:
        checks.append(Check("peak |I|", scenario.expect.max_current,
                            metrics.peak_I if metrics else math.inf))
    if steps and steps[-1].t < scenario.duration - 1e-9:
        for c in checks:
            c.value = math.inf  # a run that stopped early meets no bound
    return checks


class Progress:
    """A one-line progress bar on stderr: sim time and real-time factor."""

    def __init__(self, duration: float, enabled: bool) -> None:
        self.duration, self.enabled = duration, enabled
        self.start = time.perf_counter()
        self.next_t = 0.0

    def __call__(self, step: ControlStep) -> None:
        if not self.enabled or step.t < self.next_t:
            return
        self.next_t = step.t + self.duration / 50
        wall = time.perf_counter() - self.start
        frac = step.t / self.duration
        bar = "#" * int(30 * frac)
        rtf = step.t / wall if wall > 0 else 0.0
        sys.stderr.write(f"\r  [{bar:<30}] t = {step.t:6.2f} / {self.duration:g} s, "
                         f"{rtf:5.1f}x real time")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")


def write_summary(result: RunResult, setup: Setup, source: str) -> Path:
    path = result.out_dir / "summary.json"
    doc = {
        "status": result.status,
        "message": result.message,
        "steps": len(result.steps),
        "sim_time": result.steps[-1].t if result.steps else 0.0,
        "metrics": asdict(result.metrics) if result.metrics else None,
        "electrical_energy_J": result.energy,
        "checks": [{"name": c.name, "bound": c.bound, "value": c.value, "passed": c.passed}
                   for c in result.checks],
        "video": ({"file": result.video.name, "frames": result.frames,
                   "fps": setup.scenario.render.fps} if result.video else None),
        "notes": result.notes,
        "lmi": asdict(setup.controller.design),
        "controller_model": asdict(setup.controller_params),
        "plant_model": asdict(setup.true_params),
        "scenario": {"as_given": source, "resolved": setup.scenario.model_dump(mode="json")},
        "versions": run_metadata()["versions"],
        # Wall-clock numbers differ run to run; everything above is deterministic.
        "timing": {"wall_time_s": result.wall_time,
                   "real_time_factor": result.real_time_factor},
    }
    path.write_text(json.dumps(doc, indent=2, default=str) + "\n")
    return path


class _StopRequest:
    """Ctrl-C and SIGTERM during a run, deferred to the next step boundary.

    A signal only sets a flag; the step loop raises KeyboardInterrupt between two steps,
    so the log never holds half a step. A second signal interrupts at once. Outside the
    main thread (no signal handlers there) it does nothing.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.requested = False
        self._previous: dict[int, object] = {}

    def _handle(self, _signum: int, _frame: object) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> _StopRequest:
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in self.SIGNALS}
        return self

    def __exit__(self, *_exc: object) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)

    def check(self) -> None:
        if self.requested:
            raise KeyboardInterrupt


class _EventLog:
    """Turns what happens during a run into the log's events (no-op without a log)."""

    def __init__(self, log: RunLog | None, scenario: Scenario, supply: float) -> None:
        self.log, self.supply = log, supply
        self.pending = sorted(scenario.disturbances, key=lambda d: d.t)
        self.clipping = False

    def step(self, step: ControlStep) -> None:
        if self.log is None:
            return
        self.log.write_step(step)
        while self.pending and step.t >= self.pending[0].t - 1e-12:
            d = self.pending.pop(0)
            fields = ", ".join(f"{k} = {v}" for k, v in d.model_dump().items()
                               if k not in ("kind", "t"))
            self.log.write_event(step.t, "info", f"disturbance {d.kind}: {fields}")
        clipping = step.V_applied != step.V
        if clipping != self.clipping:
            self.clipping = clipping
            self.log.write_event(step.t, "warning" if clipping else "info",
                                 f"the law asks {max(map(abs, step.V)):.2f} V, clipped to the "
                                 f"{self.supply:g} V supply" if clipping
                                 else "voltages back within the supply")

    def event(self, t: float, level: str, message: str) -> None:
        if self.log is not None:
            self.log.write_event(t, level, message)


def _open_log(setup: Setup, source: str, out_dir: Path) -> RunLog:
    sc = setup.scenario
    metadata = {
        "scenario.given": {"yaml": source},
        "scenario.resolved": {"json": json.dumps(sc.model_dump(mode="json"), sort_keys=True)},
        "controller": {"lmi": setup.controller.design.report(),
                       "model": json.dumps(asdict(setup.controller_params))},
        **run_metadata(),
    }
    return RunLog(out_dir / "run.mcap", metadata=metadata,
                  attachments=[("robot.xml", "application/xml", setup.mjcf.encode())])


def run_scenario(scenario: Scenario, source: str, out_dir: Path, *,
                 progress: bool = True, log: bool = True, viewer: bool = False,
                 warn: Callable[[str], None] | None = None,
                 file: str = "scenario") -> RunResult:
    """Run a validated scenario into ``out_dir``: summary.json, plots, (if ``log`` and the
    scenario's outputs.log) run.mcap and (if render.enabled) video.mp4.

    ``viewer``: also show the run in MuJoCo's interactive viewer, paced to real time (a
    display is needed). ``warn`` receives each note for the user (one line each: why there
    is no video, ...); they also go to the log and to summary.json. RenderUnavailable
    when rendering cannot work and render.optional is false; ScenarioError (naming ``file``)
    from :func:`resolve`, before anything is written. KeyboardInterrupt is re-raised
    after the log is finalised and the summary and plots of the steps so far are written.
    """
    setup = resolve(scenario, file)
    out_dir.mkdir(parents=True, exist_ok=True)
    render = scenario.render.enabled
    problem = gl_problem() if render and scenario.plant == "mujoco" else None
    if problem is not None and not scenario.render.optional:
        raise RenderUnavailable(f"render: {problem}; render.optional is false")
    steps: list[ControlStep] = []
    notes: list[str] = []
    bar = Progress(scenario.duration, progress and sys.stderr.isatty())
    run_log = _open_log(setup, source, out_dir) if log and scenario.outputs.log else None
    events = _EventLog(run_log, scenario, setup.supply)
    (out_dir / VIDEO_FILE).unlink(missing_ok=True)  # never leave an older run's video

    def note(level: str, message: str) -> None:
        notes.append(message)
        events.event(steps[-1].t if steps else 0.0, level, message)
        if warn is not None:
            warn(message)

    recorder: _Recorder | None = None
    if scenario.plant == "ideal":
        if render or viewer:
            note("info", "render: plant 'ideal' has no MuJoCo scene to render; no video")
    elif render or viewer:
        recorder = _Recorder(setup, out_dir, run_log, render=render, viewer=viewer, warn=note)
        backend = os.environ.get("MUJOCO_GL")
        if render and problem is None and backend != scenario.render.backend:
            note("info", f"render: render.backend is {scenario.render.backend}, but this "
                         f"process renders with MUJOCO_GL={backend} (the backend is chosen "
                         "once per process, before dm_control is imported)")

    stop = _StopRequest()

    def on_step(step: ControlStep) -> None:
        steps.append(step)
        events.step(step)
        bar(step)
        stop.check()

    status, message = "failed", "unexpected error"  # until the loop returns or says why
    start = time.perf_counter()
    video: Path | None = None
    try:
        events.event(0.0, "info", f"run started: {scenario.description}")
        with stop:
            run_closed_loop(setup, on_step, recorder)
        status, message = "completed", ""
    except DivergenceError as exc:
        status, message = "diverged", str(exc)
    except KeyboardInterrupt:
        status, message = "interrupted", "interrupted by the user (Ctrl-C)"
    finally:
        if recorder is not None:
            video = recorder.close()
        wall = time.perf_counter() - start
        bar.close()
        if run_log is not None:
            t_end = steps[-1].t if steps else 0.0
            events.event(t_end, {"completed": "info", "diverged": "error"}.get(status, "warning"),
                         f"run {status}" + (f": {message}" if message else ""))
            run_log.close(status=status)
    metrics = None
    if len(steps) >= 2:
        metrics = tracking_metrics(*(signal_array(steps, n) for n in ("t", "e", "V_applied", "I")))
    result = RunResult(out_dir=out_dir, status=status, message=message, steps=steps,
                       metrics=metrics, energy=electrical_energy(steps), wall_time=wall,
                       checks=checks_of(scenario, steps, metrics), video=video,
                       frames=recorder.frames if recorder is not None else 0, notes=notes)
    write_summary(result, setup, source)
    if scenario.outputs.plots and len(steps) >= 2:
        write_plots(steps, out_dir, scenario.description)
    if status == "interrupted":
        raise KeyboardInterrupt
    return result
