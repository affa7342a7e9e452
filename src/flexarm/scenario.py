"""Scenario files: one simulation of the sliding, rotating beam described in TOML (SI units).

A scenario names the beam, the hub, the tip mass, gravity, the discretization, the motion
(or load) of both joints, the initial deflection and the integrator settings; nothing in it
is ever evaluated as code. Load it with :func:`load_scenario` (a path or an already-parsed
dict) and run it with :func:`run_scenario` or :meth:`Scenario.run`::

    >>> import flexarm
    >>> sc = flexarm.load_scenario("deploy.toml")                  # doctest: +SKIP
    >>> res = sc.run(t_end=1.0)                                    # doctest: +SKIP
    >>> fast = sc.replace(**{"motion.length.rate": 1.0})           # doctest: +SKIP

File format (every key in SI units; "Al-Bedoor & Khulief 1996" equation numbers)::

    title = "optional free text"
    description = "optional free text"

    [beam]                       # required
    total_length = 3.657         # Lt [m], > 0: free part L plus the part behind the hub
    mass_per_length = 4.015      # rho [kg/m], > 0
    flexural_rigidity = 756.65   # EI [N m^2], > 0 (strain energy, eq 22)

    [hub]                        # optional
    inertia = 0.0                # Jh [kg m^2], >= 0, default 0 (kinetic energy, eqs 13-21)

    [tip]                        # optional
    mass = 0.0                   # m_e [kg], >= 0, default 0 (point mass at x = L)

    [environment]                # optional
    gravity = 0.0                # g [m/s^2], default 0 = horizontal plane (eqs 23-24)

    [model]                      # optional
    n_modes = 3                  # k [-], integer 1..60, default 3 (assumed modes, eq 3)
    tip_stiffening = "paper"     # "paper" (eqs 28, 41) or "consistent", default "paper"

    [motion.length]              # required: the prismatic joint, coordinate L [m]
    profile = "constant_rate"
    initial = 1.8                # [m], must lie in (0, total_length)
    rate = 0.5                   # [m/s]

    [motion.angle]               # required: the revolute joint, coordinate theta [rad]
    profile = "constant"
    initial = 0.0                # [rad]

    [initial]                    # optional; default: undeflected beam at rest (q = 0)
    tip_deflection = -0.005      # D [m]: static tip-load shape of eq 47, projected by eq 48
    # q = [...]                  # or modal coordinates q_i [m kg^1/2] (n_modes entries)
    # q_rate = [...]             # modal rates [m kg^1/2 / s] (with either of the above)

    [simulation]                 # required
    t_end = 3.6                  # [s], > 0
    output_step = 0.005          # [s], > 0         (default: flexarm.simulate's)
    rtol = 1e-9                  # [-], > 0          (default: flexarm.simulate's)
    atol = 1e-12                 # [-], > 0          (default: flexarm.simulate's)
    method = "DOP853"            # one of flexarm.simulate.METHODS
    min_length = 0.2             # [m], in (0, total_length) (default 0.05 total_length)
    max_deflection_ratio = 0.25  # [-], > 0          (default 0.25)
    dynamic_modes = "auto"       # "auto", "all" or 1..n_modes: the higher modes are quasi-static

    [sweep]                      # optional: a list of cases (a parameter sweep), see below
    mode = "grid"                # "grid" (every combination, default) or "zip" (element-wise)
    "motion.length.rate" = [0.05, 0.1, 0.2]   # [m/s] any dotted key that Scenario.replace takes
    "tip.mass" = [0.0, 1.0, 3.0]              # [kg]

Profiles of ``[motion.length]`` / ``[motion.angle]`` (positions in m or rad, rates in m/s
or rad/s; see :mod:`flexarm.drives`):

=================  ==========================================  ==========================
profile            keys (optional ones with their default)      drive
=================  ==========================================  ==========================
``constant``       initial                                      :class:`~flexarm.drives.Constant`
``constant_rate``  initial, rate                                :class:`~flexarm.drives.ConstantRate`
``smooth``         initial, final, duration [s], start [s] = 0  :class:`~flexarm.drives.Smooth`
``sinusoid``       initial, amplitude, frequency [Hz], phase    :class:`~flexarm.drives.Sinusoid`
                   [rad] = 0
``spin_up``        final_rate, duration [s], initial = 0        :class:`~flexarm.drives.SpinUp`
``free``           initial, rate = 0, and ``force`` [N] on      :class:`~flexarm.drives.Free`
                   motion.length or ``torque`` [N m] on         (constant applied load)
                   motion.angle, = 0
=================  ==========================================  ==========================

Sweeps. The optional ``[sweep]`` table turns the file into a list of cases: every other key in
it is a dotted scenario key (quoted, ``"tip.mass"``; an unquoted ``tip.mass`` works as well,
TOML reads it as a nested table) with a non-empty array of values, each value as it would be
written at that key (numbers, strings, arrays, inline tables for a whole table such as
``"motion.angle" = [{profile = "constant", initial = 0.0}, ...]``). ``mode = "grid"`` (default)
runs the Cartesian product, in the order of :func:`itertools.product` over the keys as written
(the last key varies fastest); ``mode = "zip"`` takes the i-th value of every key (the arrays
must have equal lengths). Each case is ``base.replace(**{key: value, ...})`` with the rules of
:meth:`Scenario.replace` (a profile change drops the keys the new profile does not take, ...).
Every case is validated when the file is loaded (at most ``MAX_SWEEP_CASES`` cases); a bad
value is reported as ``sweep.tip.mass[2]: must be >= 0, got -1.0`` (plus the case when several
keys are swept), a bad combination as ``sweep: case 7 (...): <key>: <reason>``. The rest of
the file, without ``[sweep]``, is the *base case*: :meth:`Scenario.run`, :meth:`Scenario.model`,
``flexarm run`` and the other single-run commands use it; :meth:`Scenario.cases` lists the
cases and :func:`run_sweep` (``flexarm sweep``) runs them all, in one parallel compiled batch
(:func:`flexarm.simulate_batch`) when they allow it.

Every problem raises :class:`ScenarioError` (a ``ValueError``) whose message starts with the
full dotted key (``beam.flexural_rigidity: must be > 0, got -1.0``) and names the file when
the scenario was read from one.
"""

from __future__ import annotations

import copy
import csv
import difflib
import itertools
import math
import os
import re
import time
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from . import drives as _drives
from .model import EFFECTS, TIP_STIFFENING_OPTIONS, VARIANTS, Model
from .results import SimulationResult
from .integrate.problem import DEFAULTS as _DEFAULTS
from .integrate.problem import METHODS
from .integrate.simulate import simulate

__all__ = [
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "run_scenario",
    "default_scenario",
    "run_sweep",
    "SweepResult",
    "PROFILES",
    "SWEEP_MODES",
    "MAX_SWEEP_CASES",
]


class ScenarioError(ValueError):
    """An invalid scenario. ``key`` is the dotted key at fault (None for a file that is not
    valid TOML), ``reason`` the explanation and ``source`` the file name (or None)."""

    def __init__(self, key, reason=None, source=None):
        self.key, self.reason, self.source = key, reason, source
        if reason is None:  # plain message
            msg = str(key)
        elif key is None:
            msg = f"{source}: {reason}" if source else reason
        else:
            msg = f"{key}: {reason}" + (f" (in {source})" if source else "")
        super().__init__(msg)

    def __reduce__(self):
        return (type(self), (self.key, self.reason, self.source))


# ----------------------------------------------------------------------------- schema
@dataclass(frozen=True)
class _Field:
    kind: str                 # "number" | "integer" | "string" | "choice" | "vector"
    unit: str = ""
    doc: str = ""
    required: bool = False
    default: object = None    # None: no default, the key stays absent
    check: str = ""           # "" | "positive" | "nonnegative"
    choices: tuple = ()


_F = _Field

