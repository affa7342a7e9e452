"""Input validation shared by every layer: one rule for "a real number", naming the parameter."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["check_real"]


def check_real(name: str, value, *, positive: bool = False, nonnegative: bool = False, lower=None,
               upper=None) -> float:
    """``value`` as a finite float, or ValueError naming ``name`` (bools and strings refused);
    optionally within [lower, upper] (bounds where a larger value can only be a mistake)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if positive and value <= 0.0:
        raise ValueError(f"{name} must be > 0, got {value!r}")
    if nonnegative and value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    if lower is not None and value < lower:
        raise ValueError(f"{name} must be >= {lower:g}, got {value!r}")
    if upper is not None and value > upper:
        raise ValueError(f"{name} must be <= {upper:g}, got {value!r}")
    return value
