"""Run metrics of N robots accumulated online, one control step at a time (no records kept).

What :func:`nh_mj.core.metrics.tracking_metrics`, the runner's electrical energy and its
``expect:`` checks compute from a run's full record, here updated in place at every
control step of a group of robots ``rows`` (a slice or an index array into the N robots),
from that step's t (s, shared by the group), e (n, 3), V asked and applied (n, 2) and
measured currents I (n, 2):

- per window start a_w (s): RMS and max of |e| per component over the records with
  t >= a_w (sum of e², count, running max), and the RMS of max_i |e_i| (sum of its
  square): the online forms of nh_mj.core.metric_set's error metrics;
- settling times to each threshold: the first record time after which max_i |e_i| stays
  below it (``settling_time``'s rule), NaN while it is not below (None in the results);
- peak |V| asked and applied, peak |I|;
- time clipped by the supply: the control intervals whose held (applied) voltage differs
  from the asked one, each counted over its whole interval (ZOH);
- the largest error of the pose the law saw against the truth (:meth:`update_seen`);
- electrical energy with the runner's rule: each applied voltage held over its interval
  times the trapezoid of the current, Σ_k (V_k · (I_k + I_{k+1}) / 2) (t_{k+1} − t_k).
  Same terms as ``electrical_energy``; the sum runs in time order where numpy's sums
  pairwise, so the two agree to rounding (≤ 1e-12 relative), not to the bit.

The state is a handful of float64 arrays per robot (:attr:`OnlineMetrics.nbytes`).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

import numpy as np

Rows = slice | np.ndarray

# the per-robot accumulators (last axis: the robot)
_ROW_FIELDS = ("records", "t_first", "t_last", "sum_e2", "sum_mag2", "count", "max_e",
               "settle", "peaks", "clipped_time", "energy", "prev_V", "prev_I",
               "prev_clipped", "seen_error")


class OnlineMetrics:
    """Accumulators of N robots, the robot on the last axis; ``update`` once per control
    step of a group of them, with the signals as rows: e (3, n), V and I (2, n)."""

    def __init__(self, n: int, windows: Sequence[float] = (0.0,),
                 thresholds: Sequence[float] = (1e-2, 1e-3)) -> None:
        self.n = n
        self.windows = tuple(sorted(float(a) for a in windows))  # ascending: active = prefix
        self.thresholds = tuple(float(x) for x in thresholds)
        self._thr = np.array(self.thresholds)[:, None]
        nw, nt = len(self.windows), len(self.thresholds)
        self.records = np.zeros(n, np.int64)
        self.t_first = np.full(n, np.nan)
        self.t_last = np.full(n, np.nan)
        self.sum_e2 = np.zeros((nw, 3, n))
        self.sum_mag2 = np.zeros((nw, n))  # Σ (max_i |e_i|)²
        self.count = np.zeros((nw, n), np.int64)
        self.max_e = np.zeros((nw, 3, n))
        self.settle = np.full((nt, n), np.nan)
        self.peaks = np.zeros((3, n))  # |V| asked, |V| applied, |I|
        self.clipped_time = np.zeros(n)
        self.energy = np.zeros(n)
        # the previous record, for the interval that ends at the next one
        self.prev_V = np.zeros((2, n))
        self.prev_I = np.zeros((2, n))
        self.prev_clipped = np.zeros(n, bool)
        self.seen_error = np.zeros(n)  # max_i |q̂_i − q_i| of the pose the law saw
        self._views: dict[tuple, dict[str, np.ndarray]] = {}

    @property
    def peak_V(self) -> np.ndarray:
        return self.peaks[0]

    @property
    def peak_V_applied(self) -> np.ndarray:
        return self.peaks[1]

    @property
    def peak_I(self) -> np.ndarray:
        return self.peaks[2]

    @property
    def nbytes(self) -> int:
        return sum(v.nbytes for k, v in vars(self).items()
                   if isinstance(v, np.ndarray) and k != "_thr")

    def update(self, rows: Rows, t: float, e: np.ndarray, V: np.ndarray,
               V_applied: np.ndarray, current: np.ndarray, t_prev: float | None
               ) -> np.ndarray:
        """Add the record at time t (s) of robots ``rows``: tracking errors e (3, n),
        voltages asked V and applied V_applied (2, n), currents (2, n). ``t_prev``: the
        time of their previous record (the interval that ends now), None for their first.
        Returns max_i |e_i| per robot.

        Slices update the accumulators in place; index arrays gather, update and scatter.
        """
        fancy = not isinstance(rows, slice)
        if fancy:
            views = {name: getattr(self, name)[..., rows] for name in _ROW_FIELDS}
        else:  # views into the accumulators, made once per slice
            key = (rows.start, rows.stop)
            views = self._views.get(key)
            if views is None:
                views = self._views[key] = {name: getattr(self, name)[..., rows]
                                            for name in _ROW_FIELDS}
        ae = np.abs(e)
        mag = ae.max(axis=0)
        active = bisect.bisect_right(self.windows, t)  # the windows with start <= t
        if active:
            views["sum_e2"][:active] += e * e
            views["sum_mag2"][:active] += mag * mag
            views["count"][:active] += 1
            np.maximum(views["max_e"][:active], ae, out=views["max_e"][:active])
        settle = views["settle"]
        # the first record below a threshold after one above it sets t; one above resets
        np.copyto(settle, t, where=np.isnan(settle))
        np.copyto(settle, np.nan, where=mag >= self._thr)
        n = mag.shape[0]
        absolute = np.empty((3, 2, n))
        np.abs(V, out=absolute[0])
        np.abs(V_applied, out=absolute[1])
        np.abs(current, out=absolute[2])
        np.maximum(views["peaks"], absolute.max(axis=1), out=views["peaks"])
        if t_prev is not None:
            # the interval [t_prev, t] just completed, held at the previous applied voltage
            dt = t - t_prev
            held = views["prev_V"] * 0.5 * (views["prev_I"] + current)
            views["energy"] += (held[0] + held[1]) * dt
            views["clipped_time"] += views["prev_clipped"] * dt
        else:
            views["t_first"][...] = t
        views["t_last"][...] = t
        views["records"] += 1
        views["prev_V"][...] = V_applied
        views["prev_I"][...] = current
        np.any(V_applied != V, axis=0, out=views["prev_clipped"])
        if fancy:
            for name, view in views.items():
                getattr(self, name)[..., rows] = view
        return mag

    def update_seen(self, rows: Rows, q_true: np.ndarray, q_seen: np.ndarray) -> None:
        """Add the error of the poses q_seen (3, n) the law of robots ``rows`` saw against
        the true ones (3, n) at this step (heading difference wrapped)."""
        d = np.abs(q_seen - q_true)
        d[2] = np.abs(d[2] - 2.0 * math.pi * np.round(d[2] / (2.0 * math.pi)))
        self.seen_error[rows] = np.maximum(self.seen_error[rows], d.max(axis=0))

    # ------------------------------------------------------------------ results

    def rms_e(self, i: int, w: int = 0) -> tuple[float, float, float]:
        c = int(self.count[w, i])
        if c == 0:
            return (math.nan,) * 3
        return tuple(float(x) for x in np.sqrt(self.sum_e2[w, :, i] / c))

    def rms_mag(self, i: int, w: int = 0) -> float:
        """RMS of max_i |e_i| over window w of robot (column) i; NaN if it is empty."""
        c = int(self.count[w, i])
        return math.sqrt(float(self.sum_mag2[w, i]) / c) if c else math.nan

    def max_abs_e(self, i: int, w: int = 0) -> tuple[float, float, float]:
        if self.count[w, i] == 0:
            return (math.nan,) * 3
        return tuple(float(x) for x in self.max_e[w, :, i])

    def settling(self, i: int, k: int) -> float | None:
        value = float(self.settle[k, i])
        return None if math.isnan(value) else value
