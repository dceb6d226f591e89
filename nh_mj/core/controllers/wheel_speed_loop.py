"""The wheel-speed loop shared by the kinematic baselines, and their common cascade.

A kinematic tracking law (Kanayama et al. 1990, Jiang & Nijmeijer 1997, …) gives a body
velocity command (v, ω); a practitioner runs it on a DC-motor robot through one speed loop
per wheel that turns the motor-shaft speed reference into a voltage. This module is that
loop (:class:`WheelSpeedLoop`, not a registered law) and the cascade around it
(:class:`WheelSpeedLaw`, the base of the registered kinematic baselines).

Speed references. The command (v, ω) maps to the motor-shaft speeds

    ω_ref,1 = n1 (v + E ω)/P,   ω_ref,2 = n2 (v − E ω)/P      (wheel 1 turns the robot CCW).

The loop, per motor i, at the control instants t_k = k Ts (Ts = 1/rate), voltage held:

    e_k = ω_ref,k − ω_k                                  (measured motor-shaft speed)
    V_k = Ka ω_ref,k + R I_ff,k + kp e_k + ki z_k        (z_k = Ts Σ_{j<k} e_j)
    z_{k+1} = z_k + Ts e_k   unless the anti-windup holds it.

Ka ω_ref is the back-EMF feed-forward: the voltage that keeps the shaft at ω_ref with no
current. R I_ff is the current feed-forward of the reference's acceleration (option
``accel_feedforward``): I_ff are the currents that give the reference's (v̇d, ω̇d) through
the law's model of the robot, m v̇ = (τ1 + τ2)/P, I0 ω̇ = E (τ1 − τ2)/P, τi = ni KNi Ii.
At exact tracking e = 0 and V = Ka ω + R I, the motor's steady equation (L İ left out).

Anti-windup: conditional integration (clamping; Åström & Hägglund, *Advanced PID Control*,
ISA 2006, §3.5): the integrator is held at a step where the unclipped voltage is at or
beyond the supply and the error would drive it further (V_k ≥ +supply with e_k > 0, or
V_k ≤ −supply with e_k < 0); otherwise it integrates. Without a supply limit it always
integrates. ``anti_windup: false`` integrates always (the plain PI, for comparison).

Gains, from the law's model of the robot and motors (:func:`design_gains`). With L İ left
out (the electrical pole R/L = 200 rad/s is 10× above the loop) the current is
I = (V − Ka ω)/R, and motor i alone (the other current zero) accelerates its shaft as

    J ω̇ = KN I,   J = P² / (n² (1/m + E²/I0))      (motor-side inertia, kg·m²),

i.e. ω̇ = b (V − Ka ω) with b = KN/(R J): a first-order plant with the back-EMF damping
as its pole, 1/τm = b Ka (τm = R J/(KN Ka), the electromechanical time constant). With
V = Ka ω_ref + kp e + ki z the back-EMF feed-forward turns that damping into a
proportional action on the error: ė = −b ((kp + Ka) e + ki z), ż = e, so the closed loop
is s² + b (kp + Ka) s + b ki. Placing it at s² + 2ζωc s + ωc² (``bandwidth`` ωc,
``damping`` ζ):

    kp = 2ζωc/b − Ka,   ki = ωc²/b.

Defaults, on the nominal robot (m = 10 kg, I0 = 0.5 kg·m², P = 0.05 m, E = 0.25 m;
n = 5, KN = Ka = 0.05, R = 1 Ω, L = 5 mH): J = 4.44e-4 kg·m², b = 112.5 rad/s²/V,
τm = 0.178 s; ωc = 20 rad/s and ζ = 1 give kp = 0.306 V·s/rad, ki = 3.56 V/rad. The choice
of ωc: well below the electrical pole R/L = 200 rad/s (10×, so leaving L out costs
≈ atan(0.1) = 6° of phase) and the sample rate (2π·1 kHz: ωc Ts = 0.02), and 10× above
the kinematic loops (≈ 2 rad/s with their default gains on the paper's circle), so that
the kinematic law sees the commanded velocity almost at once. kp must be ≥ 0, i.e.
ωc ≥ b Ka/(2ζ) = 2.8 rad/s: below that the back-EMF alone is faster (ControllerConfigError).

The two wheels with equal gains decouple into the forward mode (ω1 = ω2, inertia
J_f = P² m/(2n²) = 5e-4) and the turning mode (ω1 = −ω2, J_r = P² I0/(2E²n²) = 4e-4): the
design inertia J lies between them, so the modes get ωc √(J/J_mode) (18.9 and 21.1 rad/s)
and ζ √(J/J_mode) (0.94 and 1.05). The sampled loop with the zero-order hold and L is
checked on the model (:func:`sampled_loop_radius`): ControllerConfigError if unstable.
"""

