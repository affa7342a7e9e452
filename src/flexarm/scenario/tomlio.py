"""TOML in and out for scenarios: :func:`parse_toml` (``tomllib`` with errors as
:class:`ScenarioError`) and the writer behind :meth:`flexarm.scenario.Scenario.to_toml`
(:func:`dump_toml`; ``tomllib`` only reads). The writer's output reads back to the same data.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping

import numpy as np

from .schema import ScenarioError

__all__ = ["parse_toml", "dump_toml", "toml_value", "format_value"]

# ----------------------------------------------------------------------------- writing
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


def toml_value(value) -> str:
    """One value as TOML text (numbers in their shortest round-trip form, inline arrays and tables)."""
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
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):  # an inline table (a swept table value)
        return "{" + ", ".join(f"{_toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def dump_toml(data: dict, comments: dict[str, str], header: str = "") -> str:
    """TOML text of a nested dict: top-level values first, then one ``[table]`` per dict, each
    ``key = value`` followed by ``# comment`` when ``comments`` has one for its dotted key."""
    lines = [header] if header else []

    def pair(path, key, value):
        line = f"{_toml_key(key)} = {toml_value(value)}"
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


def format_value(value) -> str:
    """A value as in the TOML file (for messages, CSV cells and legends)."""
    try:
        return toml_value(value)
    except TypeError:
        return repr(value)


# ----------------------------------------------------------------------------- reading
def parse_toml(text: str, source=None) -> dict:
    """``tomllib.loads(text)``; a syntax error becomes a :class:`ScenarioError` naming ``source``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(None, f"invalid TOML: {exc}", source) from exc
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ScenarioError(None, "invalid scenario: arrays or inline tables nested too deeply", source) from None
