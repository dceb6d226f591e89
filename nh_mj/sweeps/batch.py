"""N closed loops of one compiled robot model, stepped together with ``mujoco.batch``.

Each robot (:class:`RobotSpec`) is one simulation of a ``mujoco.batch.Batch``: its own
initial pose and velocity (placed as ``DiffDrivePhysics.set_pose`` places them), its own
payload, wheel friction, wheel damping and supply (model fields made per simulation with
``Batch.expand``), its own controller, control rate (substeps), duration, sensor noise and
abort bound. Robots with the same substeps are controlled at the same physics steps; a
law that declares a vectorised form (``Controller.batch_form``, e.g. the Fu law's
:class:`~nh_mj.core.fu2018_batch.FuBatch`) runs vectorised over them, any other robot by
robot through its scalar law (correct, slower). Metrics are
accumulated online (:class:`~nh_mj.sweeps.accumulate.OnlineMetrics`): no per-step records.

The closed loop is the single run's step for step, by construction: both go through the
closed-loop kernel (:mod:`nh_mj.sim.kernel`). At control step k the truth is read from
the state (``RobotIO.truth``: pose, body velocity, motor-shaft speeds, currents), the
law sees it through ``Sensing`` (with sensor noise: the same draws in the same order from
a generator per robot), the law gives V, ``Drive`` clips it to the robot's ctrlrange (its
supply) into ctrl, ``Events`` applies the disturbances due, and ``mj_step`` runs
``substeps`` times (the single run's dm_control physics uses ``mj_step`` too:
``legacy_step = False``). A run has ceil(duration / (timestep · substeps)) control steps,
and records at their ends and at t = 0, as dm_control's ``Environment`` with
``time_limit = duration``.

Physics, bit for bit. ``Batch.step`` runs ``mj_step`` on each simulation's
mjSTATE_INTEGRATION row (qpos, qvel, ctrl, warm start, plugin_state with the motor
currents, xfrc_applied, time, ...), with each robot's own copy of the model fields that
differ between robots (``Batch.expand``: payload, friction, damping, supply, and the
fields a disturbance changes, changed at run time as ``ModelRows`` changes a single
run's MjModel).

Result: with ``vectorise=False`` (every law robot by robot through its scalar form) the
batch's records equal the single run's bit for bit (tests/test_batch_engine.py: pose,
velocity, payload, friction, damping, supply, sensor noise, mismatch, disturbances,
500 Hz, another reference, another law). With the vectorised Fu law they agree to ~1e-13
(1e-11 with sensor noise; tested to 1e-9), for reasons of arithmetic only: numpy's
complex128 multiply fuses ``ar·bi + ai·br`` (an FMA), so İ* can differ from CPython's by
an ulp. Where the closed loop contracts these ulps stay ulps; where it does not (a start
whose ask the supply clips for most of the run) they can grow into another outcome
(docs/sweeps.md; studies/beyond_the_paper.yaml, block large_error_vectorised).

Divergence: a robot whose MuJoCo warning counters rise in a step (what makes dm_control
raise PhysicsError), which raises a MuJoCo error, or that the kernel's ``stop_reasons``
stops (a non-finite state or voltage, max |e_i| past its ``abort_error``; that step is
recorded first, as the runner records it) is stopped and marked with the time and the
reason; the others go on.

Memory: :attr:`BatchResult.bytes_per_robot` itemises it. A sweep of starts on the
paper's robot costs 945 B per robot: the state row 544 (68 mjtNum), warning counters 56,
the online metrics 177 (one window, two thresholds; +64 per window), the ctrl range 32,
the last record 136 (+136 per sample time). What a robot changes adds its model fields,
copied per simulation: a payload ~700 (body mass, position, inertia and what set_const
derives from them), wheel friction 216, damping 64, supply 32; a law parameter that
differs between robots 8 to 48 (about 600 if all of them do); sensor noise 4.7 KB (64
steps of draws). The MjData that steps them is one per thread, not per robot.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from nh_mj.core.drive_train import DriveConstants, DriveTrain, drive_elements
from nh_mj.core.realism import RealismElement
from nh_mj.core.sense_chain import SenseChain, sense_elements
from nh_mj.core.signals import true_error
from nh_mj.sim import robot_model
from nh_mj.sim.build import PAYLOAD_BODY
from nh_mj.sim.disturbances import Disturbance, FrictionChange, PayloadStep
from nh_mj.sim.kernel import Drive, Events, ModelRows, RobotIO, Sensing, stop_reasons
from nh_mj.sweeps.accumulate import OnlineMetrics

_OBJ = mujoco.mjtObj
_WARNINGS = [(name, int(w)) for name, w in mujoco.mjtWarning.__members__.items()
             if int(w) < int(mujoco.mjtWarning.mjNWARNING)]


@dataclass(frozen=True)
class Payload:
    """A point-like mass fixed to the chassis: mass (kg) at offset (m, chassis frame), as
    ``RobotBuild.payload_mass``/``payload_offset`` builds it (inertia 1e-6 · mass)."""

    mass: float
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RobotSpec:
    """One robot of a batch.

    controller: the law (vectorised if its class declares a ``batch_form``, else robot
    by robot through its ``step``, as the runner calls it). pose (x, y, θ; θ = 0 faces
    +y) and velocity (v1, v2) at t = 0. duration (s); substeps: physics steps per control
    step. payload, wheel_friction (sliding), wheel_damping (N·m·s/rad), wheel_frictionloss
    (N·m), supply (V, the ctrlrange ±supply): None keeps the model's. sensors: a
    :class:`nh_mj.sim.kernel.Sensors`, None for the true state. abort_error: the largest
    max |e_i| (m or rad) before the robot is stopped, as ``expect.abort_error``. events:
    its disturbances. realism: its drive train's and sensing chain's elements
    (:mod:`nh_mj.core.realism`); current_limit: the driver's (A), which a ``driver``
    element enforces. hitch: the trailers' hitch angles φ_i = θ_(i−1) − θ_i (rad) at
    t = 0 (none: 0), for a model towing trailers.
    """

    controller: Any
    pose: tuple[float, float, float]
    velocity: tuple[float, float] = (0.0, 0.0)
    duration: float = 20.0
    substeps: int = 1
    payload: Payload | None = None
    wheel_friction: float | None = None
    wheel_damping: float | None = None
    wheel_frictionloss: float | None = None
    supply: float | None = None
    sensors: Any = None
    abort_error: float = math.inf
    events: tuple[Disturbance, ...] = ()
    realism: tuple[RealismElement, ...] = ()
    current_limit: float = math.inf
    hitch: tuple[float, ...] = ()


@dataclass(frozen=True)
class Sample:
    """A robot's record at one control step: t (s), the measured q, v, I, ω, the
    voltages asked and applied and the tracking error e."""

    t: float
    q: tuple[float, float, float]
    v: tuple[float, float]
    I: tuple[float, float]
    omega: tuple[float, float]
    V: tuple[float, float]
    V_applied: tuple[float, float]
    e: tuple[float, float, float]


_SAMPLE_WIDTH = 17  # t, q 3, v 2, I 2, omega 2, V 2, V_applied 2, e 3


def _sample_of(row: np.ndarray) -> Sample | None:
    if math.isnan(row[0]):
        return None
    r = [float(x) for x in row]
    return Sample(t=r[0], q=(r[1], r[2], r[3]), v=(r[4], r[5]), I=(r[6], r[7]),
                  omega=(r[8], r[9]), V=(r[10], r[11]), V_applied=(r[12], r[13]),
                  e=(r[14], r[15], r[16]))


@dataclass(frozen=True)
class RobotResult:
    """One robot's run. status: "completed" or "diverged" (then ``reason`` and
    ``stop_time``, the sim time at which it was stopped). records: control-step records,
    t_end the last one's time. Per window start (``windows``, s): rms_e and max_e, each
    (x, y, θ) over the records with t >= the start. settling: per threshold, the time
    after which max_i |e_i| stays below it, None if it never does. Peaks of |V| asked and
    applied (V) and |I| (A); clipped_time: time the held voltage differed from the ask (the
    supply's clip or the law's own bound) (s);
    energy: ∫ V·I dt (J). seen_error: the largest max_i |q̂_i − q_i| of the pose the law
    saw against the truth (0: it saw the truth). samples: the records at the requested
    times (None where the run had stopped); last: the last record."""

    status: str
    reason: str
    stop_time: float | None
    records: int
    t_end: float
    windows: tuple[float, ...]
    rms_e: tuple[tuple[float, float, float], ...]
    max_e: tuple[tuple[float, float, float], ...]
    thresholds: tuple[float, ...]
    settling: tuple[float | None, ...]
    peak_V: float
    peak_V_applied: float
    peak_I: float
    clipped_time: float
    energy: float
    seen_error: float
    samples: tuple[Sample | None, ...]
    last: Sample | None


@dataclass
class BatchResult:
    """The robots' results, in the order given; ``bytes_per_robot`` names what a robot
    costs in memory during the run (B), ``steps`` the physics steps taken by the batch."""

    robots: list[RobotResult]
    bytes_per_robot: dict[str, float]
    physics_steps: int
    robot_steps: int

    def __getitem__(self, i: int) -> RobotResult:
        return self.robots[i]

    def __len__(self) -> int:
        return len(self.robots)


def _scalar_law(controller: Any) -> Callable[..., tuple[Any, Any, Any]]:
    """(t, q, v, I, ω) → (V asked, V sent, e) through a controller's scalar law, as the
    runner calls it: the ask before any bound of the law's own, what it sends after it."""
    def law(*args: Any) -> tuple[Any, Any, Any]:
        rec = controller.step(*args)
        return rec.V, rec.V_applied, rec.e
    return law


