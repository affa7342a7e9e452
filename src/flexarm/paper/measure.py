"""Measures of an oscillating signal over a time window: local period, amplitude, offset.

Small functions with no physics, used by the paper reproduction (``flexarm reproduce``),
its report and the tests of the paper's qualitative claims.

Definitions (window t0 <= t <= t1):

* ``offset``    mid-level (max + min)/2 of the signal in the window [same unit as y];
* ``amplitude`` half the peak-to-peak range, (max - min)/2 (the peak envelope about the
  offset; a Coriolis or gravity offset is not counted as vibration);
* ``peak``      max |y| in the window;
* ``period``    twice the mean spacing of successive crossings (up and down) of the offset
  level [s], each crossing located by linear interpolation; NaN with fewer than two
  crossings. Using both directions gives a period from windows only ~1 period long.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WindowMeasure", "measure_window", "crossings", "local_periods"]


@dataclass(frozen=True)
class WindowMeasure:
    t0: float
    t1: float
    period: float
    amplitude: float
    peak: float
    offset: float
    n_cycles: int  # whole periods between the first and last crossing

    def as_dict(self):
        return dict(t0=self.t0, t1=self.t1, period=self.period, amplitude=self.amplitude, peak=self.peak,
                    offset=self.offset, n_cycles=self.n_cycles)


def crossings(t, y, level=0.0, direction=1):
    """Times where ``y`` crosses ``level`` upward (direction=1) or downward (-1), interpolated."""
    t = np.asarray(t, dtype=float)
    d = np.asarray(y, dtype=float) - level
    if direction > 0:
        idx = np.nonzero((d[:-1] < 0) & (d[1:] >= 0))[0]
    else:
        idx = np.nonzero((d[:-1] > 0) & (d[1:] <= 0))[0]
    frac = d[idx] / (d[idx] - d[idx + 1])
    return t[idx] + frac * (t[idx + 1] - t[idx])


def local_periods(t, y, level=0.0):
    """(mid-times, periods) between successive upward crossings of ``level`` [s]."""
    c = crossings(t, y, level, 1)
    return 0.5 * (c[1:] + c[:-1]), np.diff(c)


def measure_window(t, y, t0=None, t1=None) -> WindowMeasure:
    """Period, amplitude, peak and offset of ``y(t)`` over ``[t0, t1]`` (see module doc)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    t0 = t[0] if t0 is None else float(t0)
    t1 = t[-1] if t1 is None else float(t1)
    m = (t >= t0) & (t <= t1)
    if m.sum() < 3:
        raise ValueError(f"window [{t0}, {t1}] s holds fewer than 3 samples")
    tw, yw = t[m], y[m]
    hi, lo = float(yw.max()), float(yw.min())
    offset = 0.5 * (hi + lo)
    c = np.sort(np.concatenate([crossings(tw, yw, offset, 1), crossings(tw, yw, offset, -1)]))
    period = float(2.0 * np.mean(np.diff(c))) if c.size >= 2 else float("nan")
    return WindowMeasure(t0, t1, period, 0.5 * (hi - lo), float(np.max(np.abs(yw))), offset, max(c.size - 1, 0) // 2)
