"""Kept for one release: the compiled path now lives in :mod:`flexarm.integrate.dop853` (the
loop), :mod:`flexarm.integrate.batch` (``simulate_batch``) and :mod:`flexarm.physics` (the kernel);
eligibility in :func:`flexarm.integrate.compiled_path_obstacle`."""

from __future__ import annotations

from .integrate.batch import simulate_batch
from .integrate.problem import compiled_path_obstacle
from .physics.jit import AVAILABLE

__all__ = ["AVAILABLE", "eligible", "encode_drive", "simulate_batch"]


def eligible(length, angle, method, progress, atol=0.0) -> bool:
    """Whether a run can take the compiled path (:func:`flexarm.integrate.compiled_path_obstacle`)."""
    return compiled_path_obstacle(length, angle, method, progress, atol) is None


def encode_drive(d):
    """(kind, params) of a built-in drive, or None (:meth:`flexarm.drives.Drive.code`)."""
    return d.code()
