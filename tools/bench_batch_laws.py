"""µs per robot-step of the vectorised laws (each law's ``batch_form``, evaluate_batch)
against the loop over their scalar controllers (Controller.step, what a single run calls),
one thread: the wheel-speed cascades kanayama and jiang_nijmeijer (WheelSpeedBatch) and the
Fu family's fu2018_bounded (at 48 V, the region-of-attraction sweep's supply, and at 12 V
with an 8 A current limit, where its clamp and voltage window act), fu2018_torque,
fu2018_adaptive, and fu2018_trailer (the robot towing one trailer, on the chained sine of
scenarios/trailer_sine.yaml: its states carry the trailer's heading).

N robots track the paper's circle at 1 kHz, with per-robot gains (so the batch holds (N,)
parameter rows, not broadcast floats); the measured states are random (poses within 1 m
and 1 rad of the reference, speeds within ±2, currents within ±15 A, motor speeds within
±200 rad/s), prepared before timing: the scalar loop is given Python tuples, the batch
(k, N) rows. A robot-step is one control step of one robot. Each form runs ``--steps``
consecutive control steps per repeat (a stateful law from its reset); the median over
``--repeats`` is printed, and the best (on a machine other jobs load, the least disturbed
repeat).

    python tools/bench_batch_laws.py [--n 256] [--steps 100] [--repeats 7] [--laws a,b]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one thread (before numpy loads its BLAS)

import argparse  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from nh_mj.core.controllers.base import ControllerContext  # noqa: E402
from nh_mj.core.controllers.fu2018_adaptive import FuAdaptiveController  # noqa: E402
from nh_mj.core.controllers.fu2018_bounded import FuBoundedController  # noqa: E402
from nh_mj.core.controllers.fu2018_torque import FuTorqueController  # noqa: E402
from nh_mj.core.controllers.fu2018_trailer import FuTrailerController  # noqa: E402
from nh_mj.core.controllers.jiang_nijmeijer import JiangNijmeijerController  # noqa: E402
from nh_mj.core.controllers.kanayama import KanayamaController  # noqa: E402
from nh_mj.core.params import PlantParams  # noqa: E402
from nh_mj.core.reference import Ellipse, Reference, make_reference  # noqa: E402
from nh_mj.core.trailer import TrailerTrain  # noqa: E402
from nh_mj.core.trailer_dynamics import TrailerParams  # noqa: E402
from nh_mj.core.trailer_reference import ChainedSine, TrainReference  # noqa: E402
from nh_mj.io.lmi_cache import cached_design  # noqa: E402

# label -> (law, the gain spread over the robots, supply (V), current limit (A))
LAWS = {"kanayama": (KanayamaController, "kx", 48.0, math.inf),
        "jiang_nijmeijer": (JiangNijmeijerController, "cx", 48.0, math.inf),
        "fu2018_bounded": (FuBoundedController, "k1", 48.0, math.inf),
        "fu2018_bounded 12V 8A": (FuBoundedController, "k1", 12.0, 8.0),
        "fu2018_torque": (FuTorqueController, "k1", 48.0, math.inf),
        "fu2018_adaptive": (FuAdaptiveController, "k1", 48.0, math.inf),
        "fu2018_trailer": (FuTrailerController, "k1", 48.0, math.inf)}
RATE = 1000.0
TRAILER = TrailerParams(m_t=3.25, J_t=0.0877667, d=0.5)  # models/diffdrive_trailer's


def _reference(cls: type) -> Reference:
    """The paper's circle, or for the trailer law scenarios/trailer_sine.yaml's chained sine."""
    if cls is not FuTrailerController:
        return make_reference(Ellipse(a=2.0, b=2.0, rate=1.0))
    curve = TrainReference(ChainedSine(4, 0.6, 0.2, 0.6), TrailerTrain((TRAILER.d,)))
    return Reference(curve, cls.heading_band(curve, cls.Options()))


def controllers(label: str, n: int) -> list:
    """n controllers of ``label`` on the circle, the gain spread over 1..3."""
    cls, gain, supply, limit = LAWS[label]
    context = ControllerContext(PlantParams(), _reference(cls), rate=RATE, supply=supply,
                                current_limit=limit, design=cached_design,
                                trailers=(TRAILER,) if cls is FuTrailerController else ())
    return [cls(context, cls.Options(**{gain: 1.0 + 2.0 * i / max(n - 1, 1)}))
            for i in range(n)]


def states(cs: list, steps: int, seed: int) -> list[tuple[float, np.ndarray, np.ndarray,
                                                          np.ndarray]]:
    """(t, qv (5 + k, n), current (2, n), omega (2, n)) of each step: the trailers'
    headings (k rows) within 0.3 rad of the tractor's, inside the chained form's domain."""
    rng = np.random.default_rng(seed)
    n, k_trailers = len(cs), cs[0].trailers
    out = []
    for k in range(steps):
        t = k / RATE
        qv = np.empty((5 + k_trailers, n))
        spread = 0.3 if k_trailers else 1.0  # a train stays where its chained form exists
        qv[:3] = (np.array(cs[0].reference.sample(t).qd)[:, None]
                  + rng.uniform(-spread, spread, (3, n)))
        qv[5:] = qv[2] + rng.uniform(-0.3, 0.3, (k_trailers, n))
        qv[3:5] = rng.uniform(-2, 2, (2, n))
        out.append((t, qv, rng.uniform(-15, 15, (2, n)), rng.uniform(-200, 200, (2, n))))
    return out


def time_batch(cs: list, inputs: list) -> float:
    """Seconds of ``len(inputs)`` evaluate_batch calls (the batch built and reset before)."""
    batch = type(cs[0]).vectorised_form()(cs)
    batch.reset()
    start = time.perf_counter()
    for t, qv, current, omega in inputs:
        batch.evaluate_batch(t, qv, current, omega)
    return time.perf_counter() - start


def time_scalar(cs: list, inputs: list) -> float:
    """Seconds of the same steps through each controller's ``step``."""
    pose = [0, 1, 2, *range(5, 5 + cs[0].trailers)]  # (x, y, θ0, θ1..θk)
    rows = [(t, [(tuple(qv[pose, i].tolist()), tuple(qv[3:5, i].tolist()),
                  tuple(current[:, i].tolist()), tuple(omega[:, i].tolist()))
                 for i in range(len(cs))]) for t, qv, current, omega in inputs]
    for c in cs:
        c.reset()
    start = time.perf_counter()
    for t, per_robot in rows:
        for c, (q, v, current, omega) in zip(cs, per_robot, strict=True):
            c.step(t, q, v, current, omega)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=256)
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--laws", default=",".join(LAWS), help="comma-separated labels")
    args = parser.parse_args()
    robot_steps = args.n * args.steps
    print(f"N = {args.n}, {args.steps} steps, {args.repeats} repeats: µs per robot-step, "
          "median (best)")
    for kind in args.laws.split(","):
        cs = controllers(kind, args.n)
        inputs = states(cs, args.steps, seed=0)
        batch, scalar = [], []
        for _ in range(args.repeats):  # interleaved, so a slow spell hits both
            batch.append(time_batch(cs, inputs) / robot_steps * 1e6)
            scalar.append(time_scalar(cs, inputs) / robot_steps * 1e6)
        b, s = statistics.median(batch), statistics.median(scalar)
        print(f"{kind:22s} batch {b:6.3f} ({min(batch):.3f})   scalar {s:6.2f} "
              f"({min(scalar):.2f})   median ratio {s / b:.0f}x")


if __name__ == "__main__":
    main()