# Top-level tables; the order here is the order of Scenario.data and of to_toml().
_TABLES: dict[str, dict[str, _Field]] = {
    "beam": {
        "total_length": _F("number", "m", "total beam length Lt", required=True, check="positive"),
        "mass_per_length": _F("number", "kg/m", "mass per unit length rho", required=True, check="positive"),
        "flexural_rigidity": _F("number", "N m^2", "flexural rigidity EI (eq 22)", required=True,
                                check="positive"),
    },
    "hub": {
        "inertia": _F("number", "kg m^2", "hub moment of inertia Jh", default=0.0, check="nonnegative"),
    },
    "tip": {
        "mass": _F("number", "kg", "tip point mass m_e", default=0.0, check="nonnegative"),
    },
    "environment": {
        "gravity": _F("number", "m/s^2", "gravitational acceleration g (eqs 23-24)", default=0.0),
    },
    "model": {
        "n_modes": _F("integer", "-", "number of assumed modes k (eq 3)", default=3),
        "variant": _F("choice", "", "model variant: the paper's equations or the consistent second-order "
                                    "model", default="consistent", choices=tuple(VARIANTS)),
        "tip_stiffening": _F("choice", "", "tip-mass centrifugal stiffening (eqs 28, 41); default: the "
                                           "variant's own", choices=tuple(TIP_STIFFENING_OPTIONS)),
        "centrifugal_stiffening": _F("boolean", "", "centrifugal stiffening of beam and tip mass"),
        "centripetal_softening": _F("boolean", "", "in-plane centripetal softening"),
        "axial_inertia": _F("boolean", "", "stiffening/softening by the axial acceleration (consistent)"),
        "gravity_axial": _F("boolean", "", "gravity's axial load along the beam (consistent)"),
        "gravity_transverse": _F("boolean", "", "gravity's transverse load on the deflection (consistent)"),
        "modal_damping": _F("number_or_vector", "-", "modal damping ratio(s) zeta_i"),
        "stiffness_damping": _F("number", "s", "stiffness-proportional damping beta_K", check="nonnegative"),
    },
    "motion": {},  # the two joint tables, handled by _Validator._joint
    "initial": {
        "tip_deflection": _F("number", "m", "static tip deflection D of eq 47 (projected by eq 48)"),
        "q": _F("vector", "m kg^1/2", "initial modal coordinates q_i"),
        "q_rate": _F("vector", "m kg^1/2 / s", "initial modal rates"),
    },
    "simulation": {
        "t_end": _F("number", "s", "final time", required=True, check="positive"),
        "output_step": _F("number", "s", "spacing of the output grid", check="positive"),
        "rtol": _F("number", "-", "relative tolerance", check="positive"),
        "atol": _F("number", "-", "absolute tolerance", check="positive"),
        "method": _F("choice", "", "integration method", choices=tuple(sorted(METHODS))),
        "min_length": _F("number", "m", "smallest admissible free length", check="positive"),
        "max_deflection_ratio": _F("number", "-", "largest |u(L)|/L (small-deflection limit)",
                                   check="positive"),
        "dynamic_modes": _F("modes", "", "modes integrated dynamically: \"auto\", \"all\" or an integer "
                                         "(the others are quasi-static)"),
    },
}
_TOP_SCALARS = {
    "title": _F("string", "", "free text"),
    "description": _F("string", "", "free text"),
}
_REQUIRED_TABLES = ("beam", "motion", "simulation")
_JOINTS = ("length", "angle")

# Units of the profile keys: "pos" and "rate" stand for m, m/s (length) or rad, rad/s (angle).
PROFILES: dict[str, dict[str, _Field]] = {
    "constant": {
        "initial": _F("number", "pos", "locked position", required=True),
    },
    "constant_rate": {
        "initial": _F("number", "pos", "position at t = 0", required=True),
        "rate": _F("number", "rate", "constant rate", required=True),
    },
    "smooth": {
        "initial": _F("number", "pos", "start position", required=True),
        "final": _F("number", "pos", "end position", required=True),
        "duration": _F("number", "s", "duration of the move", required=True, check="positive"),
        "start": _F("number", "s", "start time of the move", default=0.0, check="nonnegative"),
    },
    "sinusoid": {
        "initial": _F("number", "pos", "position at t = 0", required=True),
        "amplitude": _F("number", "pos", "amplitude", required=True),
        "frequency": _F("number", "Hz", "frequency", required=True, check="positive"),
        "phase": _F("number", "rad", "phase", default=0.0),
    },
    "spin_up": {
        "final_rate": _F("number", "rate", "final rate Ws", required=True),
        "duration": _F("number", "s", "spin-up time Ts", required=True, check="positive"),
        "initial": _F("number", "pos", "position at t = 0", default=0.0),
    },
    "free": {
        "initial": _F("number", "pos", "initial position", required=True),
        "rate": _F("number", "rate", "initial rate", default=0.0),
    },
}
_JOINT_INFO = {
    # joint: (description, position unit, rate unit, load key, load unit, load doc)
    "length": ("prismatic joint, coordinate L", "m", "m/s", "force", "N", "applied force F"),
    "angle": ("revolute joint, coordinate theta", "rad", "rad/s", "torque", "N m", "applied torque T"),
}
_DRIVE_CLASSES = {
    "constant": _drives.Constant,
    "constant_rate": _drives.ConstantRate,
    "smooth": _drives.Smooth,
    "sinusoid": _drives.Sinusoid,
    "spin_up": _drives.SpinUp,
}
_MODEL_KEYS = {
    "total_length": "beam.total_length",
    "mass_per_length": "beam.mass_per_length",
    "flexural_rigidity": "beam.flexural_rigidity",
    "hub_inertia": "hub.inertia",
    "tip_mass": "tip.mass",
    "gravity": "environment.gravity",
    "n_modes": "model.n_modes",
    "tip_stiffening": "model.tip_stiffening",
    "variant": "model.variant",
    "modal_damping": "model.modal_damping",
    "stiffness_damping": "model.stiffness_damping",
    **{name: f"model.{name}" for name in EFFECTS},
}
# flexarm.simulate's defaults that the validation of the initial state needs. min_length
# defaults to None in simulate's signature and means 0.05 total_length there.
_DEFAULT_MAX_DEFLECTION_RATIO = _DEFAULTS["max_deflection_ratio"]
_DEFAULT_MIN_LENGTH_RATIO = _DEFAULTS["min_length_ratio"]

# run(**overrides): plain keywords that are scenario keys
_RUN_ALIASES = {name: f"simulation.{name}" for name in _TABLES["simulation"]}
_RUN_ALIASES.update({"tip_deflection": "initial.tip_deflection", "q0": "initial.q", "q_rate0": "initial.q_rate"})


def _unit(field: _Field, joint: str | None) -> str:
    if joint is None:
        return field.unit
    _, pos, rate, *_ = _JOINT_INFO[joint]
    return {"pos": pos, "rate": rate}.get(field.unit, field.unit)


def _is_real(value) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _describe(value) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(value).__name__})"


