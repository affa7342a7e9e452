"""The client layer's only bridge into the numerical core's internals (TEMPORARY).

Three names, and nothing else: :data:`DEFAULTS`, :func:`check_initial_state` and
:func:`compiled_path_obstacle`. The core rewrite provides them in
``flexarm.integrate.problem``; until it is merged they are built here on today's modules
(:func:`flexarm.simulate`'s signature and constants, the private ``simulate._System``,
:func:`flexarm.fast.eligible`). The scenario package (validator, scenario, sweep) and
:mod:`flexarm.cli` use the run defaults, the initial-state check and the compiled-path test
only through this module, so the merge replaces the body of this file by::

    from ..integrate.problem import DEFAULTS, check_initial_state, compiled_path_obstacle

(or the callers import that module directly and this file goes). :mod:`flexarm.cli` imports
this private module of the scenario package: acceptable as a temporary bridge only, it goes
with the merge.
"""

from __future__ import annotations

import inspect
import math

import numpy as np

from ..simulate import DEFAULT_MIN_LENGTH_RATIO, simulate

__all__ = ["DEFAULTS", "check_initial_state", "compiled_path_obstacle"]


def _signature_defaults() -> dict:
    params = inspect.signature(simulate).parameters
    out = {name: params[name].default for name in ("method", "rtol", "atol", "max_step", "output_step")}
    # min_length defaults to None in simulate's signature, meaning this fraction of total_length
    out["min_length_ratio"] = DEFAULT_MIN_LENGTH_RATIO
    out.update({name: params[name].default for name in ("max_deflection_ratio", "dynamic_modes")})
    return out


#: The run defaults of :func:`flexarm.simulate`: ``method``, ``rtol``, ``atol``, ``max_step``
#: [s], ``output_step`` (None: (t_end - t_start)/1000), ``min_length_ratio`` (the default
#: ``min_length`` as a fraction of ``total_length``), ``max_deflection_ratio`` and
#: ``dynamic_modes``. Today read from simulate's signature; to be replaced by
#: ``flexarm.integrate.problem.DEFAULTS``.
DEFAULTS: dict = _signature_defaults()


def check_initial_state(model, length, angle, *, t_start=0.0, q0=None, q_rate0=None, tip_deflection=None,
                        min_length=None, max_deflection_ratio=None, dynamic_modes=None) -> None:
    """Run :func:`flexarm.simulate`'s checks of the initial state without integrating.

    The keywords are the initial-state ones of :func:`flexarm.simulate` (``t_start``, ``q0``,
    ``q_rate0``, ``tip_deflection``, ``min_length``, ``max_deflection_ratio``,
    ``dynamic_modes``; None means simulate's default). Returns None when simulate would start
    the integration; raises the ValueError simulate would raise otherwise (initial length
    outside [min_length, total_length], mass matrix not positive definite, initial tip
    deflection beyond the small-deflection limit, ...).

    Today built on the private ``flexarm.simulate._System``; to be replaced by
    ``flexarm.integrate.problem.check_initial_state``.
    """
    from ..simulate import _System, initial_state, select_dynamic_modes

    t0 = float(t_start)
    Lt = model.total_length
    lmin = DEFAULTS["min_length_ratio"] * Lt if min_length is None else float(min_length)
    ratio = DEFAULTS["max_deflection_ratio"] if max_deflection_ratio is None else float(max_deflection_ratio)
    y0 = initial_state(model, length, angle, q0=q0, q_rate0=q_rate0, tip_deflection=tip_deflection, t0=t0)
    if not (lmin <= y0[0] <= Lt):
        raise ValueError(f"initial length {y0[0]:g} m is outside [min_length={lmin:g}, total_length={Lt:g}] m")
    nd = select_dynamic_modes(model, DEFAULTS["dynamic_modes"] if dynamic_modes is None else dynamic_modes)
    system = _System(model, length, angle, nd)
    yr = system.reduce(y0)
    if not system.definite(t0, yr):
        raise ValueError("the mass matrix is not positive definite at the initial state (outside the model's "
                         "validity domain: check hub_inertia, tip_mass and the initial deflection)")
    u_tip = float(model.integrals.tip[:nd] @ yr[2:system.nr]) / math.sqrt(model.mass_per_length * y0[0])
    if ratio * y0[0] - abs(u_tip) <= 0:
        raise ValueError(f"initial tip deflection exceeds max_deflection_ratio = {ratio:g} of the initial length")


def compiled_path_obstacle(length, angle, method=None, progress=None, atol=None) -> str | None:
    """Why a run with these drives and settings cannot take the compiled path
    (:mod:`flexarm.fast`): None when it can, else the reason (numba missing, a method other
    than DOP853, a progress callback, a vector atol, a drive the compiled path cannot take).
    ``method`` and ``atol`` default to :data:`DEFAULTS`'.

    Today built on :func:`flexarm.fast.eligible`; to be replaced by
    ``flexarm.integrate.problem.compiled_path_obstacle``.
    """
    from .. import fast

    method = DEFAULTS["method"] if method is None else method
    atol = DEFAULTS["atol"] if atol is None else atol
    if fast.eligible(length, angle, method, progress, atol):
        return None
    # the reason, in fast.eligible's order of conditions
    if not fast.AVAILABLE:
        return "numba is not installed"
    if method != "DOP853":
        return f"method = {method!r} (the compiled path integrates with DOP853 only)"
    if progress is not None:
        return "a progress callback"
    if np.ndim(atol) != 0:
        return "a vector atol"
    return "a drive the compiled path cannot take"