class _Block:
    """Robots controlled at the same physics steps in the same way: one substeps, all
    vectorised or all scalar, all with the true state or all measured with noise. Their
    simulations are the contiguous range [start, stop); ``rows`` selects the alive ones
    (a slice while all are), and the per-robot arrays below are cached for them."""

    def __init__(self, start: int, specs: Sequence[RobotSpec], form: type | None,
                 timestep: float, io: RobotIO) -> None:
        self.start, self.stop = start, start + len(specs)
        self.specs = list(specs)
        self.substeps = specs[0].substeps
        self.vectorised = form is not None
        self.sensing = Sensing([s.sensors for s in specs], io.encoder_velocity)
        n = len(specs)
        self.period = np.full(n, timestep * self.substeps)  # as the single run's
        sense = [sense_elements(s.realism) for s in specs]
        self.chain = SenseChain(sense, np.repeat(io.gear_col, n, axis=1), self.period,
                                io.encoder_velocity) if any(sense) else None
        # the laws may see a pose other than the truth: the metrics keep the truth's error
        self.pose_seen = not self.sensing.perfect or bool(self.chain
                                                          and self.chain.estimates_pose)
        self.drive_elements = [drive_elements(s.realism) for s in specs]
        self.train: DriveTrain | None = None  # made in bind, which knows the supplies
        # dm_control: step_limit = time_limit / (timestep · n_sub_steps), LAST at >= it
        self.last_step_all = np.array(
            [math.ceil(s.duration / (timestep * s.substeps)) for s in specs], np.int64)
        self.final_j = int(self.last_step_all.max())
        self.abort_all = np.array([s.abort_error for s in specs], float)
        self.j = 0  # index of the next control step
        self.t_prev: float | None = None  # time of the previous control step
        self.alive = np.ones(len(specs), bool)
        self.laws = [] if form else [_scalar_law(s.controller) for s in specs]
        # trailer headings each scalar law reads after the pose (none: all zero → falsy)
        # (a law that is not a Controller, with only a step, reads none and has no problem)
        towed = [getattr(s.controller, "trailers", 0) for s in specs]
        self.trailers = [] if form or not any(towed) else towed
        self.problems: list[str | None] = [None] * len(specs)  # each scalar law's latest
        self.law = form([s.controller for s in specs]) if form else None
        if self.law is not None:
            self.law.reset()
        self.last: tuple | None = None  # (sims, record columns) of the latest control step

    def bind(self, lo: np.ndarray, hi: np.ndarray, motors: Sequence[Any]) -> None:
        """The ctrl range of every simulation (the supply) and the true motors (what a
        drive train needs); then cache the alive rows."""
        self.motors = motors
        self.drive = Drive(lo[self.start:self.stop].T, hi[self.start:self.stop].T)
        if any(self.drive_elements):
            n, motors = len(self.specs), self.motors
            self.train = DriveTrain(self.drive_elements, DriveConstants(
                supply=self.drive.hi[0].copy(),
                current_limit=np.array([s.current_limit for s in self.specs], float),
                R=np.array([[m.R] * n for m in motors]), L=np.array([[m.L] * n for m in motors]),
                Ka=np.array([[m.Ka] * n for m in motors]), period=self.period))
        self._cache()

    def _cache(self) -> None:
        keep = np.flatnonzero(self.alive)
        everyone = keep.size == self.alive.size
        self.local = keep
        self.sims = keep + self.start
        self.rows: slice | np.ndarray = slice(self.start, self.stop) if everyone else self.sims
        self.sel = slice(None) if everyone else keep  # the alive ones among the block's
        self.abort, self.last_step = self.abort_all[self.sel], self.last_step_all[self.sel]
        self.uniform_end = bool(np.all(self.last_step == self.final_j))

    def why(self, i: int, reason: str) -> str:
        """The stop ``reason`` of the alive robot i, with its law's problem at this step
        (as the runner's): the scalar law's
        :attr:`~nh_mj.core.controllers.base.Controller.problem`, or column i of the
        vectorised form's ``problems`` if it has them."""
        if self.vectorised:
            problems = getattr(self.law, "problems", None)
            problem = problems[i] if problems is not None else None
        else:
            problem = self.problems[self.local[i]]
        return reason + (f": {problem}" if problem else "")

    @property
    def done(self) -> bool:
        return not self.local.size

    def next_physics_step(self) -> int:
        return self.j * self.substeps

    def stop_robots(self, local: np.ndarray) -> None:
        """Take the robots at these block-local indices out of the block."""
        before = self.local
        self.alive[local] = False
        self._cache()
        if self.vectorised:  # the law's columns are the robots alive before
            self.law = (self.law.select(np.searchsorted(before, self.local))
                        if self.local.size else None)