# ----------------------------------------------------------------------------- validation
class _Validator:
    """Checks one raw scenario dict and builds the normalized dict, the Model and the drives."""

    def __init__(self, context: str | None):
        self.context = context

    def error(self, key, reason) -> ScenarioError:
        return ScenarioError(key, reason, self.context)

    # ---- generic checks
    def table(self, key, value) -> Mapping:
        if not isinstance(value, Mapping):
            raise self.error(key, f"expected a table, got {_describe(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.error(key, f"keys must be strings, got {k!r}")
        return value

    def unknown(self, prefix, table: Mapping, allowed) -> None:
        allowed = list(allowed)
        for k in table:
            if k in allowed:
                continue
            kind = "table" if isinstance(table[k], Mapping) else "key"
            close = difflib.get_close_matches(k, allowed, n=1)
            hint = f"did you mean {close[0]!r}?" if close else f"expected one of: {', '.join(allowed)}"
            raise self.error(_join(prefix, k), f"unknown {kind} ({hint})")

    def value(self, key, field: _Field, value, unit=None):
        unit = field.unit if unit is None else unit
        kind = field.kind
        if kind == "number":
            return self.number(key, value, field.check, unit)
        if kind == "integer":
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise self.error(key, f"expected an integer, got {_describe(value)}")
            value = int(value)
            if key == "model.n_modes" and value < 1:
                raise self.error(key, f"must be >= 1, got {value!r}")
            return value
        if kind == "string":
            if not isinstance(value, str):
                raise self.error(key, f"expected a string, got {_describe(value)}")
            return value
        if kind == "choice":
            if not isinstance(value, str):
                raise self.error(key, f"expected a string (one of {', '.join(map(repr, field.choices))}), "
                                      f"got {_describe(value)}")
            if value not in field.choices:
                close = difflib.get_close_matches(value, field.choices, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                what = key.rsplit(".", 1)[-1]
                raise self.error(key, f"unknown {what} {value!r} (expected one of "
                                      f"{', '.join(map(repr, field.choices))}{hint})")
            return value
        if kind == "modes":
            if isinstance(value, str):
                if value not in ("auto", "all"):
                    raise self.error(key, f"expected \"auto\", \"all\" or an integer >= 1, got {value!r}")
                return value
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
                raise self.error(key, f"expected \"auto\", \"all\" or an integer >= 1, got {_describe(value)}")
            return int(value)
        if kind == "boolean":
            if not isinstance(value, (bool, np.bool_)):
                raise self.error(key, f"expected true or false, got {_describe(value)}")
            return bool(value)
        if kind == "number_or_vector":
            if isinstance(value, (list, tuple, np.ndarray)):
                return [self.number(f"{key}[{i}]", v, "nonnegative", unit) for i, v in enumerate(value)]
            return self.number(key, value, "nonnegative", unit)
        if kind == "vector":
            if not isinstance(value, (list, tuple, np.ndarray)) or np.ndim(value) != 1:
                raise self.error(key, f"expected an array of numbers [{unit}], got {_describe(value)}")
            return [self.number(f"{key}[{i}]", v, "", unit) for i, v in enumerate(value)]
        raise AssertionError(kind)  # pragma: no cover

    def number(self, key, value, check="", unit=""):
        if not _is_real(value):
            hint = ""
            if isinstance(value, str):
                try:
                    float(value)
                    hint = "; write numbers without quotes"
                except ValueError:
                    pass
            u = f" [{unit}]" if unit and unit != "-" else ""
            raise self.error(key, f"expected a number{u}, got {_describe(value)}{hint}")
        try:
            x = float(value)
        except OverflowError:
            x = math.inf
        if not math.isfinite(x):
            raise self.error(key, f"must be finite, got {x!r}")
        if check == "positive" and x <= 0.0:
            raise self.error(key, f"must be > 0, got {x!r}")
        if check == "nonnegative" and x < 0.0:
            raise self.error(key, f"must be >= 0, got {x!r}")
        return x

    def fields(self, prefix, raw: Mapping, spec: dict[str, _Field], joint=None) -> dict:
        out = {}
        for name, field in spec.items():
            key = _join(prefix, name)
            if name in raw:
                out[name] = self.value(key, field, raw[name], _unit(field, joint))
            elif field.required:
                unit = _unit(field, joint)
                u = f" [{unit}]" if unit and unit != "-" else ""
                raise self.error(key, f"missing required key ({field.doc}{u})")
            elif field.default is not None:
                out[name] = field.default
        return out

    def from_value_error(self, exc: ValueError, mapping: dict, fallback: str) -> ScenarioError:
        """Re-key a ValueError of a Model or drive constructor ("name must be ...")."""
        msg = str(exc)
        name = msg.split(" ", 1)[0]
        if name in mapping:
            return self.error(mapping[name], msg[len(name):].strip())
        return self.error(fallback, msg)

    # ---- the scenario
    def run(self, raw) -> tuple[dict, Model, tuple]:
        raw = self.table("scenario", raw)
        self.unknown("", raw, [*_TOP_SCALARS, *_TABLES, "sweep"])  # (Scenario takes [sweep] off first)
        data: dict = {}
        for name, field in _TOP_SCALARS.items():
            if name in raw:
                data[name] = self.value(name, field, raw[name])
        for name in _REQUIRED_TABLES:
            if name not in raw:
                if name == "motion":
                    raise self.error("motion", "missing required tables [motion.length] (the prismatic "
                                               "joint) and [motion.angle] (the revolute joint)")
                keys = [k for k, f in _TABLES[name].items() if f.required]
                raise self.error(name, f"missing required table [{name}] (keys {', '.join(keys)})")
        for name, spec in _TABLES.items():
            if name == "motion":
                data["motion"] = self.motion(raw["motion"])
                continue
            table = self.table(name, raw.get(name, {}))
            self.unknown(name, table, spec)
            data[name] = self.fields(name, table, spec)

        # cross-checks
        Lt = data["beam"]["total_length"]
        sim = data["simulation"]
        nd = sim.get("dynamic_modes")
        if isinstance(nd, int) and nd > data["model"]["n_modes"]:
            raise self.error("simulation.dynamic_modes", f"must be <= model.n_modes = {data['model']['n_modes']}, "
                                                         f"got {nd}")
        if "min_length" in sim and sim["min_length"] >= Lt:
            raise self.error("simulation.min_length",
                             f"must be < beam.total_length = {Lt:g} m, got {sim['min_length']!r}")
        L0 = data["motion"]["length"]["initial"]
        if not 0.0 < L0 < Lt:
            raise self.error("motion.length.initial",
                             f"initial free length must lie in (0, beam.total_length = {Lt:g}) m, got {L0!r}")
        if "min_length" in sim:
            if L0 < sim["min_length"]:
                raise self.error("motion.length.initial", f"initial free length {L0:g} m is below "
                                                          f"simulation.min_length = {sim['min_length']:g} m")
        elif L0 < _DEFAULT_MIN_LENGTH_RATIO * Lt:
            raise self.error("motion.length.initial",
                             f"initial free length {L0:g} m is below the default simulation.min_length = "
                             f"{_DEFAULT_MIN_LENGTH_RATIO:g} beam.total_length = {_DEFAULT_MIN_LENGTH_RATIO * Lt:g}"
                             f" m (set simulation.min_length to allow it)")
        init = data["initial"]
        if "tip_deflection" in init and "q" in init:
            raise self.error("initial.tip_deflection",
                             "give either initial.tip_deflection or initial.q, not both")

        beam, m = data["beam"], data["model"]
        try:
            model = Model(
                total_length=beam["total_length"], mass_per_length=beam["mass_per_length"],
                flexural_rigidity=beam["flexural_rigidity"], hub_inertia=data["hub"]["inertia"],
                tip_mass=data["tip"]["mass"], gravity=data["environment"]["gravity"],
                n_modes=m["n_modes"], variant=m["variant"],
                **{name: m[name] for name in ("tip_stiffening", "modal_damping", "stiffness_damping", *EFFECTS)
                   if name in m},
            )
        except ValueError as exc:
            raise self.from_value_error(exc, _MODEL_KEYS, "model") from exc
        k = model.n_modes
        for name in ("q", "q_rate"):
            if name in init and len(init[name]) != k:
                raise self.error(f"initial.{name}",
                                 f"must have model.n_modes = {k} entries, got {len(init[name])}")
        # an initial state beyond the small-deflection limit would never trigger simulate's event
        ratio = sim.get("max_deflection_ratio", _DEFAULT_MAX_DEFLECTION_RATIO)
        if "tip_deflection" in init or "q" in init:
            key = "initial.tip_deflection" if "tip_deflection" in init else "initial.q"
            u = (abs(init["tip_deflection"]) if "tip_deflection" in init else
                 abs(float(np.dot(model.integrals.tip, init["q"]))) / math.sqrt(model.mass_per_length * L0))
            if u > ratio * L0:
                raise self.error(key, f"initial tip deflection {u:g} m exceeds simulation.max_deflection_ratio"
                                      f" = {ratio:g} of the initial length {L0:g} m (small-deflection limit)")
        drives = tuple(self.drive(j, data["motion"][j]) for j in _JOINTS)
        return data, model, drives

    def motion(self, raw) -> dict:
        motion = self.table("motion", raw)
        self.unknown("motion", motion, _JOINTS)
        out = {}
        for joint in _JOINTS:
            if joint not in motion:
                other = "angle" if joint == "length" else "length"
                given = f"; only [motion.{other}] is given" if other in motion else ""
                raise self.error(f"motion.{joint}", f"missing required table [motion.{joint}] (the "
                                                    f"{_JOINT_INFO[joint][0]}{given})")
            out[joint] = self.joint(joint, motion[joint])
        return out

    def joint(self, joint, raw) -> dict:
        prefix = f"motion.{joint}"
        table = self.table(prefix, raw)
        names = tuple(PROFILES)
        if "profile" not in table:
            raise self.error(f"{prefix}.profile", f"missing required key (one of {', '.join(map(repr, names))})")
        profile = self.value(f"{prefix}.profile", _F("choice", choices=names), table["profile"])
        spec = PROFILES[profile]
        desc, _, _, load_key, load_unit, load_doc = _JOINT_INFO[joint]
        other_joint = "angle" if joint == "length" else "length"
        other_load = _JOINT_INFO[other_joint][3]
        allowed = ["profile", *spec] + ([load_key] if profile == "free" else [])
        all_profile_keys = {k for s in PROFILES.values() for k in s}
        for k in table:
            if k in allowed:
                continue
            key = f"{prefix}.{k}"
            if k == other_load:
                raise self.error(key, f"{k!r} belongs to motion.{other_joint}; motion.{joint} (the {desc}) "
                                      f"takes {load_key!r} [{load_unit}] (with profile = 'free')")
            if k == load_key:
                raise self.error(key, f"only profile 'free' takes an applied {load_key}, "
                                      f"profile is {profile!r}")
            if k in all_profile_keys:
                raise self.error(key, f"not a key of profile {profile!r} (its keys: {', '.join(allowed)})")
        self.unknown(prefix, table, allowed)
        out = {"profile": profile}
        out.update(self.fields(prefix, table, spec, joint))
        if profile == "free":
            out[load_key] = (self.number(f"{prefix}.{load_key}", table[load_key], "", load_unit)
                             if load_key in table else 0.0)
        return out

    def drive(self, joint, spec: dict):
        prefix = f"motion.{joint}"
        params = {k: v for k, v in spec.items() if k != "profile"}
        mapping = {name: f"{prefix}.{name}" for name in params}
        try:
            if spec["profile"] == "free":
                load_key = _JOINT_INFO[joint][3]
                mapping["load"] = f"{prefix}.{load_key}"
                return _drives.Free(initial=params["initial"], rate=params["rate"], load=params[load_key])
            return _DRIVE_CLASSES[spec["profile"]](**params)
        except ValueError as exc:
            raise self.from_value_error(exc, mapping, prefix) from exc


def _join(prefix, key):
    return f"{prefix}.{key}" if prefix else key


# ----------------------------------------------------------------------------- TOML writer
_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _toml_string(key)


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value) -> str:
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)  # shortest round-trip form, always with '.' or 'e'
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):  # an inline table (a swept table value)
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _dump_toml(data: dict, comments: dict[str, str], header: str = "") -> str:
    lines = [header] if header else []

    def pair(path, key, value):
        line = f"{_toml_key(key)} = {_toml_value(value)}"
        note = comments.get(".".join([*path, key]))
        return f"{line}  # {note}" if note else line

    for k, v in data.items():
        if not isinstance(v, dict):
            lines.append(pair([], k, v))

    def table(path, d):
        scalars = [(k, v) for k, v in d.items() if not isinstance(v, dict)]
        subs = [(k, v) for k, v in d.items() if isinstance(v, dict)]
        if scalars or not subs:
            lines.append("")
            lines.append("[" + ".".join(_toml_key(p) for p in path) + "]")
            lines.extend(pair(path, k, v) for k, v in scalars)
        for k, v in subs:
            table([*path, k], v)

    for k, v in data.items():
        if isinstance(v, dict):
            table([k], v)
    return "\n".join(lines) + "\n"


