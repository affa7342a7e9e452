"""Input shapers: ZV, ZVD, ZVDD and EI impulse sequences, and shaped rest-to-rest commands.

A shaper is a sequence of impulses (amplitudes A_i >= 0 summing to 1 at times t_i >= 0, t_0 = 0).
Convolving a command x(t) with it gives the shaped command

    x_s(t) = sum_i A_i x(t - t_i),

which moves a lightly damped mode of natural frequency omega [rad/s] and damping ratio zeta with
(nearly) no vibration left once the command has stopped. Closed forms:

* ZV and ZVD (and ZVDD): Singer & Seering, "Preshaping command inputs to reduce system
  vibration", J. Dyn. Sys. Meas. Control 112, 76-82 (1990): with K = exp(-zeta pi/sqrt(1-zeta^2))
  and the damped period Td = 2 pi/(omega sqrt(1-zeta^2)), ZV: A = [1, K]/(1+K) at [0, Td/2];
  ZVD: A = [1, 2K, K^2]/(1+K)^2 at [0, Td/2, Td]; ZVDD: the binomial [1, 3K, 3K^2, K^3]/(1+K)^3.
* EI (extra-insensitive): Singhose, Seering & Singer, "Residual vibration reduction using vector
  diagrams to generate shaped inputs", J. Mech. Design 116, 654-659 (1994): undamped,
  A = [(1+V)/4, (1-V)/2, (1+V)/4] at [0, T/2, T] (T = 2 pi/omega) with the tolerated residual
  V = ``vtol``; the design conditions are V(omega) = vtol, dV/domega(omega) = 0 and two exact
  zeros of V at frequencies either side of omega. With damping the same conditions are solved
  numerically (:func:`ei`), starting from the undamped closed form.

The residual vibration ratio of a shaper (residual of the shaped step over that of the unshaped
step, Singer & Seering eq. 3) is :func:`residual_ratio`.

Frequencies are in rad/s throughout (``omega``), times in s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..model.checks import check_real

__all__ = ["Shaper", "zv", "zvd", "zvdd", "ei", "shaper", "SHAPERS", "residual_ratio"]


@dataclass(frozen=True)
class Shaper:
    """An impulse sequence: ``amplitudes`` [-] (sum 1) at ``times`` [s] (ascending, first 0),
    designed for ``omega`` [rad/s] and ``zeta`` [-]; ``name`` e.g. "ZV"."""

    name: str
    amplitudes: tuple
    times: tuple
    omega: float
    zeta: float

    @property
    def duration(self) -> float:
        """The time of the last impulse [s]: how much longer the shaped command takes."""
        return float(self.times[-1])

    def residual_ratio(self, omega, zeta=None):
        """The residual vibration ratio of this shaper on a mode (omega [rad/s], zeta [-]):
        :func:`residual_ratio`."""
        return residual_ratio(self.amplitudes, self.times, omega, self.zeta if zeta is None else zeta)

    def __call__(self, x, t):
        """sum_i A_i x(t - t_i) of a function x(t) -> array of (pos, vel, acc) (vectorised in t)."""
        return sum(a * np.asarray(x(t - ti)) for a, ti in zip(self.amplitudes, self.times))


def _check(omega, zeta):
    omega = check_real("omega", omega, positive=True)
    zeta = check_real("zeta", zeta, nonnegative=True)
    if zeta >= 1.0:
        raise ValueError(f"zeta must be < 1 (an underdamped mode) for a shaper, got {zeta!r}")
    return omega, zeta


def _k_td(omega, zeta):
    s = math.sqrt(1.0 - zeta * zeta)
    return math.exp(-zeta * math.pi / s), 2.0 * math.pi / (omega * s)


def _binomial(n, omega, zeta, name):
    omega, zeta = _check(omega, zeta)
    K, Td = _k_td(omega, zeta)
    c = np.array([math.comb(n, i) * K ** i for i in range(n + 1)])
    return Shaper(name, tuple(c / c.sum()), tuple(0.5 * Td * np.arange(n + 1)), omega, zeta)


def zv(omega, zeta=0.0) -> Shaper:
    """Zero-vibration shaper (2 impulses, Singer & Seering 1990) for a mode of natural frequency
    ``omega`` [rad/s] and damping ratio ``zeta``."""
    return _binomial(1, omega, zeta, "ZV")


def zvd(omega, zeta=0.0) -> Shaper:
    """Zero-vibration-and-derivative shaper (3 impulses, Singer & Seering 1990): also
    dV/domega = 0 at the design frequency, so robust to a frequency error."""
    return _binomial(2, omega, zeta, "ZVD")


def zvdd(omega, zeta=0.0) -> Shaper:
    """ZVDD shaper (4 impulses): zero residual and zero first and second derivative in omega."""
    return _binomial(3, omega, zeta, "ZVDD")


def residual_ratio(amplitudes, times, omega, zeta=0.0):
    """Residual vibration of a shaped step over the unshaped step's for a mode ``omega``
    [rad/s] (scalar or array), ``zeta`` [-] (Singer & Seering 1990, eq. 3):

    V = exp(-zeta omega t_N) sqrt(C^2 + S^2), C, S = sum_i A_i exp(zeta omega t_i) (cos, sin)(omega_d t_i):

    the shaped command's residual amplitude over the unshaped command's t_N earlier (when each
    command has just ended); at the same time the ratio is V exp(zeta omega t_N).
    """
    A = np.asarray(amplitudes, dtype=float)
    t = np.asarray(times, dtype=float)
    w = np.asarray(omega, dtype=float)[..., None]
    wd = w * math.sqrt(1.0 - zeta * zeta)
    e = np.exp(zeta * w * (t - t[-1]))
    C = np.sum(A * e * np.cos(wd * t), axis=-1)
    S = np.sum(A * e * np.sin(wd * t), axis=-1)
    return np.hypot(C, S)


def ei(omega, zeta=0.0, vtol=0.05) -> Shaper:
    """Extra-insensitive shaper (3 impulses, Singhose, Seering & Singer 1994) for a mode
    ``omega`` [rad/s], ``zeta`` [-], tolerated residual ratio ``vtol`` (default 5 %).

    Undamped: the closed form A = [(1+V)/4, (1-V)/2, (1+V)/4] at [0, T/2, T]. Damped: the
    amplitudes A1, A2 (A3 = 1 - A1 - A2), times t2, t3 and the two zero frequencies w_lo, w_hi
    solve V(omega) = vtol, dV/domega(omega) = 0, and C = S = 0 at w_lo and at w_hi (the same
    conditions that give the closed form at zeta = 0), by Newton from the undamped solution.
    """
    omega, zeta = _check(omega, zeta)
    vtol = check_real("vtol", vtol, positive=True, upper=0.5)
    T = 2.0 * math.pi / omega
    A1 = (1.0 + vtol) / 4.0
    if zeta == 0.0:
        return Shaper("EI", (A1, (1.0 - vtol) / 2.0, A1), (0.0, T / 2.0, T), omega, 0.0)
    c = -(1.0 - vtol) / (1.0 + vtol)  # cos(w T/2) at the zeros of the undamped shaper
    wz = 2.0 * math.acos(c) / T
    x0 = np.array([A1, (1.0 - vtol) / 2.0, 0.5, 1.0, wz / omega, (4.0 * math.pi - 2.0 * math.acos(c)) / T / omega])
    sd = math.sqrt(1.0 - zeta * zeta)

    def cs(x, w):
        a1, a2, t2, t3 = x[0], x[1], x[2] * T, x[3] * T
        A = np.array([a1, a2, 1.0 - a1 - a2])
        t = np.array([0.0, t2, t3])
        e = np.exp(zeta * w * (t - t3))
        return np.sum(A * e * np.cos(w * sd * t)), np.sum(A * e * np.sin(w * sd * t))

    def eqs(x):
        h = 1e-6 * omega
        V = lambda w: math.hypot(*cs(x, w))  # noqa: E731
        dV = (V(omega + h) - V(omega - h)) / (2.0 * h) * omega
        Cl, Sl = cs(x, x[4] * omega)
        Ch, Sh = cs(x, x[5] * omega)
        return [V(omega) - vtol, dV, Cl, Sl, Ch, Sh]

    from scipy.optimize import least_squares

    sol = least_squares(eqs, x0, xtol=1e-14, ftol=1e-14, gtol=1e-14)
    if not sol.success or np.max(np.abs(sol.fun)) > 1e-9:
        raise ValueError(f"no EI shaper found for zeta = {zeta!r}, vtol = {vtol!r}")
    x = sol.x
    return Shaper("EI", (x[0], x[1], 1.0 - x[0] - x[1]), (0.0, x[2] * T, x[3] * T), omega, zeta)


SHAPERS = {"zv": zv, "zvd": zvd, "zvdd": zvdd, "ei": ei}


def shaper(name: str, omega, zeta=0.0, **kw) -> Shaper:
    """The shaper called ``name`` (one of :data:`SHAPERS`, case-insensitive)."""
    key = str(name).lower()
    if key not in SHAPERS:
        raise ValueError(f"shaper must be one of {sorted(SHAPERS)}, got {name!r}")
    return SHAPERS[key](omega, zeta, **kw)