class BatchRun:
    """The batch of ``robots`` on ``model`` (see the module docstring); :meth:`run`."""

    def __init__(self, model: mujoco.MjModel, robots: Sequence[RobotSpec], *,
                 nthread: int = 1, vectorise: bool = True, windows: Sequence[float] = (0.0,),
                 thresholds: Sequence[float] = (1e-2, 1e-3),
                 sample_times: Sequence[float] = ()) -> None:
        if not robots:
            raise ValueError("a batch needs at least one robot")
        self.model = model
        self.n = n = len(robots)
        self._check_controllers(robots)
        def form(i: int) -> type | None:
            return type(robots[i].controller).vectorised_form() if vectorise else None

        # simulations ordered by (substeps, the law's class if it runs vectorised, noisy,
        # with sensing or drive elements): blocks are contiguous, a vectorised form gets
        # one law's controllers, and a robot without elements takes no chain's path
        def key(i: int) -> tuple:
            s, law = robots[i], type(robots[i].controller)
            noisy = s.sensors is not None and not s.sensors.perfect_state
            vectorised = form(i) is not None
            return (s.substeps, not vectorised,
                    f"{law.__module__}.{law.__qualname__}" if vectorised else "", noisy,
                    bool(sense_elements(s.realism)), bool(drive_elements(s.realism)))
        self.order = sorted(range(n), key=key)  # sim index -> robot index
        specs = [robots[i] for i in self.order]
        self.specs = specs
        self.io = RobotIO(model)
        timestep = float(model.opt.timestep)
        self.blocks: list[_Block] = []
        start = 0
        while start < n:
            stop = start
            while stop < n and key(self.order[stop]) == key(self.order[start]):
                stop += 1
            self.blocks.append(_Block(start, specs[start:stop], form(self.order[start]),
                                      timestep, self.io))
            start = stop
        self.block_of = np.empty(n, np.intp)
        for b, block in enumerate(self.blocks):
            self.block_of[block.start:block.stop] = b
        self.batch = mjbatch.Batch(model, n, nthread)
        self._expand_model()
        motors = robot_model.plant_params(model).motors  # the true ones, for drive trains
        for block in self.blocks:
            block.bind(self.lo, self.hi, motors)
        self._place()
        self.metrics = OnlineMetrics(n, windows, thresholds)
        self.sample_times = tuple(float(t) for t in sample_times)
        self.samples = np.full((n, len(self.sample_times), _SAMPLE_WIDTH), np.nan)
        self.last = np.full((n, _SAMPLE_WIDTH), np.nan)
        self.status = ["running"] * n
        self.reason = [""] * n
        self.stop_time: list[float | None] = [None] * n
        self.physics_steps = 0
        self.robot_steps = 0
        self._ids: np.ndarray | None = None
        self._ids_stale = False

    # ------------------------------------------------------------------ setup

    @staticmethod
    def _check_controllers(robots: Sequence[RobotSpec]) -> None:
        seen: dict[int, int] = {}
        for i, s in enumerate(robots):
            if s.substeps < 1 or s.substeps != int(s.substeps):
                raise ValueError(f"robot {i}: substeps must be a positive integer, "
                                 f"got {s.substeps}")
            if getattr(s.controller, "stateful", False):
                if id(s.controller) in seen:
                    raise ValueError(f"robots {seen[id(s.controller)]} and {i} share a "
                                     "stateful controller; give each robot its own")
                seen[id(s.controller)] = i

    def _expand_model(self) -> None:
        """Write each robot's payload, wheel friction and damping and supply into its own
        copy of those model fields (only the fields some robot changes, or some robot's
        disturbance changes at run time)."""
        m, b, specs, io = self.model, self.batch, self.specs, self.io
        kinds = {type(e) for s in specs for e in s.events}
        payload_body = mujoco.mj_name2id(m, _OBJ.mjOBJ_BODY, PAYLOAD_BODY)
        if any(s.payload is not None for s in specs):
            if payload_body < 0:
                raise ValueError("a robot has a payload but the model has no body "
                                 f"{PAYLOAD_BODY!r}: build it with a payload "
                                 "(RobotBuild.payload_mass > 0)")
            mass, pos, inertia = (b.expand(f) for f in ("body_mass", "body_pos",
                                                         "body_inertia"))
            for i, s in enumerate(specs):
                if s.payload is not None:
                    mass[i, payload_body] = s.payload.mass
                    pos[i, payload_body] = s.payload.offset
                    inertia[i, payload_body] = 1e-6 * s.payload.mass
            b.set_const()
        if PayloadStep in kinds:  # changed at run time, as a single run's MjModel is
            for f in ("body_mass", "body_pos", "body_inertia"):
                b.expand(f)
        if FrictionChange in kinds or any(s.wheel_friction is not None for s in specs):
            friction = b.expand("geom_friction")
            for i, s in enumerate(specs):
                if s.wheel_friction is not None:
                    friction[i, io.wheel_geoms, 0] = s.wheel_friction
        if any(s.wheel_damping is not None for s in specs):
            damping = b.expand("dof_damping")
            for i, s in enumerate(specs):
                if s.wheel_damping is not None:
                    damping[i, io.wheel_dofs] = s.wheel_damping
        if any(s.wheel_frictionloss is not None for s in specs):
            frictionloss = b.expand("dof_frictionloss")
            for i, s in enumerate(specs):
                if s.wheel_frictionloss is not None:
                    frictionloss[i, io.wheel_dofs] = s.wheel_frictionloss
        ranges = np.repeat(io.ctrlrange[None], self.n, axis=0)
        for i, s in enumerate(specs):
            if s.supply is not None:
                ranges[i] = (-s.supply, s.supply)
        if not np.array_equal(ranges, np.broadcast_to(io.ctrlrange, ranges.shape)):
            ctrlrange = b.expand("actuator_ctrlrange")
            ctrlrange[:, io.ctrl_adr] = ranges
        self.lo = np.ascontiguousarray(ranges[:, :, 0])
        self.hi = np.ascontiguousarray(ranges[:, :, 1])
        # a push needs no expansion: xfrc_applied is in the state rows
        self.events = Events([s.events for s in specs])

    def _model_rows(self) -> ModelRows:
        """The fields the disturbances change, one row per simulation: the expanded ones,
        read-only views of the shared model for the others (no event writes them)."""
        m, b, n = self.model, self.batch, self.n

        def rows(name: str) -> np.ndarray:
            values = b.expanded(name)
            if values is not None:
                return b.expand(name)  # the live array (expand returns it, expanded already)
            field = getattr(m, name)
            return np.broadcast_to(field, (n, *field.shape))

        return ModelRows(self.io, rows("body_mass"), rows("body_pos"), rows("body_inertia"),
                         rows("geom_friction"), b.bind("xfrc_applied"))

    def _place(self) -> None:
        """Reset every simulation and place its robot (``RobotIO.place``)."""
        b, io = self.batch, self.io
        b.reset()
        self.qpos, self.qvel, self.ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        self.cur, self.time = b.bind(io.current_field), b.bind("time")

        def offset(view: np.ndarray) -> int:  # column of a bound state field in b.state
            return (view.ctypes.data - b.state.ctypes.data) // b.state.itemsize

        self.read_columns = io.stack_columns(offset(self.qpos), offset(self.qvel),
                                             offset(self.cur))
        for i, s in enumerate(self.specs):
            io.place(self.qpos[i], self.qvel[i], s.pose, s.velocity, s.hitch)
        self.model_rows = self._model_rows() if self.events.any else None
        self.warnings = self.batch.warning[:, :, 1].copy()

    # ------------------------------------------------------------------ the loop

    def run(self) -> BatchResult:
        """Run every robot to its end or its divergence (once per BatchRun)."""
        if self.physics_steps or any(bl.j for bl in self.blocks):
            raise RuntimeError("a BatchRun runs once; make another")
        for c in {id(s.controller): s.controller for s in self.specs}.values():
            reset = getattr(c, "reset", None)  # stateful laws restart, as the runner's
            if callable(reset):
                reset()
        with np.errstate(all="ignore"):
            self._loop()
        return self._result()

    def _loop(self) -> None:
        k = 0  # physics steps taken by the batch
        while True:
            for block in self.blocks:
                if not block.done and block.next_physics_step() == k:
                    self._control(block)
            live = [bl for bl in self.blocks if not bl.done]
            if not live:
                break
            k_next = min(bl.next_physics_step() for bl in live)
            ids = self._alive_ids()
            self._step(ids, k_next - k)
            self.robot_steps += (k_next - k) * (self.n if ids is None else len(ids))
            k = k_next
            self.physics_steps = k

    def _alive_ids(self) -> np.ndarray | None:
        """The simulations to step: None for all; recomputed after robots stop."""
        if self._ids_stale:
            alive = np.concatenate([bl.sims for bl in self.blocks])
            self._ids = None if alive.size == self.n else alive.astype(np.int32)
            self._ids_stale = False
        return self._ids

    def _step(self, ids: np.ndarray | None, nstep: int) -> None:
        self._batch_step(ids, nstep)
        self._check_warnings()

    def _batch_step(self, ids: np.ndarray | None, nstep: int) -> None:
        try:
            self.batch.step(ids, nstep)
        except mjbatch.SimulationError as exc:
            self._stop([(int(sim), "MuJoCo error: " + self.batch.error(int(sim)), "diverged")
                        for sim in exc.ids])

    def _check_warnings(self) -> None:
        """Stop the robots whose MuJoCo warning counters rose (dm_control's PhysicsError)."""
        count = self.batch.warning[:, :, 1]
        if np.array_equal(count, self.warnings):
            return
        risen = count > self.warnings
        stops = []
        for sim in np.flatnonzero(risen.any(axis=1)):
            names = [name for name, w in _WARNINGS if risen[sim, w]]
            stops.append((int(sim), "MuJoCo warning: " + ", ".join(names), "diverged"))
        self.warnings = count.copy()
        self._stop(stops)

    def _stop(self, stops: Sequence[tuple[int, str, str]]) -> None:
        """Stop robots: (simulation, reason, status) each; their blocks drop them at once."""
        local: dict[int, list[int]] = {}
        for sim, reason, status in stops:
            if self.status[sim] != "running":
                continue
            self.status[sim] = status
            self.reason[sim] = reason
            self.stop_time[sim] = float(self.time[sim])
            b = int(self.block_of[sim])
            local.setdefault(b, []).append(sim)
        self._ids_stale = self._ids_stale or bool(local)
        self.events.drop([sim for sims in local.values() for sim in sims])
        for b, sims in local.items():
            block, sims = self.blocks[b], np.array(sims)
            if block.last is not None:  # the robots' last records
                step_sims, columns = block.last
                self.last[sims] = self._record(columns, np.searchsorted(step_sims, sims))
            block.stop_robots(sims - block.start)

    def _control(self, block: _Block) -> None:
        """One control step of a block: the kernel's truth → sensing → law → drive →
        events, then the record, the metrics and the stop rules."""
        t = float(self.time[block.sims[0]])
        rows, sims = block.rows, block.sims
        # the state columns read, gathered once into contiguous rows (RobotIO.STACK)
        S = self.batch.state[rows].T[self.read_columns]
        truth = self.io.truth(S)
        qv, current, omega = block.sensing.measure(*truth, block.local)
        if block.chain is not None:
            angles = (self.io.wheel_angles(self.qpos[rows]) if block.chain.needs_angles
                      else None)
            qv, current, omega = block.chain.measure(qv, current, omega, angles, block.local,
                                                     truth=truth[0])
        if block.vectorised:
            # a law of the robot towing trailers reads their headings after qv's rows
            towing = getattr(block.law, "trailers", 0)
            seen = (np.vstack((qv, self.io.trailer_headings(self.qpos[rows], qv[2])[:towing]))
                    if towing else qv)
            V, sent, e = block.law.evaluate_batch(t, seen, current, omega)
        else:
            V, sent = np.empty((2, len(sims))), np.empty((2, len(sims)))
            e = np.empty((3, len(sims)))
            cur_l, om_l, qv_l = current.T.tolist(), omega.T.tolist(), qv.T.tolist()
            # the trailers' headings, for the laws of a robot towing them (as the task's)
            towed = (self.io.trailer_headings(self.qpos[rows], qv[2]).T.tolist()
                     if block.trailers else None)
            for i, li in enumerate(block.local):
                x, y, th, v1, v2 = qv_l[i]
                pose = (x, y, th, *towed[i][:block.trailers[li]]) if towed else (x, y, th)
                V[:, i], sent[:, i], e[:, i] = block.laws[li](
                    t, pose, (v1, v2), tuple(cur_l[i]), tuple(om_l[i]))
                # read now: robots of one resolved scenario share one (stateless) law
                block.problems[li] = getattr(block.specs[li].controller, "problem", None)
        if block.pose_seen:  # as the single run's record: the true pose and its error
            e = true_error(e, truth[0][:3], qv[:3])
            self.metrics.update_seen(rows, truth[0][:3], qv[:3])
            qv = np.vstack((truth[0][:3], qv[3:]))
        applied = block.drive.applied(sent, block.sel)
        if block.train is not None:  # as the single run's task: clip, the train, clip
            applied = block.drive.applied(
                block.train.applied(applied, truth[1], truth[2], block.local), block.sel)
        worst = self.metrics.update(rows, t, e, V, applied, current, block.t_prev)
        for c, adr in enumerate(self.io.ctrl_adr):
            self.ctrl[rows, adr] = applied[c]
        if self.model_rows is not None:
            self.events.due(t, self.model_rows, sims.tolist())
        block.last = (sims, (t, qv, current, omega, V, applied, e))
        for p, ts in enumerate(self.sample_times):
            if t >= ts and np.isnan(self.samples[sims[0], p, 0]):
                self.samples[rows, p] = self._record(block.last[1], slice(None))
        # stops after this record, as the runner's: its error, its voltages, its end
        stops = [(int(sims[i]), block.why(i, reason), "diverged") for i, reason in
                 stop_reasons(t, worst, block.abort, (V, sent), S)]
        if block.uniform_end:  # one int comparison: np.any of a bool costs µs every step
            ended = sims if block.j == block.final_j else sims[:0]
        else:
            ended = sims[block.last_step == block.j]
        if ended.size:
            stopped = {sim for sim, _, _ in stops}
            stops += [(int(sim), "", "completed") for sim in ended if int(sim) not in stopped]
        if stops:
            self._stop(stops)
        block.t_prev = t
        block.j += 1

    @staticmethod
    def _record(columns: tuple, sel: Any) -> np.ndarray:
        """Rows of the record (t, q, v, I, ω, V, V_applied, e) from a control step's
        signals, for the robots ``sel`` of that step."""
        t, qv, current, omega, V, applied, e = columns
        qv = qv[:, sel]
        return np.vstack((np.full(qv.shape[1], t), qv, current[:, sel], omega[:, sel],
                          V[:, sel], applied[:, sel], e[:, sel])).T

    # ------------------------------------------------------------------ results

    def bytes_per_robot(self) -> dict[str, float]:
        b, n = self.batch, self.n
        expanded = 0
        for name in mjbatch.MODEL_FIELDS:
            values = b.expanded(name)
            if values is not None:
                expanded += values.nbytes
        law = sum(bl.law.nbytes for bl in self.blocks if bl.law is not None)
        noise = sum(bl.sensing.draws.nbytes + bl.sensing.std_all.nbytes for bl in self.blocks
                    if not bl.sensing.perfect)
        out = {
            "state row (mjSTATE_INTEGRATION)": b.state.nbytes / n,
            "warning counters": b.warning.nbytes / n,
            "expanded model fields": expanded / n,
            "law parameters (per-robot arrays)": law / n,
            "online metrics": self.metrics.nbytes / n,
            "ctrl range": (self.lo.nbytes + self.hi.nbytes) / n,
            "last record and samples": (self.last.nbytes + self.samples.nbytes) / n,
            "sensor-noise draws": noise / n,
        }
        out["total"] = sum(out.values())
        return out

    def _result(self) -> BatchResult:
        mt = self.metrics
        with np.errstate(all="ignore"):
            rms = np.sqrt(mt.sum_e2 / mt.count[:, None, :])
        mx = np.where(mt.count[:, None, :] > 0, mt.max_e, np.nan)
        rms_l, max_l = rms.transpose(2, 0, 1).tolist(), mx.transpose(2, 0, 1).tolist()
        settle = [[None if math.isnan(x) else x for x in row] for row in mt.settle.T.tolist()]
        scalars = np.column_stack((mt.records, mt.t_last, *mt.peaks, mt.clipped_time,
                                   mt.energy, mt.seen_error)).tolist()
        results: list[RobotResult | None] = [None] * self.n
        for sim, robot in enumerate(self.order):
            status = self.status[sim]
            records, t_end, pV, pVa, pI, clipped, energy, seen = scalars[sim]
            results[robot] = RobotResult(
                status=status if status != "running" else "completed",
                reason=self.reason[sim],
                stop_time=self.stop_time[sim] if status == "diverged" else None,
                records=int(records), t_end=t_end, windows=mt.windows,
                rms_e=tuple(tuple(r) for r in rms_l[sim]),
                max_e=tuple(tuple(r) for r in max_l[sim]),
                thresholds=mt.thresholds, settling=tuple(settle[sim]),
                peak_V=pV, peak_V_applied=pVa, peak_I=pI, clipped_time=clipped,
                energy=energy, seen_error=seen,
                samples=tuple(_sample_of(row) for row in self.samples[sim]),
                last=_sample_of(self.last[sim]))
        return BatchResult(robots=results, bytes_per_robot=self.bytes_per_robot(),
                           physics_steps=self.physics_steps, robot_steps=self.robot_steps)


def run_batch(model: mujoco.MjModel, robots: Sequence[RobotSpec], *, nthread: int = 1,
              vectorise: bool = True, windows: Sequence[float] = (0.0,),
              thresholds: Sequence[float] = (1e-2, 1e-3),
              sample_times: Sequence[float] = ()) -> BatchResult:
    """Run the closed loops of ``robots`` on ``model`` together; see the module docstring.

    nthread: mujoco.batch threads (1: this thread only). vectorise: False runs every law
    robot by robot through its scalar form (the single run's arithmetic: bit-identical
    trajectories). windows: the start times (s) of the RMS / max |e| windows.
    thresholds: of the settling times. sample_times: record each robot's state at the
    first control step at or after each of these times (s).
    """
    return BatchRun(model, robots, nthread=nthread, vectorise=vectorise, windows=windows,
                    thresholds=thresholds, sample_times=sample_times).run()


__all__ = ["BatchResult", "BatchRun", "Payload", "RobotResult", "RobotSpec", "Sample",
           "run_batch"]