def _comments(data: dict) -> dict[str, str]:
    """'[unit] doc' for every key of a normalized scenario."""
    out = {}

    def note(field, unit):
        return f"[{unit}] {field.doc}" if unit else field.doc

    for table, spec in _TABLES.items():
        for name, field in spec.items():
            out[f"{table}.{name}"] = note(field, field.unit)
    for joint in _JOINTS:
        spec = data.get("motion", {}).get(joint, {})
        fields = PROFILES.get(spec.get("profile"), {})
        for name, field in fields.items():
            out[f"motion.{joint}.{name}"] = note(field, _unit(field, joint))
        desc, _, _, load_key, load_unit, load_doc = _JOINT_INFO[joint]
        out[f"motion.{joint}.{load_key}"] = f"[{load_unit}] {load_doc} (constant)"
        out[f"motion.{joint}.profile"] = desc
    sweep = data.get("sweep")
    if isinstance(sweep, dict):
        out["sweep.mode"] = "\"grid\" (every combination, last key fastest) or \"zip\" (element-wise)"
        for key in sweep:
            if key != "mode":
                unit = _key_unit(key, data)
                out[f"sweep.{key}"] = f"[{unit}] swept" if unit else "swept"
    return out


def _key_unit(key: str, data: dict) -> str:
    """The unit of a dotted scenario key ('' if it has none or is a table)."""
    table, _, name = key.rpartition(".")
    if table in _TABLES and name in _TABLES[table]:
        unit = _TABLES[table][name].unit
        return "" if unit == "-" else unit
    parts = key.split(".")
    if len(parts) == 3 and parts[0] == "motion" and parts[1] in _JOINTS:
        joint, name = parts[1], parts[2]
        info = _JOINT_INFO[joint]
        if name == info[3]:
            return info[4]
        profile = data.get("motion", {}).get(joint, {}).get("profile")
        fields = PROFILES.get(profile, {})
        field = fields.get(name) or next((f[name] for f in PROFILES.values() if name in f), None)
        if field is not None:
            return _unit(field, joint)
    return ""