from __future__ import annotations

import math
from abc import abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nh_mj.core.controllers.base import Controller, ControllerConfigError, ControllerContext
from nh_mj.core.options import check_bounds, option
from nh_mj.core.params import PlantParams
from nh_mj.core.reference import RefSample
from nh_mj.core.signals import Signal, wrap_to_pi

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class WheelSpeedLoopOptions:
    """Options of the per-wheel PI speed loop (the gains follow from the model)."""

    bandwidth: float = option(
        20.0, "ωc (rad/s): the loop's closed-loop poles are placed at s² + 2ζωc s + ωc² on "
        "the law's model; keep it well below R/L and the sample rate, above the kinematic "
        "loop", gt=0.0)
    damping: float = option(1.0, "ζ of the placed poles (−)", gt=0.0)
    accel_feedforward: bool = option(
        True, "add R I_ff, the currents of the reference's acceleration on the law's model")
    anti_windup: bool = option(
        True, "conditional integration: hold the integrator while the voltage is beyond "
        "the supply and the error pushes it further; false: plain PI")

    def __post_init__(self) -> None:
        check_bounds(self)


@dataclass(frozen=True)
class SpeedLoopGains:
    """The loop's gains per motor: kp (V·s/rad), ki (V/rad), from the design inertia J
    (kg·m², motor side) and b = KN/(R J) (rad/s² per V)."""

    kp: Vec2
    ki: Vec2
    inertia: Vec2
    b: Vec2


def motor_inertia(plant: PlantParams) -> Vec2:
    """J_i = P²/(n_i² (1/m + E²/I0)) (kg·m²): the inertia motor i's shaft sees when the
    other motor's current is zero (the diagonal of the model's inverse inertia)."""
    r = plant.robot
    c = 1.0 / r.m + r.half_axle * r.half_axle / r.I0
    return tuple(r.wheel_radius * r.wheel_radius / (mp.gear * mp.gear * c) for mp in plant.motors)  # type: ignore[return-value]


def design_gains(plant: PlantParams, bandwidth: float, damping: float) -> SpeedLoopGains:
    """kp = 2ζωc/b − Ka, ki = ωc²/b with b = KN/(R J) (module docstring);
    ControllerConfigError if kp < 0 (ωc below b Ka/(2ζ))."""
    J = motor_inertia(plant)
    kp, ki, bs = [], [], []
    for mp, Ji in zip(plant.motors, J, strict=True):
        b = mp.KN / (mp.R * Ji)
        k = 2.0 * damping * bandwidth / b - mp.Ka
        if not (math.isfinite(k) and math.isfinite(bandwidth * bandwidth / b)):
            raise ControllerConfigError(
                f"bandwidth {bandwidth:g} rad/s and damping {damping:g} give non-finite "
                "gains", option="speed_loop.bandwidth")
        if k < 0.0:
            raise ControllerConfigError(
                f"bandwidth {bandwidth:g} rad/s with damping {damping:g} gives kp = {k:.3g} "
                f"< 0: 2ζωc must exceed b Ka = {b * mp.Ka:.3g} rad/s, below which the "
                "back-EMF alone is faster than the loop; raise it",
                option="speed_loop.bandwidth")
        kp.append(k)
        ki.append(bandwidth * bandwidth / b)
        bs.append(b)
    return SpeedLoopGains(kp=(kp[0], kp[1]), ki=(ki[0], ki[1]), inertia=J, b=(bs[0], bs[1]))


