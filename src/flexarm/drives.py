"""Joint drives: prescribed motion profiles (kinematic driving) or applied loads (inertial).

Each joint (the prismatic joint, coordinate L [m], and the revolute joint, coordinate
theta [rad]) is driven by exactly one of

* a **prescribed** profile, an object with ``evaluate(t) -> (position, velocity,
  acceleration)``; the drive force F [N] or torque T [N m] that realizes it is an output;
* a **free** joint (:class:`Free`), whose applied load F or T is a constant or a function
  ``load(t)`` or ``load(t, s, sdot)`` (feedback on the state, layout of
  :mod:`flexarm.physics.state`); the motion is an output.

All profiles are immutable and validated at construction; times in s.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Callable

from .model.checks import LIMITS as _LIMITS
from .model.checks import check_real as _real

__all__ = [
    "profile",
    "KINDS",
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

#: drive kinds of the compiled path (the ``kind`` argument of :func:`profile`)
CONSTANT, CONSTANT_RATE, SMOOTH, SINUSOID, SPIN_UP, FREE = range(6)
KINDS = {"constant": CONSTANT, "constant_rate": CONSTANT_RATE, "smooth": SMOOTH, "sinusoid": SINUSOID,
         "spin_up": SPIN_UP, "free": FREE}
#: parameters per drive in the packed form (:meth:`Drive.code`)
N_PARAMS = 5


def profile(kind, p, o, t):
    """(position, velocity, acceleration) of a built-in prescribed profile at time t [s].

    The one evaluation of every built-in profile: the classes below call it as plain Python,
    and the compiled path (:mod:`flexarm.physics.solve`) compiles this same function with
    numba. ``p[o:o+5]`` holds the drive's parameters in the order of :meth:`Drive.code`
    (a tuple or an array). Units: m, m/s, m/s^2 for the prismatic joint; rad, rad/s, rad/s^2
    for the revolute joint. A free joint (kind FREE) has no profile: (0, 0, 0).
    """
    p0 = p[o]
    p1 = p[o + 1]
    p2 = p[o + 2]
    p3 = p[o + 3]
    if kind == 0:  # CONSTANT: x = x0
        return p0, 0.0, 0.0
    if kind == 1:  # CONSTANT_RATE: x = x0 + v t
        return p0 + p1 * t, p1, 0.0
    if kind == 2:  # SMOOTH: cycloidal rest-to-rest, x0 -> x1 over [start, start + duration]
        x0, x1, dur, st = p0, p1, p2, p3
        tau = (t - st) / dur
        if tau <= 0.0:
            return x0, 0.0, 0.0
        if tau >= 1.0:
            return x1, 0.0, 0.0
        a = 2.0 * math.pi * tau
        dx = x1 - x0
        return (x0 + dx * (tau - math.sin(a) / (2.0 * math.pi)), dx / dur * (1.0 - math.cos(a)),
                dx / (dur * dur) * 2.0 * math.pi * math.sin(a))
    if kind == 3:  # SINUSOID: x = x0 + A (sin(w t + phase) - sin(phase))
        w = 2.0 * math.pi * p2
        a = w * t + p3
        A = p1
        return p0 + A * (math.sin(a) - math.sin(p3)), A * w * math.cos(a), -A * w * w * math.sin(a)
    if kind == 4:  # SPIN_UP (Kane, Ryan & Banerjee 1987)
        Ws, Ts, x0 = p0, p1, p2
        c = Ts / (2.0 * math.pi)
        if t <= Ts:
            a = t / c
            return (x0 + Ws / Ts * (0.5 * t * t + c * c * (math.cos(a) - 1.0)), Ws / Ts * (t - c * math.sin(a)),
                    Ws / Ts * (1.0 - math.cos(a)))
        return x0 + Ws / Ts * 0.5 * Ts * Ts + Ws * (t - Ts), Ws, 0.0
    return 0.0, 0.0, 0.0


class Drive:
    """Base class of the two drive kinds."""

    prescribed: bool = False

    def code(self):
        """(kind, params) of a drive the compiled path evaluates itself (:func:`profile`,
        5 parameters), or None when the drive needs Python (a user profile, a load callable)."""
        return None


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

    def code(self):
        return CONSTANT, (self.initial, 0.0, 0.0, 0.0, 0.0)

    def evaluate(self, t):
        return profile(CONSTANT, self.code()[1], 0, t)


@dataclass(frozen=True)
class ConstantRate(Prescribed):
    """Uniform motion x = initial + rate t (the paper's L = L0 + v t, theta_dot = const)."""

    initial: float
    rate: float

    def __post_init__(self):
        object.__setattr__(self, "initial", _real("initial", self.initial))
        object.__setattr__(self, "rate", _real("rate", self.rate))

    def code(self):
        return CONSTANT_RATE, (self.initial, self.rate, 0.0, 0.0, 0.0)

    def evaluate(self, t):
        return profile(CONSTANT_RATE, self.code()[1], 0, t)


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
        object.__setattr__(self, "duration", _real("duration", self.duration, lower=_LIMITS["min_duration"],
                                                  upper=_LIMITS["max_t_end"]))
        object.__setattr__(self, "start", _real("start", self.start, nonnegative=True))

    def code(self):
        return SMOOTH, (self.initial, self.final, self.duration, self.start, 0.0)

    def evaluate(self, t):
        return profile(SMOOTH, self.code()[1], 0, t)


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
        object.__setattr__(self, "frequency", _real("frequency", self.frequency, positive=True,
                                                   upper=_LIMITS["max_frequency"]))
        object.__setattr__(self, "phase", _real("phase", self.phase))

    def code(self):
        return SINUSOID, (self.initial, self.amplitude, self.frequency, self.phase, 0.0)

    def evaluate(self, t):
        return profile(SINUSOID, self.code()[1], 0, t)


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
        object.__setattr__(self, "duration", _real("duration", self.duration, lower=_LIMITS["min_duration"],
                                                  upper=_LIMITS["max_t_end"]))
        object.__setattr__(self, "initial", _real("initial", self.initial))

    def code(self):
        return SPIN_UP, (self.final_rate, self.duration, self.initial, 0.0, 0.0)

    def evaluate(self, t):
        return profile(SPIN_UP, self.code()[1], 0, t)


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
        Applied force F [N] (prismatic) or torque T [N m] (revolute): a constant, a built-in
        profile (its position value is the load: ``Free(0.0, load=Sinusoid(0.0, 2.0, 1.5))`` is
        T = 2 sin(3 pi t) N m; ``Smooth`` a smooth step, ``ConstantRate`` a ramp), which keeps the
        run on the compiled path, or a callable ``load(t)`` or ``load(t, s, sdot)`` (plain path).

    Attributes
    ----------
    load_kind : {"constant", "profile", "time", "state"}
        Which form ``load`` has (a constant or a profile load runs on the compiled path).
    """

    prescribed = False

    def __init__(self, initial: float, rate: float = 0.0, load: float | Callable = 0.0):
        self.initial = _real("initial", initial)
        self.rate = _real("rate", rate)
        if isinstance(load, Prescribed) and load.code() is not None:
            self.load_kind = "profile"  # a built-in profile's position: compiled like the profile
            self.load = load
        elif callable(load):
            try:
                n = len(inspect.signature(load).parameters)
            except (TypeError, ValueError):
                n = 1
            self.load_kind = "state" if n >= 3 else "time"
            self.load = load
        else:
            self.load = _real("load", load)
            self.load_kind = "constant"

    def code(self):
        """(FREE, (initial, rate, load, 0, 0)) for a constant load (load 0 with a load profile,
        :meth:`load_code`); None for a load callable."""
        if self.load_kind == "profile":
            return FREE, (self.initial, self.rate, 0.0, 0.0, 0.0)
        if self.load_kind != "constant":
            return None
        return FREE, (self.initial, self.rate, self.load, 0.0, 0.0)

    def load_code(self):
        """(kind, params) of a built-in load profile (:func:`profile`), or None."""
        return self.load.code() if self.load_kind == "profile" else None

    def value(self, t, s, sdot) -> float:
        """The applied load at time t [N or N m]."""
        if self.load_kind == "constant":
            return self.load
        if self.load_kind == "profile":
            return self.load.evaluate(t)[0]
        if self.load_kind == "time":
            return float(self.load(t))
        return float(self.load(t, s, sdot))

    def __repr__(self):
        return f"Free(initial={self.initial!r}, rate={self.rate!r}, load={self.load!r})"