# ----------------------------------------------------------------------------- Scenario
class Scenario:
    """A validated scenario (see the module docstring for the file format).

    Parameters
    ----------
    data : mapping
        The parsed TOML content (as from :func:`tomllib.load`).
    source : str or Path, optional
        The file it came from (used in error messages and kept as ``source``).

    Raises
    ------
    ScenarioError
        For any unknown key, wrong type, missing or out-of-range value.

    Attributes
    ----------
    data : dict
        The normalized content (a copy): numbers as float, defaults filled in for
        ``hub``, ``tip``, ``environment``, ``model`` and the optional profile keys;
        ``simulation`` and ``initial`` hold only the keys given; ``sweep`` (last, when the
        scenario has one) the normalized ``[sweep]`` table.
    source : Path or None
        The file the scenario was loaded from (kept by :meth:`replace`).
    title, description : str or None
    """

    __hash__ = None

    def __init__(self, data: Mapping, source=None, *, _context: str | None = None):
        self._source = Path(source) if source is not None else None
        context = _context if _context is not None else (str(self._source) if self._source else None)
        sweep = None
        if isinstance(data, Mapping) and "sweep" in data:
            sweep = data["sweep"]
            data = {k: v for k, v in data.items() if k != "sweep"}
        self._data, self._model, self._drives = _Validator(context).run(data)
        self._base, self._cases = self, None
        if sweep is not None:
            base = Scenario._validated(copy.deepcopy(self._data), self._model, self._drives, self._source)
            self._data["sweep"], self._cases = _build_sweep(sweep, base, context)
            self._base = base

    @classmethod
    def _validated(cls, data, model, drives, source) -> "Scenario":
        obj = cls.__new__(cls)
        obj._source, obj._data, obj._model, obj._drives = source, data, model, drives
        obj._base, obj._cases = obj, None
        return obj

    # ---- construction
    @classmethod
    def from_toml(cls, text: str, source=None) -> "Scenario":
        """Parse and validate TOML text (``source`` names it in error messages)."""
        return cls(_parse_toml(text, source), source)

    # ---- views
    @property
    def data(self) -> dict:
        return copy.deepcopy(self._data)

    @property
    def source(self) -> Path | None:
        return self._source

    @property
    def title(self) -> str | None:
        return self._data.get("title")

    @property
    def description(self) -> str | None:
        return self._data.get("description")

    @property
    def sweep(self) -> dict | None:
        """The normalized ``[sweep]`` table (``{"mode": ..., "<dotted key>": [values], ...}``,
        a copy), or None when the scenario has none."""
        sweep = self._data.get("sweep")
        return copy.deepcopy(sweep) if sweep is not None else None

    def base(self) -> "Scenario":
        """The base case: this scenario without its ``[sweep]`` table (itself if it has none)."""
        return self._base

    def cases(self) -> list[tuple[dict, "Scenario"]]:
        """The cases of the ``[sweep]`` table: a list of ``(params, scenario)``.

        ``params`` maps each swept dotted key (in the order of the table) to the case's value,
        normalized as in :attr:`data` (e.g. ``{"motion.length.rate": 0.1, "tip.mass": 1.0}``);
        ``scenario`` is the validated case (``base().replace(**params)``, without a sweep).
        Order: ``mode = "grid"`` as :func:`itertools.product` over the keys in the order given
        (the last key varies fastest); ``mode = "zip"`` the i-th value of every key. Without a
        ``[sweep]`` table, one case: ``[({}, self)]``.
        """
        if self._cases is None:
            return [({}, self)]
        return [(copy.deepcopy(params), case) for params, case in self._cases]

    def model(self) -> Model:
        """The :class:`flexarm.Model` of ``[beam]``, ``[hub]``, ``[tip]``, ``[environment]``
        and ``[model]``."""
        return self._model

    def drives(self) -> tuple:
        """``(length_drive, angle_drive)``: the :mod:`flexarm.drives` objects of
        ``[motion.length]`` (L [m]) and ``[motion.angle]`` (theta [rad])."""
        return self._drives

    def simulate_kwargs(self) -> dict:
        """Keyword arguments for :func:`flexarm.simulate` (after model, length, angle):
        ``t_end`` and whichever of ``output_step``, ``rtol``, ``atol``, ``method``,
        ``min_length``, ``max_deflection_ratio`` the file gives, plus ``tip_deflection``
        (D [m], eq 47) or ``q0`` and ``q_rate0`` [m kg^1/2 (/s)] from ``[initial]``."""
        kwargs = dict(self._data["simulation"])
        init = self._data["initial"]
        if "tip_deflection" in init:
            kwargs["tip_deflection"] = init["tip_deflection"]
        if "q" in init:
            kwargs["q0"] = list(init["q"])
        if "q_rate" in init:
            kwargs["q_rate0"] = list(init["q_rate"])
        return kwargs

    # ---- running and changing
    def run(self, **overrides) -> SimulationResult:
        """Simulate the scenario.

        ``overrides`` are either scenario keys (dotted, passed as ``**{"motion.length.rate":
        0.1}``; the plain names ``t_end``, ``output_step``, ``rtol``, ``atol``, ``method``,
        ``min_length``, ``max_deflection_ratio`` mean ``simulation.<name>``, and
        ``tip_deflection``, ``q0``, ``q_rate0`` mean ``initial.tip_deflection``, ``initial.q``,
        ``initial.q_rate``), applied with :meth:`replace` and validated; or any other
        keyword of :func:`flexarm.simulate` (``progress``, ``t_eval``, ``max_step``, ...),
        passed through.

        A scenario with a ``[sweep]`` table runs its base case (:meth:`base`); :func:`run_sweep`
        runs the cases.
        """
        changes, passthrough = _split_overrides(overrides)
        base = self._base
        scenario = base.replace(changes) if changes else base
        length, angle = scenario.drives()
        kwargs = scenario.simulate_kwargs()
        kwargs.update(passthrough)
        return simulate(scenario.model(), length, angle, **kwargs)

    def replace(self, overrides: Mapping | None = None, /, **dotted) -> "Scenario":
        """A new, re-validated scenario with dotted keys changed.

        ``sc.replace(**{"motion.length.rate": 0.1, "simulation.t_end": 1.0})`` or
        ``sc.replace({"motion.length.rate": 0.1})``. A value ``None`` removes the key (its
        default applies again); a dict replaces a whole table. Changing a joint's
        ``profile`` drops that table's keys the new profile does not take, and setting
        ``initial.tip_deflection`` drops ``initial.q`` (and vice versa), unless those keys
        are set in the same call.

        The ``[sweep]`` table: ``sweep=None`` removes it (the same as :meth:`base`), a dict
        replaces it, ``"sweep.mode"`` sets its mode and ``"sweep.<dotted key>"`` one swept key
        (an array of values, or None to drop the key); every case is validated again.
        """
        changes = dict(overrides or {})
        changes.update(dotted)
        data = copy.deepcopy(self._data)
        context = f"{self._source} with overrides" if self._source else "overrides"
        for key, value in changes.items():
            if key == "sweep" or (isinstance(key, str) and key.startswith("sweep.")):
                if key == "sweep":
                    data.pop("sweep", None)
                    if value is not None:
                        data["sweep"] = _plain(value)
                else:
                    sweep = data.setdefault("sweep", {})
                    if not isinstance(sweep, dict):
                        raise ScenarioError("sweep", f"is a value, not a table (setting {key})", context)
                    if value is None:
                        sweep.pop(key[len("sweep."):], None)
                    else:
                        sweep[key[len("sweep."):]] = _plain(value)
                continue
            parts = key.split(".") if isinstance(key, str) else [""]
            if not all(parts):
                raise ScenarioError(repr(key), "not a dotted scenario key", context)
            node = data
            for i, part in enumerate(parts[:-1]):
                sub = node.get(part)
                if sub is None:
                    sub = node[part] = {}
                elif not isinstance(sub, dict):
                    raise ScenarioError(".".join(parts[: i + 1]), f"is a value, not a table (setting {key})",
                                        context)
                node = sub
            if value is None:
                node.pop(parts[-1], None)
            else:
                node[parts[-1]] = _plain(value)
        # consequences of a profile change or of switching the initial-deflection form
        for joint in _JOINTS:
            key = f"motion.{joint}.profile"
            table = data.get("motion", {}).get(joint)
            if key in changes and isinstance(table, dict) and table.get("profile") in PROFILES:
                profile = table["profile"]
                keep = {"profile", *PROFILES[profile]}
                if profile == "free":
                    keep.add(_JOINT_INFO[joint][3])
                for k in list(table):
                    if k not in keep and f"motion.{joint}.{k}" not in changes:
                        del table[k]
        init = data.get("initial")
        if isinstance(init, dict):
            for given, other in (("tip_deflection", "q"), ("q", "tip_deflection")):
                if changes.get(f"initial.{given}") is not None and f"initial.{other}" not in changes:
                    init.pop(other, None)
        return Scenario(data, self._source, _context=context)

    # ---- output
    def to_toml(self) -> str:
        """The normalized scenario as TOML text (with unit comments);
        ``load_scenario(tomllib.loads(sc.to_toml()))`` equals ``sc``."""
        header = "# flexarm scenario (SI units; Al-Bedoor & Khulief 1996)"
        return _dump_toml(self._data, _comments(self._data), header)

    def __eq__(self, other):
        if not isinstance(other, Scenario):
            return NotImplemented
        return self._data == other._data

    def __repr__(self):
        src = f", source={str(self._source)!r}" if self._source else ""
        return f"Scenario(title={self.title!r}{src})"