def sampled_loop_radius(plant: PlantParams, gains: SpeedLoopGains, rate: float) -> float:
    """Spectral radius of the two sampled speed loops (zero-order hold, unsaturated) on the
    robot and motors of ``plant``, L included (a motor with L = 0 has I = (V − Ka ω)/R);
    below 1 means stable.

    Continuous part: ω̇_i = (n_i/P²)((τ1 + τ2)/m ± E²(τ1 − τ2)/I0), τ_j = n_j KN_j I_j,
    L İ = V − R I − Ka ω. Discrete: V_k = −kp ω_k + ki z_k, z_{k+1} = z_k − Ts ω_k.
    """
    r = plant.robot
    m1, m2 = plant.motors
    cp, cm = 1.0 / r.m + r.half_axle**2 / r.I0, 1.0 / r.m - r.half_axle**2 / r.I0
    # ω̇ = G τ (τ at the wheels), τ = diag(n KN) I.
    G = np.array([[m1.gear * cp, m1.gear * cm], [m2.gear * cm, m2.gear * cp]]) / r.wheel_radius**2
    G = G @ np.diag([m1.gear * m1.KN, m2.gear * m2.KN])
    Ka = np.array([m1.Ka, m2.Ka])
    R = np.array([m1.R, m2.R])
    L = np.array([m1.L, m2.L])
    inductive = [i for i in range(2) if L[i] > 0.0]
    nx = 2 + len(inductive)  # ω1, ω2, then the currents of motors with L > 0
    # x' = A x + B V; currents: I = Cx x + Dv V.
    Cx = np.zeros((2, nx))
    Dv = np.zeros((2, 2))
    for i in range(2):
        if L[i] > 0.0:
            Cx[i, 2 + inductive.index(i)] = 1.0
        else:
            Cx[i, i] = -Ka[i] / R[i]
            Dv[i, i] = 1.0 / R[i]
    A = np.zeros((nx, nx))
    B = np.zeros((nx, 2))
    A[:2] = G @ Cx
    B[:2] = G @ Dv
    for row, i in enumerate(inductive, start=2):
        A[row, i] = -Ka[i] / L[i]
        A[row] += -R[i] / L[i] * Cx[i]
        B[row, i] = 1.0 / L[i]
    Ts = 1.0 / rate
    M = np.zeros((nx + 2, nx + 2))
    M[:nx, :nx], M[:nx, nx:] = A, B
    from scipy.linalg import expm  # 0.25 s to import: only the speed-loop laws pay it

    E = expm(M * Ts)
    Phi, Gam = E[:nx, :nx], E[:nx, nx:]
    S = np.zeros((2, nx))
    S[0, 0] = S[1, 1] = 1.0
    Kx = -np.diag(gains.kp) @ S
    Kz = np.diag(gains.ki)
    closed = np.block([[Phi + Gam @ Kx, Gam @ Kz], [-Ts * S, np.eye(2)]])
    if not np.all(np.isfinite(closed)):
        return math.inf
    return float(np.max(np.abs(np.linalg.eigvals(closed))))


def wheel_speed_references(plant: PlantParams, v: float, w: float) -> Vec2:
    """Motor-shaft speeds (rad/s) of the body velocity (v m/s, ω rad/s)."""
    r = plant.robot
    m1, m2 = plant.motors
    P, E = r.wheel_radius, r.half_axle
    return m1.gear * (v + E * w) / P, m2.gear * (v - E * w) / P


def reference_acceleration(ref: RefSample) -> Vec2:
    """(v̇d m/s², ω̇d rad/s²) of the reference: ω̇d = u̇1d and, from v1d = u2d + x3d u1d
    with ẋ3d = x2d u1d (the chained system), v̇d = u̇2d + x2d u1d² + x3d u̇1d."""
    u1, _ = ref.ud
    u1_dot, u2_dot = ref.ud_dot
    return u2_dot + ref.xd[1] * u1 * u1 + ref.xd[2] * u1_dot, u1_dot


