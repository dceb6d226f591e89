"""The closed-loop kernel: everything between a law and MuJoCo, written once, for N ≥ 1
robots as columns.

The dm_control task (one robot: :mod:`nh_mj.sim.task`), the batch engine (N robots:
:mod:`nh_mj.sweeps.batch`) and the ideal plant (:func:`nh_mj.run.loop.run_closed_loop`)
all go through these pieces, so that a single run and a sweep row are the same
computation by construction:

- :class:`RobotIO`: the robot's addresses in a compiled model; the readout of the state
  (pose of O, body velocity, motor-shaft speeds, armature currents) from its columns;
  the placement of a robot at a pose;
- :class:`Events`: the disturbances, applied and undone at the control steps, on
  :class:`ModelRows` (one robot's MjModel, or a batch's per-simulation fields);
- and, from :mod:`nh_mj.core.robot_io` (shared with the ideal plant): ``Sensing``, what
  the law sees of the truth (the true state, or a noisy pose, the wheel encoders'
  velocity and noisy currents, from a generator seeded per robot); ``Drive``, the law's
  voltages → ctrl, clipped to each robot's supply; ``stop_reasons``, divergence
  (non-finite state or voltage, a tracking error past the abort bound).

Arrays hold one robot per column: signals are (k, n). Frames: world z up; q = (x, y, θ) of
O, the axle midpoint, with forward axis (−sin θ, cos θ) (θ = 0 faces +y, the paper's
convention); v = (v1 forward m/s, v2 yaw rate rad/s); currents in A, speeds in rad/s.

The physics step is ``mj_step`` (dm_control's ``legacy_step = False``): a change made
between two steps (a voltage, a disturbance) acts from the next physics step on, in a
single run and in a batch alike. The readout uses only the state (qpos, qvel, the
current state), which is current right after the step; MuJoCo's derived quantities
(body positions, contacts) are those of the step's start, so a rendered frame shows the
robot one physics step (1 ms in the shipped scenarios) before the record of its time.
(Before the kernel, single runs took dm_control's legacy step, ``mj_step2`` then
``mj_step1``: a disturbance acted one physics step later, and a robot started moving saw
ω = 0 in its first step's back-EMF.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from nh_mj.core.robot_io import Drive, Sensing, Sensors, stop_reasons
from nh_mj.sim import robot_model
from nh_mj.sim.build import DROP_BODY
from nh_mj.sim.disturbances import Disturbance

_OBJ = mujoco.mjtObj
STACK = 17
"""Rows of the stacked state: the free joint's qpos (x, y, z, w, qx, qy, qz) and qvel (6),
the wheels' qvel (2), the armature currents (2)."""


def _heading_and_velocity(w, qx, qy, qz, vx, vy, vz, ax, ay, az, atan2):
    """θ, v1, v2 of the free joint's unit quaternion (w, x, y, z) and its velocities
    (world-frame linear, local-frame angular), as :func:`robot_model.chassis_axes` gives
    the axes, for floats or rows of robots alike (one sequence of operations: the same
    numbers either way). θ = atan2(−f_x, f_y), v1 = vel · f, v2 = r · ω with f the
    forward axis and r the world-z row of the rotation."""
    f0 = (qx * qy - w * qz) * 2.0
    f1 = 1.0 - (qx * qx + qz * qz) * 2.0
    f2 = (qy * qz + w * qx) * 2.0                            # also r1
    r0 = (qx * qz - w * qy) * 2.0
    r2 = 1.0 - (qx * qx + qy * qy) * 2.0
    return atan2(-f0, f1), (vx * f0 + vy * f1) + vz * f2, (ax * r0 + ay * f2) + az * r2