def _split_overrides(overrides: Mapping) -> tuple[dict, dict]:
    """(scenario changes by dotted key, other keywords of flexarm.simulate)."""
    changes, passthrough = {}, {}
    for key, value in overrides.items():
        if "." in key:
            changes[key] = value
        elif key in _RUN_ALIASES:
            changes[_RUN_ALIASES[key]] = value
        else:
            passthrough[key] = value
    return changes, passthrough


def _plain(value):
    """Overrides as plain TOML-like values (dicts, lists, scalars)."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    return value


def _parse_toml(text: str, source=None) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(None, f"invalid TOML: {exc}", source) from exc


# ----------------------------------------------------------------------------- functions
def load_scenario(path_or_dict) -> Scenario:
    """Load and validate one scenario.

    Parameters
    ----------
    path_or_dict : str, os.PathLike, mapping or Scenario
        A path to a ``.toml`` file, an already-parsed dict (as from :func:`tomllib.load`),
        or a :class:`Scenario` (returned as is).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Invalid TOML or an invalid scenario; the message starts with the dotted key (or the
        file name for a TOML syntax error) and names the file.
    OSError
        The file cannot be read.
    """
    if isinstance(path_or_dict, Scenario):
        return path_or_dict
    if isinstance(path_or_dict, Mapping):
        return Scenario(path_or_dict)
    if isinstance(path_or_dict, (str, os.PathLike)):
        path = Path(path_or_dict)
        raw = path.read_bytes()
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ScenarioError(None, f"not UTF-8 text: {exc}", str(path)) from exc
        return Scenario(_parse_toml(text, str(path)), path)
    raise TypeError(f"load_scenario expects a path, a dict or a Scenario, got {type(path_or_dict).__name__}")


def run_scenario(scenario_or_path_or_dict, **overrides) -> SimulationResult:
    """Load (if needed) and simulate a scenario; ``overrides`` as in :meth:`Scenario.run`."""
    return load_scenario(scenario_or_path_or_dict).run(**overrides)


def default_scenario() -> Scenario:
    """The built-in scenario ``flexarm/data/default.toml``: the paper's Fig. 2 fast deployment.

    Paper beam (Lt = 3.657 m, rho = 4.015 kg/m, EI = 756.65 N m^2), Jh = 0, m_e = 0, g = 0,
    k = 3 modes, tip stiffening "paper"; L = 1.8 + 0.5 t [m], theta = 0 fixed; initial static
    tip deflection D = -0.005 m (eq 47); t_end = 3.6 s, output every 0.005 s.
    """
    resource = resources.files("flexarm").joinpath("data").joinpath("default.toml")
    source = Path(resource) if isinstance(resource, os.PathLike) else None
    name = str(source) if source else "flexarm/data/default.toml"
    data = _parse_toml(resource.read_text(encoding="utf-8"), name)
    return Scenario(data, source)


# ----------------------------------------------------------------------------- sweeps
#: the values of ``[sweep] mode``
SWEEP_MODES = ("grid", "zip")
#: the largest number of cases a ``[sweep]`` table may make (each case is validated on loading)
MAX_SWEEP_CASES = 10_000


def _scenario_keys() -> list[str]:
    """Every dotted key (values and tables) a scenario can hold, for the sweep's key check."""
    keys = list(_TOP_SCALARS)
    for table, spec in _TABLES.items():
        keys.append(table)
        keys.extend(f"{table}.{name}" for name in spec)
    profile_keys = sorted({k for spec in PROFILES.values() for k in spec})
    for joint in _JOINTS:
        keys.append(f"motion.{joint}")
        keys.extend(f"motion.{joint}.{k}" for k in ["profile", *profile_keys, _JOINT_INFO[joint][3]])
    return keys


def _fmt(value) -> str:
    """A value as in the TOML file (for messages, CSV cells and legends)."""
    try:
        return _toml_value(value)
    except TypeError:
        return repr(value)


def _lookup(data: dict, key: str, default):
    node = data
    try:
        for part in key.split("."):
            node = node[part]
    except (KeyError, TypeError):
        return default
    return copy.deepcopy(node)


def _covers(swept: str, key) -> bool:
    return isinstance(key, str) and (key == swept or key.startswith((swept + ".", swept + "[")))


def _build_sweep(raw, base: Scenario, context) -> tuple[dict, list]:
    """Validate a raw ``[sweep]`` table against the validated base case; returns the normalized
    table and the list of (params, case scenario)."""

    def error(key, reason):
        return ScenarioError(key, reason, context)

    if not isinstance(raw, Mapping):
        raise error("sweep", f"expected a table, got {_describe(raw)}")
    mode = _Validator(context).value("sweep.mode", _F("choice", choices=SWEEP_MODES), raw.get("mode", "grid"))
    swept: dict = {}

    def flatten(prefix, table):
        for k, v in table.items():
            if not isinstance(k, str):
                raise error(_join("sweep", prefix), f"keys must be strings, got {k!r}")
            key = _join(prefix, k)
            if isinstance(v, Mapping):  # an unquoted dotted key (tip.mass = [...]) is a nested table in TOML
                flatten(key, v)
            else:
                swept[key] = v

    flatten("", {k: v for k, v in raw.items() if k != "mode"})
    if not swept:
        raise error("sweep", 'names no key to sweep (add e.g. "tip.mass" = [0.0, 1.0] to [sweep])')
    known = _scenario_keys()
    for key, values in swept.items():
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = (f"did you mean {close[0]!r}?" if close else
                    "expected a dotted scenario key such as 'motion.length.rate' or 'tip.mass'")
            raise error(f"sweep.{key}", f"unknown scenario key ({hint})")
        if isinstance(values, np.ndarray):
            values = values.tolist()
        if not isinstance(values, (list, tuple)) or len(values) == 0:
            raise error(f"sweep.{key}", f"must be a non-empty array of values, got {_describe(values)}")
        for j, v in enumerate(values):
            if v is None:
                raise error(f"sweep.{key}[{j}]", "expected a value, got None")
        swept[key] = [_plain(v) for v in values]
    keys = list(swept)
    for a in keys:
        for b in keys:
            if b.startswith(a + "."):
                raise error(f"sweep.{b}", f"overlaps sweep.{a}: sweep a table or its keys, not both")
    sizes = [len(swept[k]) for k in keys]
    if mode == "zip":
        if len(set(sizes)) > 1:
            lengths = ", ".join(f"{k}: {n}" for k, n in zip(keys, sizes))
            raise error("sweep", f"zip needs arrays of equal lengths, got {lengths}")
        n_cases = sizes[0]
        combos = ((i,) * len(keys) for i in range(n_cases))
    else:
        n_cases = math.prod(sizes)
        combos = itertools.product(*(range(n) for n in sizes))
    if n_cases > MAX_SWEEP_CASES:
        shape = " x ".join(map(str, sizes))
        raise error("sweep", f"{n_cases} cases (grid {shape}); at most {MAX_SWEEP_CASES}: split the sweep")
    normalized = [[None] * n for n in sizes]
    cases = []
    for ci, idx in enumerate(combos):
        changes = {k: swept[k][idx[j]] for j, k in enumerate(keys)}
        try:
            case = base.replace(changes)
        except ScenarioError as exc:
            raise _case_error(exc, keys, idx, ci, changes, context) from None
        params = {}
        for j, k in enumerate(keys):
            params[k] = _lookup(case._data, k, changes[k])
            if normalized[j][idx[j]] is None:
                normalized[j][idx[j]] = params[k]
        cases.append((params, case))
    table = {"mode": mode}
    table.update({k: normalized[j] for j, k in enumerate(keys)})
    return table, cases


def _case_error(exc: ScenarioError, keys, idx, ci, changes, context) -> ScenarioError:
    """A case's validation error, keyed by the swept value at fault when there is one."""
    where = ", ".join(f"{k} = {_fmt(v)}" for k, v in changes.items())
    reason = exc.reason if exc.reason is not None else str(exc)
    for j, k in enumerate(keys):
        if _covers(k, exc.key):
            text = reason if exc.key == k else f"{exc.key}: {reason}"
            if len(keys) > 1:
                text += f" (case {ci}: {where})"
            return ScenarioError(f"sweep.{k}[{idx[j]}]", text, context)
    what = f"{exc.key}: {reason}" if exc.key else reason
    return ScenarioError("sweep", f"case {ci} ({where}): {what}", context)


