"""The dm_control task: a ``Physics`` with named accessors and a tracking ``Task``.

In the manner of dm_control's suite: :class:`DiffDrivePhysics` reads the robot's state
by name (pose of O, body velocities, wheel and motor speeds, motor currents, voltages);
:class:`TrackingTask` sets the initial state, exposes the two motor voltages as the
action (bounded by the supply) and returns what the controller measures. The controller
runs as the policy (:mod:`nh_mj.sim.policy`) on the ``Environment`` loop.

Frames: world z up; q = (x, y, θ) of O with forward axis (−sin θ, cos θ) (the paper's).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

from nh_mj.sim import gl  # noqa: F401  (the GL backend, before dm_control is imported)

# isort: split
import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl.control import Environment
from dm_control.rl.control import PhysicsError as PhysicsError  # re-exported for the runner
from dm_control.suite import base
from dm_env import specs

from nh_mj.core.drive_train import DriveConstants, DriveTrain, drive_elements
from nh_mj.core.realism import RealismElement
from nh_mj.core.reference import Reference
from nh_mj.core.sense_chain import SenseChain, sense_elements
from nh_mj.sim.disturbances import Disturbance
from nh_mj.sim.kernel import Drive, Events, ModelRows, RobotIO, Sensing, Sensors

__all__ = ["DiffDrivePhysics", "Environment", "PhysicsError", "Sensors", "TrackingTask",
           "make_environment"]


class DiffDrivePhysics(dm_mujoco.Physics):
    """Physics of the differential-drive robot, with named accessors.

    The accessors read through the closed-loop kernel's :class:`RobotIO` (the batch
    engine's readout, for one robot), from qpos/qvel and the motor current state, current
    right after a step. Addresses are looked up once (on construction, and again after
    ``copy()``). The step is ``mj_step`` (``legacy_step = False``, as in the batch; the
    task sets it again at every episode, since dm_control's Environment sets it too).
    """

    legacy_step = False

    def _reload_from_data(self, data) -> None:
        # dm_control calls this on construction, copy() and reload: look addresses up once.
        super()._reload_from_data(data)
        self.io = RobotIO(self.model.ptr)
        self.rows = ModelRows.of_single(self.io, self.model.ptr, self.data.ptr)
        lo, hi = self.io.ctrlrange.T
        self.drive = Drive(lo[:, None], hi[:, None])

    def _truth(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.io.truth_of(self.data.ptr)

    def pose(self) -> tuple[float, float, float]:
        """q = (x, y, θ) of O (m, m, rad), θ = atan2(−f_x, f_y) ∈ (−π, π] (θ = 0 faces +y)."""
        return tuple(self._truth()[0][:3, 0].tolist())

    def position(self) -> tuple[float, float]:
        """(x, y) of O (m)."""
        i = self.io.qadr
        x, y = self.data.ptr.qpos[i:i + 2].tolist()
        return x, y

    def body_velocity(self) -> tuple[float, float]:
        """v = (v1, v2): forward speed of O (m/s) and yaw rate (rad/s)."""
        return tuple(self._truth()[0][3:, 0].tolist())

    def wheel_speeds(self) -> tuple[float, float]:
        """Joint speeds of wheels 1 and 2 (rad/s); positive rolls forward."""
        i, j = self.io.wheel_dofs
        return float(self.data.ptr.qvel[i]), float(self.data.ptr.qvel[j])

    def motor_speeds(self) -> tuple[float, float]:
        """Motor-shaft speeds ω = gear × wheel speed (rad/s)."""
        return tuple(self._truth()[2][:, 0].tolist())

    def motor_currents(self) -> tuple[float, float]:
        """Armature currents (A): the DC-motor plugin's state, or the built-in <dcmotor>'s
        activation (:func:`robot_model.current_source`)."""
        state = getattr(self.data.ptr, self.io.current_field)
        i, j = self.io.current_idx
        return float(state[i]), float(state[j])

    def voltages(self) -> tuple[float, float]:
        """Terminal voltages applied now (V): the actuators' controls."""
        i, j = self.io.ctrl_adr
        return float(self.data.ptr.ctrl[i]), float(self.data.ptr.ctrl[j])

    def set_voltages(self, V: Sequence[float]) -> None:
        """Set the terminal voltages (V), clipped to the actuators' ctrlrange (the supply)
        by the kernel's :class:`Drive`."""
        (i, j), ctrl = self.io.ctrl_adr, self.data.ptr.ctrl
        ctrl[i], ctrl[j] = self.drive.applied_one(V)

    def set_pose(self, q: Sequence[float], v: Sequence[float],
                 hitch: Sequence[float] = ()) -> None:
        """Place O at q = (x, y, θ) on the floor, moving at v = (v1, v2) with rolling wheels,
        the trailers (if any) at the hitch angles φ_i = θ_(i−1) − θ_i (rad)."""
        self.io.place(self.data.qpos, self.data.qvel, q, v, hitch)


@dataclass
class TrackingTask(base.Task):
    """Track ``reference`` from ``initial_pose``/``initial_velocity``; action = voltages.

    The kernel's pieces for one robot: :class:`Sensing` gives the observation,
    :class:`Drive` clips the action to the supply into ctrl, :class:`Events` applies the
    disturbances at the control steps."""

    reference: Reference
    initial_pose: tuple[float, float, float]
    initial_velocity: tuple[float, float] = (0.0, 0.0)
    initial_hitch: tuple[float, ...] = ()
    """Hitch angles φ_i = θ_(i−1) − θ_i (rad) of the trailers at the start (none: 0)."""
    sensors: Sensors = field(default_factory=Sensors)
    events: tuple[Disturbance, ...] = ()
    realism: tuple[RealismElement, ...] = ()
    """The drive train's and the sensing chain's elements (nh_mj.core.realism)."""
    drive_constants: DriveConstants | None = None
    """What the drive train needs of the robot (required with drive elements)."""
    control_period: float = 1e-3
    """The control period (s): the encoders' and the current sensor's sample time."""

    def __post_init__(self) -> None:
        super().__init__(random=None)
        self._events = Events([self.events])
        self._sensing: Sensing | None = None
        self._chain: SenseChain | None = None
        self._train: DriveTrain | None = None
        if drive_elements(self.realism) and self.drive_constants is None:
            raise ValueError("a drive train needs drive_constants")

    def initialize_episode(self, physics: DiffDrivePhysics) -> None:
        physics.legacy_step = False  # mj_step, as the batch, whatever made the Environment
        self._events.restore_all(physics.rows)  # a previous episode's disturbances are gone
        self._events.reset()
        physics.set_pose(self.initial_pose, self.initial_velocity, self.initial_hitch)
        self._sensing = Sensing([self.sensors], physics.io.encoder_velocity)
        sense, drive = sense_elements(self.realism), drive_elements(self.realism)
        self._chain = SenseChain([sense], physics.io.gear_col, np.array([self.control_period]),
                                 physics.io.encoder_velocity) if sense else None
        self._train = DriveTrain([drive], self.drive_constants) if drive else None
        self._actuated: tuple[float, tuple[float, float]] | None = None

    def actuate(self, physics: DiffDrivePhysics, V: Sequence[float]) -> tuple[float, float]:
        """What reaches the motors at this control instant of what the law sends (V):
        through the drive train (if any), then clipped to the supply into ctrl. Once per
        control instant (the drive train's state advances once): a second call at the
        same time, the Environment's ``before_step`` after the runner's, returns the
        first one's voltages."""
        t = physics.data.ptr.time
        if self._actuated is not None and self._actuated[0] == t:
            return self._actuated[1]
        if self._train is not None:
            _, current, omega = physics._truth()
            V = self._train.applied(np.asarray(V, float).reshape(2, 1), current, omega)[:, 0]
        physics.set_voltages(V)
        applied = physics.voltages()
        self._actuated = (t, applied)
        return applied

    @property
    def drive_signals(self) -> dict[str, np.ndarray]:
        """The drive train's signals of the latest control step (empty without one)."""
        return self._train.signals if self._train is not None else {}

    def action_spec(self, physics: DiffDrivePhysics) -> specs.BoundedArray:
        """(V1, V2), terminal voltages of motors 1 and 2 (V), within the supply."""
        lo, hi = physics.io.ctrlrange.T
        return specs.BoundedArray(shape=(2,), dtype=np.float64, minimum=lo, maximum=hi,
                                  name="voltage")

    def before_step(self, action: np.ndarray, physics: DiffDrivePhysics) -> None:
        self.actuate(physics, action)
        self._events.due(physics.data.time, physics.rows, (0,))

    @property
    def pose_seen(self) -> bool:
        """Whether the law may see a pose other than the truth (measured or estimated)."""
        return not self.sensors.perfect_state or (self._chain is not None
                                                  and self._chain.estimates_pose)

    def seen(self) -> tuple[np.ndarray, np.ndarray]:
        """(true q, the q the law saw), each (3, 1), of the latest observation."""
        return self._seen

    def realism_values(self) -> dict[str, np.ndarray]:
        """The sensing chain's and the drive train's signals of the latest control step,
        and the pose the law saw (``q_seen``), by name."""
        return {"q_seen": self._seen[1], **(self._chain.signals if self._chain else {}),
                **self.drive_signals}

    def get_observation(self, physics: DiffDrivePhysics) -> dict[str, np.ndarray]:
        truth = physics._truth()
        qv, current, omega = self._sensing.measure(*truth)
        if self._chain is not None:
            angles = (physics.io.wheel_angles(physics.data.ptr.qpos[None])
                      if self._chain.needs_angles else None)
            qv, current, omega = self._chain.measure(qv, current, omega, angles,
                                                     truth=truth[0])
        self._seen = truth[0][:3], qv[:3]
        # a dict (ordered, as dm_control's OrderedDict, at a fifth of its cost)
        obs = dict(time=np.array([physics.data.time]), pose=qv[:3, 0],
                   velocity=qv[3:, 0], current=current[:, 0], motor_speed=omega[:, 0])
        if physics.io.trailers:  # their headings: the hitch encoders on the seen heading
            obs["trailers"] = physics.io.trailer_headings(physics.data.ptr.qpos[None],
                                                          qv[2])[:, 0]
        return obs

    def get_reward(self, physics: DiffDrivePhysics) -> float:
        """exp(−|p − pd|²/σ²), σ = 0.1 m: 1 on the reference, → 0 far from it."""
        qd = self.reference.sample(physics.data.time).qd
        x, y = physics.position()
        return float(math.exp(-((x - qd[0]) ** 2 + (y - qd[1]) ** 2) / 0.01))


def make_environment(model: mujoco.MjModel, task: TrackingTask, duration: float,
                     substeps: int) -> Environment:
    """The dm_control Environment: ``substeps`` physics steps per control step."""
    # a copy: disturbances change the physics' model, never the caller's
    physics = DiffDrivePhysics.from_model(wrapper.MjModel(copy.copy(model)))
    return Environment(physics, task, time_limit=duration, n_sub_steps=substeps,
                       legacy_step=False)  # mj_step, as the batch (nh_mj.sim.kernel)
