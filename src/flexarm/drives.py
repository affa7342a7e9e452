"""Joint drives: prescribed motion profiles (kinematic driving) or applied loads (inertial).

Each joint (the prismatic joint, coordinate L [m], and the revolute joint, coordinate
theta [rad]) is driven by exactly one of

* a **prescribed** profile, an object with ``evaluate(t) -> (position, velocity,
  acceleration)``; the drive force F [N] or torque T [N m] that realizes it is an output;
* a **free** joint (:class:`Free`), whose applied load F or T is a constant or a function
  ``load(t)`` or ``load(t, s, sdot)`` (feedback on the state, layout of
  :mod:`flexarm.dynamics`); the motion is an output.

All profiles are immutable and validated at construction; times in s.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Callable

from .model import _check_real as _real

__all__ = [
    "Drive",
    "Prescribed",
    "Constant",
    "ConstantRate",
    "Smooth",
    "Sinusoid",
    "SpinUp",
    "UserProfile",
    "Free",
]


class Drive:
    """Base class of the two drive kinds."""

    prescribed: bool = False


class Prescribed(Drive):
    """Base class of prescribed (kinematic) profiles."""

    prescribed = True

    def evaluate(self, t: float) -> tuple[float, float, float]:  # pragma: no cover - abstract
        raise NotImplementedError

    def __call__(self, t):
        return self.evaluate(t)


@dataclass(frozen=True)
class Constant(Prescribed):
    """Joint locked at ``initial`` [m or rad]."""

    initial: float

    def __post_init__(self):
        object.__setattr__(self, "initial", _real("initial", self.initial))

    def evaluate(self, t):
        return self.initial, 0.0, 0.0


@dataclass(frozen=True)
class ConstantRate(Prescribed):
    """Uniform motion x = initial + rate t (the paper's L = L0 + v t, theta_dot = const)."""

    initial: float
    rate: float

    def __post_init__(self):
        object.__setattr__(self, "initial", _real("initial", self.initial))
        object.__setattr__(self, "rate", _real("rate", self.rate))

    def evaluate(self, t):
        return self.initial + self.rate * t, self.rate, 0.0


@dataclass(frozen=True)
class Smooth(Prescribed):
    """Cycloidal rest-to-rest move from ``initial`` to ``final`` over ``duration`` starting at
    ``start`` [s]: zero velocity and acceleration at both ends.

    x = x0 + dx (tau - sin(2 pi tau)/(2 pi)), tau = (t - start)/duration in [0, 1].
    """

    initial: float
    final: float
    duration: float
    start: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "initial", _real("initial", self.initial))
        object.__setattr__(self, "final", _real("final", self.final))
        object.__setattr__(self, "duration", _real("duration", self.duration, positive=True))
        object.__setattr__(self, "start", _real("start", self.start, nonnegative=True))

    def evaluate(self, t):
        dx = self.final - self.initial
        tau = (t - self.start) / self.duration
        if tau <= 0.0:
            return self.initial, 0.0, 0.0
        if tau >= 1.0:
            return self.final, 0.0, 0.0
        a = 2.0 * math.pi * tau
        pos = self.initial + dx * (tau - math.sin(a) / (2.0 * math.pi))
        vel = dx / self.duration * (1.0 - math.cos(a))
        acc = dx / self.duration**2 * 2.0 * math.pi * math.sin(a)
        return pos, vel, acc


@dataclass(frozen=True)
class Sinusoid(Prescribed):
    """x = initial + amplitude (sin(2 pi f t + phase) - sin(phase)); f = ``frequency`` [Hz]."""

    initial: float
    amplitude: float
    frequency: float
    phase: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "initial", _real("initial", self.initial))
        object.__setattr__(self, "amplitude", _real("amplitude", self.amplitude))
        object.__setattr__(self, "frequency", _real("frequency", self.frequency, positive=True))
        object.__setattr__(self, "phase", _real("phase", self.phase))

    def evaluate(self, t):
        w = 2.0 * math.pi * self.frequency
        a = w * t + self.phase
        A = self.amplitude
        return self.initial + A * (math.sin(a) - math.sin(self.phase)), A * w * math.cos(a), -A * w * w * math.sin(a)


@dataclass(frozen=True)
class SpinUp(Prescribed):
    """Kane, Ryan & Banerjee (J. Guidance 10(2), 1987) spin-up manoeuvre (validation-cases V4).

    theta = initial + (Ws/Ts)[t^2/2 + (Ts/2 pi)^2 (cos(2 pi t/Ts) - 1)] for t <= Ts, then
    theta_dot = Ws. ``final_rate`` = Ws [rad/s], ``duration`` = Ts [s].
    """

    final_rate: float
    duration: float
    initial: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "final_rate", _real("final_rate", self.final_rate))
        object.__setattr__(self, "duration", _real("duration", self.duration, positive=True))
        object.__setattr__(self, "initial", _real("initial", self.initial))

    def evaluate(self, t):
        Ws, Ts = self.final_rate, self.duration
        c = Ts / (2.0 * math.pi)
        if t <= Ts:
            a = t / c
            pos = self.initial + Ws / Ts * (0.5 * t * t + c * c * (math.cos(a) - 1.0))
            vel = Ws / Ts * (t - c * math.sin(a))
            acc = Ws / Ts * (1.0 - math.cos(a))
            return pos, vel, acc
        pos_T = self.initial + Ws / Ts * 0.5 * Ts * Ts
        return pos_T + Ws * (t - Ts), Ws, 0.0


class UserProfile(Prescribed):
    """Any callable ``f(t) -> (position, velocity, acceleration)`` as a prescribed profile."""

    def __init__(self, function: Callable[[float], tuple[float, float, float]]):
        if not callable(function):
            raise ValueError(f"profile function must be callable, got {function!r}")
        self.function = function

    def evaluate(self, t):
        out = self.function(t)
        try:
            pos, vel, acc = (float(v) for v in out)
        except (TypeError, ValueError) as exc:
            raise ValueError("a user profile must return (position, velocity, acceleration)") from exc
        return pos, vel, acc

    def __repr__(self):
        return f"UserProfile({self.function!r})"


class Free(Drive):
    """Force-driven (inertially driven) joint.

    Parameters
    ----------
    initial : float
        Initial position [m or rad].
    rate : float, default 0
        Initial rate [m/s or rad/s].
    load : float or callable, default 0
        Applied force F [N] (prismatic) or torque T [N m] (revolute): a constant, ``load(t)``
        or ``load(t, s, sdot)``.
    """

    prescribed = False

    def __init__(self, initial: float, rate: float = 0.0, load: float | Callable = 0.0):
        self.initial = _real("initial", initial)
        self.rate = _real("rate", rate)
        if callable(load):
            try:
                n = len(inspect.signature(load).parameters)
            except (TypeError, ValueError):
                n = 1
            self._arity = 3 if n >= 3 else 1
            self.load = load
        else:
            self.load = _real("load", load)
            self._arity = 0

    def value(self, t, s, sdot) -> float:
        """The applied load at time t [N or N m]."""
        if self._arity == 0:
            return self.load
        if self._arity == 1:
            return float(self.load(t))
        return float(self.load(t, s, sdot))

    def __repr__(self):
        return f"Free(initial={self.initial!r}, rate={self.rate!r}, load={self.load!r})"