def _simulate_default(name):
    import inspect

    return inspect.signature(simulate).parameters[name].default


def _precheck(case: Scenario, t_start: float):
    """simulate's checks of the initial state, without integrating: (ok, y0, nd)."""
    from .integrate.problem import Problem as _System
    from .integrate.problem import initial_state, select_dynamic_modes

    model = case.model()
    length, angle = case.drives()
    kw = case.simulate_kwargs()
    try:
        y0 = initial_state(model, length, angle, q0=kw.get("q0"), q_rate0=kw.get("q_rate0"),
                           tip_deflection=kw.get("tip_deflection"), t0=t_start)
        nd = select_dynamic_modes(model, kw.get("dynamic_modes", "auto"))
        Lt = model.total_length
        min_length = kw.get("min_length", _DEFAULT_MIN_LENGTH_RATIO * Lt)
        ratio = kw.get("max_deflection_ratio", _DEFAULT_MAX_DEFLECTION_RATIO)
        if not min_length <= y0[0] <= Lt:
            return False, y0, nd
        system = _System(model, length, angle, dynamic_modes=nd)
        yr = system.reduce(y0)
        if not system.valid(t_start, yr):
            return False, y0, nd
        u_tip = float(model.integrals.tip[:nd] @ yr[2:system.nr]) / math.sqrt(model.mass_per_length * y0[0])
        return ratio * y0[0] - abs(u_tip) > 0, y0, nd
    except (ValueError, np.linalg.LinAlgError, FloatingPointError):
        return False, None, None


def _batch_obstacle(cases: list, passthrough: dict, nds: list) -> str | None:
    """Why the cases cannot run together in :func:`flexarm.simulate_batch` (None: they can)."""
    from . import fast

    if not fast.AVAILABLE:
        return "numba is not installed"
    for name, value in passthrough.items():
        if name == "backend":
            if value not in ("auto", "fast"):
                return f"backend={value!r}"
        elif name not in ("max_step", "t_start"):
            return f"simulate keyword {name!r}"
    kws = [c.simulate_kwargs() for c in cases]
    for i, (case, kw) in enumerate(zip(cases, kws)):
        method = kw.get("method", _simulate_default("method"))
        if method != "DOP853":
            return f"case {i}: simulation.method = {method!r} (the batch integrates with DOP853 only)"
        if any(fast.encode_drive(d) is None for d in case.drives()):
            return f"case {i}: a drive the compiled path cannot take"
        if np.ndim(kw.get("atol", 0.0)) != 0:
            return f"case {i}: a vector atol"
    shared = {
        "model.n_modes": [c.model().n_modes for c in cases],
        "simulation.rtol": [kw.get("rtol") for kw in kws],
        "simulation.atol": [kw.get("atol") for kw in kws],
        "simulation.max_deflection_ratio": [kw.get("max_deflection_ratio") for kw in kws],
        "simulation.output_step": [kw.get("output_step") for kw in kws],
        "the number of dynamic modes (simulation.dynamic_modes)": nds,
    }
    for name, values in shared.items():
        if any(v != values[0] for v in values):
            return f"{name} differs between cases (the batch shares it)"
    return None


class SweepResult:
    """The cases of a sweep and their results (:func:`run_sweep`); all values SI.

    Attributes
    ----------
    scenario : Scenario
        The swept scenario (with its ``[sweep]`` table).
    keys : list of str
        The swept dotted keys, in the order of the table.
    mode : str
        ``"grid"`` or ``"zip"``.
    params : list of dict
        Per case, swept key -> value (the order of :meth:`Scenario.cases`).
    scenarios : list of Scenario
        Per case, the validated case scenario.
    results : list of SimulationResult
        Per case, the simulation.
    backend : str
        ``"batch"`` (one call of :func:`flexarm.simulate_batch`, the cases in parallel on the
        compiled path) or ``"loop"`` (:meth:`Scenario.run` case after case).
    reason : str or None
        Why the loop was taken (None for the batch).
    wall_time : float
        Wall time of :func:`run_sweep` [s] (checks, integration and result assembly).

    ``len(sweep)`` is the number of cases; iterating gives ``(params, result)`` pairs, as does
    ``sweep[i]``.
    """

    #: the per-case columns of :meth:`table` after the case index and the swept keys
    COLUMNS = ("status", "message", "final_time", "max_abs_tip_deflection", "final_tip_deflection",
               "max_abs_force", "max_abs_torque", "final_length", "nfev")

    def __init__(self, scenario, params, scenarios, results, backend, reason, wall_time):
        self.scenario = scenario
        sweep = scenario.sweep or {"mode": "grid"}
        self.mode = sweep["mode"]
        self.keys = [k for k in sweep if k != "mode"]
        self.params, self.scenarios, self.results = params, scenarios, results
        self.backend, self.reason, self.wall_time = backend, reason, wall_time

    def __len__(self):
        return len(self.results)

    def __iter__(self):
        return iter(zip(self.params, self.results))

    def __getitem__(self, i):
        return self.params[i], self.results[i]

    @property
    def stopped(self) -> list[int]:
        """Indices of the cases that stopped early (status != 0)."""
        return [i for i, r in enumerate(self.results) if r.status != 0]

    @property
    def success(self) -> bool:
        """Whether every case reached its t_end."""
        return not self.stopped

    def table(self) -> list[dict]:
        """One row (a dict) per case: ``case`` (index), the swept keys, ``status``, ``message``,
        ``final_time`` [s], ``max_abs_tip_deflection`` [m] (max |u(L, t)| over the output
        grid), ``final_tip_deflection`` [m], ``max_abs_force`` [N] (prismatic joint),
        ``max_abs_torque`` [N m] (revolute joint), ``final_length`` [m] and ``nfev``. A case that
        stopped early gives the values up to its stop (NaN if it has no output point)."""
        def peak(x):
            return float(np.max(np.abs(x))) if len(x) else math.nan

        def last(x):
            return float(x[-1]) if len(x) else math.nan

        rows = []
        for i, (params, res) in enumerate(self):
            tip = res.tip_deflection
            row = {"case": i, **params}
            row.update(status=res.status, message=res.message, final_time=last(res.t),
                       max_abs_tip_deflection=peak(tip), final_tip_deflection=last(tip),
                       max_abs_force=peak(res.force), max_abs_torque=peak(res.torque),
                       final_length=last(res.length), nfev=res.nfev)
            rows.append(row)
        return rows

    def to_csv(self, path) -> Path:
        """Write :meth:`table` as CSV (header: the column names; numbers in full precision,
        strings as they are, arrays and tables of swept values as TOML text)."""
        path = Path(path)
        rows = self.table()
        names = ["case", *self.keys, *self.COLUMNS]

        def cell(v):
            if isinstance(v, str):
                return v
            if isinstance(v, (float, np.floating)):
                return repr(float(v))
            return _fmt(v)

        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(names)
            for row in rows:
                w.writerow([cell(row[name]) for name in names])
        return path

    def plot(self, path=None, title=None):
        """max |tip deflection| [mm] against the first swept key, one line per value of the
        other keys (grid; a single line for zip); cases that stopped early are marked with a
        red cross. Returns the matplotlib figure; writes it to ``path`` when given (without
        pyplot, as :mod:`flexarm.plots`)."""
        from .plots import _figure, _save

        fig = _figure(path, (7.0, 4.5))
        ax = fig.subplots()
        peak = [r["max_abs_tip_deflection"] * 1e3 for r in self.table()]
        if not self.keys:
            xkey, xs = "case", list(range(len(self)))
        else:
            xkey, xs = self.keys[0], [p[self.keys[0]] for p in self.params]
        numeric = all(_is_real(x) for x in xs)
        if numeric:
            xpos = [float(x) for x in xs]
        else:
            labels = list(dict.fromkeys(_fmt(x) for x in xs))
            xpos = [labels.index(_fmt(x)) for x in xs]
            ax.set_xticks(range(len(labels)))
            ax.set_xticklabels(labels, rotation=20 if max(map(len, labels)) > 8 else 0, fontsize=8)
        groups: dict = {}
        others = self.keys[1:] if self.mode == "grid" else []
        data = self.scenario.data
        units = {k: _key_unit(k, data) for k in others}
        for i, p in enumerate(self.params):
            label = ", ".join(f"{k} = {_fmt(p[k])}" + (f" {units[k]}" if units[k] and _is_real(p[k]) else "")
                              for k in others)
            groups.setdefault(label, []).append(i)
        for label, idx in groups.items():
            if numeric:
                idx = sorted(idx, key=lambda i: xpos[i])
            ax.plot([xpos[i] for i in idx], [peak[i] for i in idx], "o-", ms=4, label=label or None)
        stopped = self.stopped
        if stopped:
            ax.plot([xpos[i] for i in stopped], [peak[i] for i in stopped], "x", color="red", ms=9, mew=2,
                    label="stopped early")
        unit = _key_unit(xkey, data) if self.keys else ""
        ax.set_xlabel(f"{xkey} [{unit}]" if unit else xkey)
        ax.set_ylabel("max |tip deflection| [mm]")
        ax.grid(alpha=0.3)
        if any(groups) or stopped:
            ax.legend(fontsize=7)
        name = title or self.scenario.title or "flexarm sweep"
        ax.set_title(f"{name}\n{len(self)} cases ({self.mode}), backend {self.backend}", fontsize=9)
        fig.tight_layout()
        return _save(fig, path, 100)

    def summary(self) -> str:
        """One line: cases, mode, backend (and why the loop), wall time, cases stopped early."""
        sweep = self.scenario.sweep or {}
        sizes = " x ".join(str(len(sweep[k])) for k in self.keys)
        how = (f"{self.mode} {sizes} of {', '.join(self.keys)}" if self.mode == "grid" else
               f"zip of {', '.join(self.keys)}") if self.keys else "no sweep"
        backend = self.backend + (f" ({self.reason})" if self.reason else "")
        return (f"{len(self)} cases ({how}), backend {backend}, wall time {self.wall_time:.3g} s, "
                f"{len(self.stopped)} stopped early")

    def __repr__(self):
        return (f"SweepResult(cases={len(self)}, keys={self.keys!r}, mode={self.mode!r}, backend={self.backend!r}, "
                f"stopped={len(self.stopped)})")