def feedforward_current(plant: PlantParams, accel: Vec2) -> Vec2:
    """Currents (A) that give the body acceleration (v̇, ω̇) on ``plant``'s model:
    τ1,2 = (P/2)(m v̇ ± I0 ω̇/E), I_i = τ_i/(n_i KN_i)."""
    r = plant.robot
    m1, m2 = plant.motors
    f, g = r.m * accel[0], r.I0 * accel[1] / r.half_axle
    P = r.wheel_radius
    return (0.5 * P * (f + g) / (m1.gear * m1.KN), 0.5 * P * (f - g) / (m2.gear * m2.KN))


class WheelSpeedLoop:
    """Two PI speed loops with back-EMF (and current) feed-forward and anti-windup at the
    supply; call :meth:`step` once per control step, :meth:`reset` before a run."""

    def __init__(self, plant: PlantParams, rate: float, supply: float,
                 options: WheelSpeedLoopOptions) -> None:
        self.options = options
        self.gains = design_gains(plant, options.bandwidth, options.damping)
        radius = sampled_loop_radius(plant, self.gains, rate)
        if not radius < 1.0:
            raise ControllerConfigError(
                f"the sampled speed loop at {rate:g} Hz is unstable on the model (spectral "
                f"radius {radius:.4g}); lower the bandwidth {options.bandwidth:g} rad/s",
                option="speed_loop.bandwidth")
        self.Ts = 1.0 / rate
        self.supply = supply
        self._Ka = (plant.motors[0].Ka, plant.motors[1].Ka)
        self._R = (plant.motors[0].R, plant.motors[1].R)
        self.z = [0.0, 0.0]

    def reset(self) -> None:
        """Clear the integrators."""
        self.z = [0.0, 0.0]

    def step(self, omega_ref: Vec2, omega: Vec2,
             current_ff: Vec2 = (0.0, 0.0)) -> tuple[Vec2, Vec2, Vec2, Vec2]:
        """One control step: (V, V_ff, z used in V (rad), held flags (1 held, 0 not))."""
        V, V_ff, z_used, held = [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]
        kp, ki = self.gains.kp, self.gains.ki
        supply = self.supply
        for i in range(2):
            e = omega_ref[i] - omega[i]
            ff = self._Ka[i] * omega_ref[i] + self._R[i] * current_ff[i]
            u = ff + kp[i] * e + ki[i] * self.z[i]
            hold = self.options.anti_windup and ((u >= supply and e > 0.0)
                                                 or (u <= -supply and e < 0.0))
            V[i], V_ff[i], z_used[i], held[i] = u, ff, self.z[i], 1.0 if hold else 0.0
            if not hold:
                self.z[i] += self.Ts * e
        return (V[0], V[1]), (V_ff[0], V_ff[1]), (z_used[0], z_used[1]), (held[0], held[1])


def robot_frame_error(q: Vec3, qd: Vec3) -> Vec3:
    """The reference's pose in the robot's frame (Kanayama et al. 1990, eq. of the error
    posture p_e = T_e (p_r − p)): e_x along the forward axis f = (−sin θ, cos θ), e_y
    along the left axis l = (−cos θ, −sin θ) (f turned +90°), e_θ = θd − θ wrapped to
    [−π, π]. Their x axis is forward; here θ = 0 faces +y, i.e. their heading is θ + π/2,
    so f, l are their (cos, sin), (−sin, cos) of θ + π/2. Units m, m, rad."""
    dx, dy = qd[0] - q[0], qd[1] - q[1]
    s, c = math.sin(q[2]), math.cos(q[2])
    return -s * dx + c * dy, -c * dx - s * dy, wrap_to_pi(qd[2] - q[2])