class RobotIO:
    """The differential-drive robot in a compiled model: its addresses, looked up once,
    and the maps between the MuJoCo state and the law's signals."""

    def __init__(self, model: mujoco.MjModel) -> None:
        m = model
        self.chassis = mujoco.mj_name2id(m, _OBJ.mjOBJ_BODY, robot_model.CHASSIS)
        free = m.body_jntadr[self.chassis]
        self.qadr, self.vadr = int(m.jnt_qposadr[free]), int(m.jnt_dofadr[free])
        wheels = [mujoco.mj_name2id(m, _OBJ.mjOBJ_JOINT, w) for w in robot_model.WHEELS]
        self.wheel_dofs = [int(m.jnt_dofadr[j]) for j in wheels]
        self.wheel_qadr = [int(m.jnt_qposadr[j]) for j in wheels]  # the angles (rad)
        motors = [mujoco.mj_name2id(m, _OBJ.mjOBJ_ACTUATOR, a) for a in robot_model.MOTORS]
        self.gear = np.array([float(m.actuator_gear[a, 0]) for a in motors])
        self.gear_col = self.gear[:, None]
        self.gears = self.gear.tolist()  # floats, for truth_of
        # MuJoCo 4: controls are indexed by actuator_ctrladr, not by actuator id
        self.ctrl_adr = [int(m.actuator_ctrladr[a]) for a in motors]
        if not all(m.actuator_ctrllimited[a] for a in self.ctrl_adr):
            raise ValueError("the motors' ctrlrange must be limited (the supply)")
        self.ctrlrange = np.array([m.actuator_ctrlrange[a] for a in self.ctrl_adr])  # (2, 2)
        if not (np.all(self.ctrlrange[:, 0] == -self.ctrlrange[:, 1])
                and self.ctrlrange[0, 1] == self.ctrlrange[1, 1]):
            raise ValueError("the motors' ctrlrange must be one symmetric supply ±V for both "
                             f"(the laws are told one supply), got {self.ctrlrange.tolist()}")
        # (data field, indices): plugin_state (plugin motors) or act (built-in <dcmotor>)
        self.current_field, idx = robot_model.current_source(m, motors)
        self.current_idx = [int(i) for i in idx]
        self.wheel_geoms = [mujoco.mj_name2id(m, _OBJ.mjOBJ_GEOM, g)
                            for g in robot_model.WHEEL_GEOMS]
        self.drop_body = mujoco.mj_name2id(m, _OBJ.mjOBJ_BODY, DROP_BODY)
        self.P, self.E = robot_model.wheel_radius(m), robot_model.half_axle(m)
        # towed trailers: the hitch hinges (angle = θ_i − θ_(i−1) = −φ_i) and the wheels
        self.trailers = robot_model.trailer_count(m)
        hitches = [m.joint(robot_model.HITCH.format(i)).id
                   for i in range(1, self.trailers + 1)]
        self.hitch_qadr = [int(m.jnt_qposadr[j]) for j in hitches]
        self.hitch_vadr = [int(m.jnt_dofadr[j]) for j in hitches]
        self.trailer_wheel_vadr = [[int(m.jnt_dofadr[m.joint(w.format(i)).id])
                                    for w in robot_model.TRAILER_WHEELS]
                                   for i in range(1, self.trailers + 1)]
        self.trailer_Et = [robot_model.trailer_half_track(m, i)
                           for i in range(1, self.trailers + 1)]
        self.trailer_P = [robot_model.trailer_wheel_radius(m, i)
                          for i in range(1, self.trailers + 1)]
        self.trailer_d = tuple(p.d for p in robot_model.trailer_params(m))

    def stack_columns(self, qpos0: int, qvel0: int, cur0: int) -> np.ndarray:
        """The STACK columns of a state row whose qpos, qvel and current field start at
        these offsets (the batch's mjSTATE_INTEGRATION rows)."""
        return np.array([qpos0 + self.qadr + k for k in range(7)]
                        + [qvel0 + self.vadr + k for k in range(6)]
                        + [qvel0 + d for d in self.wheel_dofs]
                        + [cur0 + i for i in self.current_idx])

    def truth(self, S: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(qv, current, omega) of stacked states S (STACK, n): qv (5, n) = (x, y, θ, v1,
        v2) with θ = atan2(−f_x, f_y) ∈ (−π, π] (f the chassis forward axis), v1 = vel·f,
        v2 = the world-z row of the rotation times the local angular velocity; currents
        (2, n); motor-shaft speeds ω = gear · wheel speed (2, n)."""
        th, v1, v2 = _heading_and_velocity(*S[3:13], np.arctan2)
        qv = np.array((S[0], S[1], th, v1, v2))  # np.stack: the same, at thrice the cost
        return qv, np.array(S[15:17]), S[13:15] * self.gear_col

    def truth_of(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`truth` of one robot's MjData, (k, 1) arrays: the same operations on its
        floats (elementwise IEEE arithmetic, and numpy's arctan2 element for element, are
        the same for one robot as for one column of many), without the cost of numpy's
        small-array calls: the state is read as lists, the result made as one array."""
        qa, va = self.qadr, self.vadr
        qpos, qvel = data.qpos.tolist(), data.qvel.tolist()  # whole: cheaper than slices
        x, y, _, *quat = qpos[qa:qa + 7]
        th, v1, v2 = _heading_and_velocity(*quat, *qvel[va:va + 6], np.arctan2)
        current = getattr(data, self.current_field).tolist()
        (d1, d2), (c1, c2), (g1, g2) = self.wheel_dofs, self.current_idx, self.gears
        S = np.array([x, y, th, v1, v2, current[c1], current[c2], qvel[d1] * g1,
                      qvel[d2] * g2])[:, None]
        return S[:5], S[5:7], S[7:]

    def wheel_angles(self, qpos: np.ndarray) -> np.ndarray:
        """The wheel joints' angles (2, n) (rad; positive rolls forward) of qpos rows
        (n, nq) (a batch's, or one MjData's as (1, nq))."""
        return qpos[:, self.wheel_qadr].T

    def trailer_headings(self, qpos: np.ndarray, theta0: np.ndarray) -> np.ndarray:
        """The trailers' headings (k, n) (rad) of qpos rows (n, nq) and the tractor's
        headings θ0 (n,): θ_i = θ_(i−1) + hitch_i, the hinge angles read as a hitch
        encoder would (perfectly), added to the tractor's heading the law sees."""
        return theta0 + np.cumsum(qpos[:, self.hitch_qadr].T, axis=0)

    def encoder_velocity(self, omega: np.ndarray) -> np.ndarray:
        """v = (v1, v2) (2, n) from motor-shaft speeds (2, n) by the no-slip kinematics."""
        w1, w2 = omega[0] / self.gear[0], omega[1] / self.gear[1]
        return np.array([self.P * (w1 + w2) / 2.0, self.P * (w1 - w2) / (2.0 * self.E)])

    def place(self, qpos: np.ndarray, qvel: np.ndarray, pose: Sequence[float],
              velocity: Sequence[float], hitch: Sequence[float] = ()) -> None:
        """Put O at q = (x, y, θ) on the floor, moving at v = (v1, v2) with rolling wheels,
        in one robot's qpos and qvel (an MjData's, or a batch row); the trailers (if any)
        at the hitch angles φ_i = θ_(i−1) − θ_i (rad; none given: 0), each following the
        unit ahead without side slip (θ̇_i = v_(i−1) sin φ_i / d_i) on rolling wheels."""
        qa, va = self.qadr, self.vadr
        x, y, th = (float(c) for c in pose)
        v1, v2 = (float(c) for c in velocity)
        qpos[qa:qa + 2] = (x, y)
        qpos[qa + 3:qa + 7] = (math.cos(th / 2), 0.0, 0.0, math.sin(th / 2))
        qvel[va:va + 3] = (-math.sin(th) * v1, math.cos(th) * v1, 0.0)
        qvel[va + 3:va + 6] = (0.0, 0.0, v2)  # local frame; z is shared
        for adr, sign in zip(self.wheel_dofs, (1.0, -1.0), strict=True):
            qvel[adr] = (v1 + sign * self.E * v2) / self.P
        if not self.trailers:
            return
        phis = tuple(float(p) for p in hitch) or (0.0,) * self.trailers
        speed, rate = v1, v2  # of the unit ahead
        for i, phi in enumerate(phis):
            qpos[self.hitch_qadr[i]] = -phi
            rate_i = speed * math.sin(phi) / self.trailer_d[i]
            qvel[self.hitch_vadr[i]] = rate_i - rate
            speed *= math.cos(phi)
            rate = rate_i
            for adr, sign in zip(self.trailer_wheel_vadr[i], (1.0, -1.0), strict=True):
                qvel[adr] = (speed + sign * self.trailer_Et[i] * rate) / self.trailer_P[i]


class ModelRows:
    """The model and data fields a disturbance changes, one row per robot: views of one
    MjModel/MjData (a single run, one row) or a batch's per-simulation arrays."""

    def __init__(self, io: RobotIO, body_mass: np.ndarray, body_pos: np.ndarray,
                 body_inertia: np.ndarray, geom_friction: np.ndarray,
                 xfrc_applied: np.ndarray) -> None:
        self.io = io
        self.body_mass, self.body_pos, self.body_inertia = body_mass, body_pos, body_inertia
        self.geom_friction, self.xfrc_applied = geom_friction, xfrc_applied
        drop, geoms = io.drop_body, io.wheel_geoms
        self.compiled = (body_pos[:, drop].copy(), body_mass[:, drop].copy(),
                         body_inertia[:, drop].copy(), geom_friction[:, geoms].copy())

    @classmethod
    def of_single(cls, io: RobotIO, model: mujoco.MjModel, data: mujoco.MjData) -> ModelRows:
        return cls(io, model.body_mass[None], model.body_pos[None], model.body_inertia[None],
                   model.geom_friction[None], data.xfrc_applied[None])

    def drop_payload(self, row: int, mass: float, offset: Sequence[float]) -> None:
        """A point-like mass (kg) fixed to the chassis at ``offset`` from O in the chassis
        frame (m), at run time (derived constants are not recomputed)."""
        b = self.io.drop_body
        self.body_pos[row, b] = offset
        self.body_mass[row, b] = mass
        self.body_inertia[row, b] = 1e-6 * mass

    def restore_payload(self, row: int) -> None:
        b = self.io.drop_body
        pos, mass, inertia, _ = self.compiled
        self.body_pos[row, b], self.body_mass[row, b] = pos[row], mass[row]
        self.body_inertia[row, b] = inertia[row]

    def set_wheel_friction(self, row: int, friction: float) -> None:
        for g in self.io.wheel_geoms:
            self.geom_friction[row, g, 0] = friction

    def restore_wheel_friction(self, row: int) -> None:
        self.geom_friction[row, self.io.wheel_geoms] = self.compiled[3][row]

    def push(self, row: int, force: Sequence[float]) -> None:
        """A world-frame horizontal force at the chassis CoM (N); zero to stop."""
        self.xfrc_applied[row, self.io.chassis, :3] = (force[0], force[1], 0.0)


class Events:
    """Each robot's disturbances, applied at the first control step at or after their time
    and undone at the first at or after their end (and before every episode)."""

    def __init__(self, events: Sequence[Sequence[Disturbance]]) -> None:
        self.events = [sorted(ev, key=lambda e: e.t) for ev in events]
        self.any = any(self.events)
        self.reset()

    def reset(self) -> None:
        self.pending = [list(ev) for ev in self.events]
        self.active: list[list[Disturbance]] = [[] for _ in self.events]
        self.next_t = self._next_time()

    def _next_time(self) -> float:
        """The earliest time (s) at which something is due for some robot (inf: never)."""
        starts = [ev[0].t for ev in self.pending if ev]
        ends = [e.end() for ev in self.active for e in ev]
        return min(starts + ends, default=math.inf)

    def drop(self, rows: Sequence[int]) -> None:
        """Forget what is still to come for ``rows`` (stopped robots): their events no
        longer hold the next due time back."""
        for row in rows:
            self.pending[row], self.active[row] = [], []
        self.next_t = self._next_time()

    def restore_all(self, target: ModelRows) -> None:
        """Undo every robot's disturbances (before an episode)."""
        for row, ev in enumerate(self.events):
            for event in reversed(ev):
                event.restore(target, row)

    def due(self, t: float, target: ModelRows, rows: Sequence[int]) -> None:
        """Apply and undo what is due at control time t (s) for ``rows``."""
        if t + 1e-12 < self.next_t:
            return  # nothing due for any robot: most control steps
        for row in rows:
            pending, active = self.pending[row], self.active[row]
            while pending and pending[0].t <= t + 1e-12:
                event = pending.pop(0)
                event.apply(target, row)
                if event.end() is not None:
                    active.append(event)
            for event in [e for e in active if e.end() <= t + 1e-12]:
                event.restore(target, row)
                active.remove(event)
        self.next_t = self._next_time()




__all__ = ["STACK", "Drive", "Events", "ModelRows", "RobotIO", "Sensing", "Sensors",
           "stop_reasons"]