def run_sweep(scenario, *, batch=None, on_case=None, **overrides) -> SweepResult:
    """Run every case of a scenario's ``[sweep]`` table.

    Parameters
    ----------
    scenario : Scenario, path or dict
        The swept scenario (:func:`load_scenario` is applied). Without a ``[sweep]`` table it
        is one case with no swept key.
    batch : bool or None, default None
        None: one call of :func:`flexarm.simulate_batch` (the cases in parallel on the compiled
        path) when every case allows it, else a loop over :meth:`Scenario.run`. True: the
        batch or a ValueError saying why not. False: the loop.
    on_case : callable, optional
        Called as ``on_case(i, n_cases)`` when case ``i`` is done (for a progress bar).
    **overrides
        As in :meth:`Scenario.run`, applied to the base case before the sweep (``t_end=0.3``,
        ``**{"tip.mass": 1.0}``, ...; a swept key cannot be overridden), or keywords of
        :func:`flexarm.simulate` passed to every case (``max_step``, ``t_start``, ``progress``,
        ``backend``, ...; the batch takes ``max_step``, ``t_start`` and backend "auto"/"fast",
        any other sends the sweep to the loop).

    Returns
    -------
    SweepResult

    Notes
    -----
    The batch needs, for every case: method DOP853, drives the compiled path takes
    (:func:`flexarm.fast.encode_drive`; every scenario profile does) and a scalar atol; and,
    shared by all cases: ``model.n_modes``, the number of dynamic modes, ``rtol``, ``atol``,
    ``max_deflection_ratio`` and ``output_step``. Its results equal those of
    :meth:`Scenario.run` per case to the integration tolerance, on the same output grid --
    except when the cases have different ``t_end`` and no ``simulation.output_step``: they then
    share the step (max t_end - t_start)/1000 where a single run would take (t_end -
    t_start)/1000 (give ``output_step`` for identical grids). Every case's initial state is
    checked before anything is integrated.

    Raises
    ------
    ScenarioError
        An invalid override, or a case that :func:`flexarm.simulate` rejects before
        integrating (key ``sweep``, the message names the case and its values).
    """
    sc = load_scenario(scenario)
    changes, passthrough = _split_overrides(overrides)
    if changes:
        swept = [k for k in (sc.sweep or {}) if k != "mode"]
        for key in changes:
            for k in swept:
                if _covers(k, key) or _covers(key, k):
                    raise ScenarioError(f"sweep.{k}", f"is swept: it cannot also be overridden (by {key})",
                                        str(sc.source) if sc.source else None)
        sc = sc.replace(changes)
    wall0 = time.perf_counter()
    cases = sc.cases()
    params = [p for p, _ in cases]
    scenarios = [c for _, c in cases]
    n = len(cases)
    t_start = float(passthrough.get("t_start", 0.0))
    checks = [_precheck(c, t_start) for c in scenarios]
    done = {}  # cases run already (a failed check that simulate does not confirm)
    for i, (ok, _, _) in enumerate(checks):
        if not ok:
            done[i] = _run_case(i, params[i], scenarios[i], passthrough, sc)  # raises simulate's own error
    nds = [nd for _, _, nd in checks]
    if batch is False:
        reason = "batch=False"
    elif done:
        reason = f"case {min(done)}: its initial state could not be checked for the batch"
    else:
        reason = _batch_obstacle(scenarios, passthrough, nds)
    if batch is True and reason is not None:
        raise ValueError(f"run_sweep(batch=True): the cases cannot run as one batch: {reason}")
    if reason is None:
        from .fast import simulate_batch

        kws = [c.simulate_kwargs() for c in scenarios]
        k = scenarios[0].model().n_modes
        y0s = [y0 for _, y0, _ in checks]
        results = simulate_batch(
            [c.model() for c in scenarios], [c.drives()[0] for c in scenarios], [c.drives()[1] for c in scenarios],
            [kw["t_end"] for kw in kws], t_start=t_start,
            q0=np.array([y0[2:2 + k] for y0 in y0s]), q_rate0=np.array([y0[k + 4:2 * k + 4] for y0 in y0s]),
            output_step=kws[0].get("output_step"), rtol=kws[0].get("rtol", _simulate_default("rtol")),
            atol=kws[0].get("atol", _simulate_default("atol")), max_step=passthrough.get("max_step", np.inf),
            min_length=[kw.get("min_length") for kw in kws],
            max_deflection_ratio=kws[0].get("max_deflection_ratio"), dynamic_modes=nds[0])
        if on_case is not None:
            for i in range(n):
                on_case(i, n)
        backend = "batch"
    else:
        results = []
        for i in range(n):
            results.append(done[i] if i in done else _run_case(i, params[i], scenarios[i], passthrough, sc))
            if on_case is not None:
                on_case(i, n)
        backend = "loop"
    return SweepResult(sc, params, scenarios, results, backend, reason, time.perf_counter() - wall0)


def _run_case(i, params, case: Scenario, passthrough, sweep: Scenario) -> SimulationResult:
    try:
        return case.run(**passthrough)
    except ScenarioError:
        raise
    except ValueError as exc:
        where = ", ".join(f"{k} = {_fmt(v)}" for k, v in params.items())
        raise ScenarioError("sweep", f"case {i} ({where}): {exc}",
                            str(sweep.source) if sweep.source else None) from exc