#: Diagnostics of every cascade, in the order :meth:`WheelSpeedLaw.evaluate` returns them.
CASCADE_SIGNALS: tuple[Signal, ...] = (
    Signal("e_robot", 3, "m, m, rad", "the reference in the robot frame: e_x forward, e_y "
           "left, e_θ = θd − θ as the law uses it", labels=("x", "y", "theta"), plot="own"),
    Signal("v_ref", 2, "m/s, rad/s", "reference velocity (vr, ωr)"),
    Signal("v_cmd", 2, "m/s, rad/s", "velocity (v, ω) the kinematic law commands"),
    Signal("omega_ref", 2, "rad/s", "motor-shaft speed references of v_cmd", plot="omega"),
    Signal("I_ff", 2, "A", "current feed-forward of the reference's acceleration"),
    Signal("V_ff", 2, "V", "feed-forward voltage Ka ω_ref + R I_ff"),
    Signal("integrator", 2, "rad", "speed-loop integrators z = ∫(ω_ref − ω) dt"),
    Signal("held", 2, "1", "1 where the anti-windup holds the integrator, else 0"),
)


@dataclass(frozen=True)
class _CascadeOptions:
    """The speed-loop section every cascade's Options carries (as ``speed_loop``)."""

    speed_loop: WheelSpeedLoopOptions = field(
        default_factory=WheelSpeedLoopOptions,
        metadata={"doc": "the per-wheel PI speed loop (nh_mj/core/controllers/"
                         "wheel_speed_loop.py)"})


class WheelSpeedLaw(Controller):
    """A kinematic law (v, ω) = kinematic(e, vr, ωr) run through :class:`WheelSpeedLoop`
    (not registered itself). Subclasses set kind, summary, Options (with a
    ``speed_loop: WheelSpeedLoopOptions`` field), diagnostics (:data:`CASCADE_SIGNALS`
    then their own) and implement :meth:`kinematic` and :meth:`extra_diagnostics`."""

    stateful = True
    Options: Any = _CascadeOptions

    def __init__(self, context: ControllerContext, options: Any = None) -> None:
        super().__init__(context, options)
        self.plant = context.plant
        self.loop = WheelSpeedLoop(context.plant, context.rate, context.supply,
                                   self.options.speed_loop)

    @classmethod
    def check_plant(cls, options: Any, plant: PlantParams, rate: float) -> None:
        """ControllerConfigError if the speed loop designed for ``plant`` is unstable on
        it when sampled at ``rate`` (the law's own model is checked at construction)."""
        loop = options.speed_loop
        gains = design_gains(plant, loop.bandwidth, loop.damping)
        radius = sampled_loop_radius(plant, gains, rate)
        if not radius < 1.0:
            raise ControllerConfigError(
                f"the sampled speed loop at {rate:g} Hz is unstable (spectral radius "
                f"{radius:.4g}); lower the bandwidth {loop.bandwidth:g} rad/s",
                option="speed_loop.bandwidth")

    def reset(self) -> None:
        self.loop.reset()

    def heading_error(self, wrapped: float) -> float:
        """The heading error the law uses, from θd − θ wrapped to [−π, π]."""
        return wrapped

    @abstractmethod
    def kinematic(self, e: Vec3, vr: float, wr: float) -> Vec2:
        """The commanded (v m/s, ω rad/s) for the robot-frame error e and the reference
        velocity (vr, ωr)."""

    @abstractmethod
    def extra_diagnostics(self, e: Vec3, vr: float, wr: float) -> tuple:
        """The law's own diagnostics (declared after :data:`CASCADE_SIGNALS`)."""

    def evaluate(self, t: float, q: Vec3, v: Vec2, current: Vec2,
                 omega: Vec2) -> tuple[Vec2, tuple]:
        ref = self.reference.sample(t)
        ex, ey, eth = robot_frame_error(q, ref.qd)
        e = (ex, ey, self.heading_error(eth))
        vr, wr = ref.vd
        vc, wc = self.kinematic(e, vr, wr)
        omega_ref = wheel_speed_references(self.plant, vc, wc)
        I_ff = (feedforward_current(self.plant, reference_acceleration(ref))
                if self.options.speed_loop.accel_feedforward else (0.0, 0.0))
        V, V_ff, z, held = self.loop.step(omega_ref, omega, I_ff)
        return V, (e, (vr, wr), (vc, wc), omega_ref, I_ff, V_ff, z, held,
                   *self.extra_diagnostics(e, vr, wr))
