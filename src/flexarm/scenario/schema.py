"""The scenario schema: every table and key of a scenario file, with its kind, unit, default
and one line of documentation (the source of the validator's checks and of the unit comments
that :meth:`flexarm.scenario.Scenario.to_toml` writes), and :class:`ScenarioError`.

Key names are dotted (``motion.length.rate``); units are SI, ``"pos"``/``"rate"`` in a profile
stand for m, m/s on ``motion.length`` and rad, rad/s on ``motion.angle``. Nothing here runs a
simulation: the tables name the :mod:`flexarm.model` options and :mod:`flexarm.drives` classes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import drives as _drives
from ..model import EFFECTS, TIP_STIFFENING_OPTIONS, VARIANTS
from ..integrate.problem import METHODS
from ..physics.equilibrium import START_OPTIONS

__all__ = [
    "ScenarioError", "Field", "TABLES", "TOP_SCALARS", "REQUIRED_TABLES", "JOINTS", "PROFILES", "JOINT_INFO",
    "DRIVE_CLASSES", "MODEL_KEYS", "RUN_ALIASES", "field_unit", "key_unit", "comments", "scenario_keys",
    "join_key", "covers", "is_real", "describe",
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
class Field:
    """The spec of one scenario key: what the validator accepts and the comment the writer adds."""

    kind: str                 # "number" | "integer" | "string" | "choice" | "vector"
    unit: str = ""
    doc: str = ""
    required: bool = False
    default: object = None    # None: no default, the key stays absent
    check: str = ""           # "" | "positive" | "nonnegative"
    choices: tuple = ()


_F = Field

# Top-level tables; the order here is the order of Scenario.data and of to_toml().
TABLES: dict[str, dict[str, Field]] = {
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
    "motion": {},  # the two joint tables, handled by Validator.motion / Validator.joint
    "initial": {
        "tip_deflection": _F("number", "m", "static tip deflection D of eq 47 (projected by eq 48)"),
        "q": _F("vector", "m kg^1/2", "initial modal coordinates q_i"),
        "q_rate": _F("vector", "m kg^1/2 / s", "initial modal rates"),
        "start": _F("choice", "", "initial deflection without tip_deflection or q: \"rest\" (undeflected), "
                                  "\"equilibrium\" (static equilibrium at the initial joint state: the sag "
                                  "under gravity, stiffened by the hub's initial rate) or \"auto\" (default: "
                                  "\"equilibrium\" when gravity acts on the deflection, i.e. variant "
                                  "\"consistent\", gravity != 0, gravity_transverse on; else \"rest\")",
                    choices=tuple(START_OPTIONS)),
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
TOP_SCALARS = {
    "title": _F("string", "", "free text"),
    "description": _F("string", "", "free text"),
}
REQUIRED_TABLES = ("beam", "motion", "simulation")
JOINTS = ("length", "angle")

# Units of the profile keys: "pos" and "rate" stand for m, m/s (length) or rad, rad/s (angle).
PROFILES: dict[str, dict[str, Field]] = {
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
JOINT_INFO = {
    # joint: (description, position unit, rate unit, load key, load unit, load doc)
    "length": ("prismatic joint, coordinate L", "m", "m/s", "force", "N", "applied force F"),
    "angle": ("revolute joint, coordinate theta", "rad", "rad/s", "torque", "N m", "applied torque T"),
}
DRIVE_CLASSES = {
    "constant": _drives.Constant,
    "constant_rate": _drives.ConstantRate,
    "smooth": _drives.Smooth,
    "sinusoid": _drives.Sinusoid,
    "spin_up": _drives.SpinUp,
}
MODEL_KEYS = {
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

# run(**overrides): plain keywords that are scenario keys
RUN_ALIASES = {name: f"simulation.{name}" for name in TABLES["simulation"]}
RUN_ALIASES.update({"tip_deflection": "initial.tip_deflection", "q0": "initial.q", "q_rate0": "initial.q_rate",
                    "start": "initial.start"})


def field_unit(field: Field, joint: str | None) -> str:
    """The unit of ``field``; a profile key's "pos"/"rate" made concrete for ``joint``."""
    if joint is None:
        return field.unit
    _, pos, rate, *_ = JOINT_INFO[joint]
    return {"pos": pos, "rate": rate}.get(field.unit, field.unit)


def is_real(value) -> bool:
    """Whether ``value`` is a real number (an int or float, not a bool)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def describe(value) -> str:
    """A short repr of a bad value with its type, for error messages."""
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + "..."
    return f"{text} ({type(value).__name__})"


def join_key(prefix, key):
    """The dotted key ``prefix.key`` (``key`` alone at the top level)."""
    return f"{prefix}.{key}" if prefix else key


def covers(swept: str, key) -> bool:
    """Whether the dotted ``key`` is ``swept`` or lies inside it (``motion.length`` covers
    ``motion.length.rate``; ``tip.mass`` covers ``tip.mass[2]``)."""
    return isinstance(key, str) and (key == swept or key.startswith((swept + ".", swept + "[")))


def scenario_keys() -> list[str]:
    """Every dotted key (values and tables) a scenario can hold, for the sweep's key check."""
    keys = list(TOP_SCALARS)
    for table, spec in TABLES.items():
        keys.append(table)
        keys.extend(f"{table}.{name}" for name in spec)
    profile_keys = sorted({k for spec in PROFILES.values() for k in spec})
    for joint in JOINTS:
        keys.append(f"motion.{joint}")
        keys.extend(f"motion.{joint}.{k}" for k in ["profile", *profile_keys, JOINT_INFO[joint][3]])
    return keys


# ----------------------------------------------------------------------------- unit comments
def comments(data: dict) -> dict[str, str]:
    """'[unit] doc' for every key of a normalized scenario."""
    out = {}

    def note(field, unit):
        return f"[{unit}] {field.doc}" if unit else field.doc

    for table, spec in TABLES.items():
        for name, field in spec.items():
            out[f"{table}.{name}"] = note(field, field.unit)
    for joint in JOINTS:
        spec = data.get("motion", {}).get(joint, {})
        fields = PROFILES.get(spec.get("profile"), {})
        for name, field in fields.items():
            out[f"motion.{joint}.{name}"] = note(field, field_unit(field, joint))
        desc, _, _, load_key, load_unit, load_doc = JOINT_INFO[joint]
        out[f"motion.{joint}.{load_key}"] = f"[{load_unit}] {load_doc} (constant)"
        out[f"motion.{joint}.profile"] = desc
    sweep = data.get("sweep")
    if isinstance(sweep, dict):
        out["sweep.mode"] = "\"grid\" (every combination, last key fastest) or \"zip\" (element-wise)"
        for key in sweep:
            if key != "mode":
                unit = key_unit(key, data)
                out[f"sweep.{key}"] = f"[{unit}] swept" if unit else "swept"
    return out


def key_unit(key: str, data: dict) -> str:
    """The unit of a dotted scenario key ('' if it has none or is a table)."""
    table, _, name = key.rpartition(".")
    if table in TABLES and name in TABLES[table]:
        unit = TABLES[table][name].unit
        return "" if unit == "-" else unit
    parts = key.split(".")
    if len(parts) == 3 and parts[0] == "motion" and parts[1] in JOINTS:
        joint, name = parts[1], parts[2]
        info = JOINT_INFO[joint]
        if name == info[3]:
            return info[4]
        profile = data.get("motion", {}).get(joint, {}).get("profile")
        fields = PROFILES.get(profile, {})
        field = fields.get(name) or next((f[name] for f in PROFILES.values() if name in f), None)
        if field is not None:
            return field_unit(field, joint)
    return ""
