"""A user's own tracking law for nh-mj: copy this file, change the class, run it.

The law: input-output linearisation of a point B a distance ``b`` ahead of O (a textbook
design, e.g. Siciliano et al., "Robotics: Modelling, Planning and Control", 2009,
§11.6.3). With the forward axis f = (−sin θ, cos θ) (θ = 0 faces +y) and the left axis
n = (−cos θ, −sin θ), B = O + b f moves as ṗB = v1 f + b v2 n, an invertible map of
v = (v1, v2) (its determinant is b). Asking ṗB = ṗBd + k (pBd − pB) makes the error of B
decay like e^(−k t) along any reference: lines and figure eights too.

The wheel speeds that give v are turned into voltages by a static motor inversion with a
proportional speed correction, V = Ka ω_ref + kω (ω_ref − ω): no L dI/dt, no integrator.

Use it from a scenario (``examples/lookahead_circle.yaml``)::

    plugins: [lookahead_law.py]        # relative to the scenario file
    controller:
      kind: lookahead
      lookahead: {b: 0.2, k: 2.0}

and run ``nh-mj run examples/lookahead_circle.yaml`` or
``nh-mj compare examples/lookahead_circle.yaml --controllers fu2018,lookahead``.

Optional: a vectorised form for sweeps (:class:`LookaheadBatch`, declared as the law's
``batch_form``): the law's arithmetic is one function, :func:`command`, called on floats
by the scalar law and on arrays of robots by the batch form, so the two agree by
construction (to the ulps by which numpy's sin and cos may differ from the C library's).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nh_mj.core.controllers import Controller, option, register
from nh_mj.core.signals import Signal

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class LookaheadOptions:
    """Every field: a default, a description with its unit, and bounds (the scenario
    schema is made from these)."""

    b: float = option(0.2, "distance of the controlled point B ahead of O (m)", gt=0.0)
    k: float = option(2.0, "decay rate of B's position error (1/s)", gt=0.0)
    k_speed: float = option(0.5, "proportional motor-speed gain (V·s/rad)", ge=0.0)


def command(o_b, o_k, o_ks, P, E, Ka_n, n, q, qd, vd, omega, sin, cos):
    """(V, eB, v asked) of the law, for one robot (floats, ``math.sin``) or many (arrays
    of robots, ``np.sin``): one sequence of operations either way. q = (x, y, θ), qd, vd =
    (v1d, ωd) of the reference, omega = (ω1, ω2) motor-shaft speeds; Ka_n = (Ka·n)
    per motor, n the gears."""
    x, y, th = q
    xd, yd, thd = qd
    s, c, sd, cd = sin(th), cos(th), sin(thd), cos(thd)
    # B and its reference Bd, and Bd's velocity from the reference's (v1d, ωd).
    bx, by = x - o_b * s, y + o_b * c
    bdx, bdy = xd - o_b * sd, yd + o_b * cd
    v1d, wd = vd
    ex, ey = bx - bdx, by - bdy
    px = (-v1d * sd - o_b * wd * cd) - o_k * ex
    py = (v1d * cd - o_b * wd * sd) - o_k * ey
    # Solve ṗB = v1 f + b v2 n for v (f = (−s, c), n = (−c, −s)).
    v1 = -s * px + c * py
    v2 = (-c * px - s * py) / o_b
    w1, w2 = (v1 + E * v2) / P, (v1 - E * v2) / P  # wheel speeds (P, E: the paper's)
    V = (Ka_n[0] * w1 + o_ks * (n[0] * w1 - omega[0]),
         Ka_n[1] * w2 + o_ks * (n[1] * w2 - omega[1]))
    return V, (ex, ey), (v1, v2)


def _constants(law: Controller) -> tuple:
    """(b, k, k_speed, P, E, Ka·n, n) of one law, as :func:`command` takes them."""
    o, plant = law.options, law.context.plant
    m1, m2 = plant.motors
    return (o.b, o.k, o.k_speed, plant.robot.wheel_radius, plant.robot.half_axle,
            (m1.Ka * m1.gear, m2.Ka * m2.gear), (m1.gear, m2.gear))


class LookaheadBatch:
    """The law for N robots at once, what a sweep runs (``batch_form`` below): the same
    :func:`command` on arrays, one robot per column. Stateless, as the scalar law."""

    def __init__(self, controllers):
        from nh_mj.core.controllers.base import batch_controllers

        self.controllers = batch_controllers(LookaheadBatch, controllers)
        rows = [_constants(c) for c in self.controllers]
        b, k, ks, P, E = (np.array([r[i] for r in rows]) for i in range(5))
        Ka_n, n = (np.array([r[i] for r in rows]).T for i in (5, 6))
        self.constants = (b, k, ks, P, E, Ka_n, n)

    @property
    def nbytes(self):
        """Bytes of the per-robot parameters (what a robot of a sweep costs)."""
        return sum(np.asarray(c).nbytes for c in self.constants)

    def reset(self):
        """Nothing to restart: the law is stateless."""

    def select(self, keep):
        return LookaheadBatch([self.controllers[i] for i in np.asarray(keep).tolist()])

    def evaluate_batch(self, t, qv, current, omega):
        # each robot's own reference (a sweep may give robots different ones)
        samples = [c.reference.sample(t) for c in self.controllers]
        qd = np.array([s.qd for s in samples]).T
        vd = np.array([s.vd for s in samples]).T
        V, _, _ = command(*self.constants, qv[:3], qd, vd, omega, np.sin, np.cos)
        V = np.array(V)
        dth = qv[2] - qd[2]  # e = q − qd, the heading wrapped as the scalar record's
        e = np.array([qv[0] - qd[0], qv[1] - qd[1], dth - TWO_PI * np.round(dth / TWO_PI)])
        return V, V, e


@register
class LookaheadController(Controller):
    """Look-ahead point linearisation with a static motor inversion (a user's law)."""

    kind = "lookahead"
    summary = "example: input-output linearisation of a point ahead of O (examples/)"
    Options = LookaheadOptions
    diagnostics = (
        Signal("eB", 2, "m", "position error of the look-ahead point B", plot="own"),
        Signal("v_ref", 2, "m/s, rad/s", "body velocity asked"),
    )

    batch_form = LookaheadBatch  # optional: what makes sweeps of this law vectorised

    def evaluate(self, t, q, v, current, omega):
        ref = self.reference.sample(t)
        V, eB, v_ref = command(*_constants(self), q, ref.qd, ref.vd, omega, math.sin, math.cos)
        return V, (eB, v_ref)
