"""Exact derivatives of the equations of motion, for SciPy's implicit methods and linear analysis.

All of them come from the kernel's derivative mode (complex step, :mod:`flexarm.physics.jacobian`):
the derivatives of the one production copy of the equations, exact to round-off.
"""

from __future__ import annotations

__all__ = ["rhs_jacobian", "bias_derivatives", "mass_matrix_derivatives"]


def rhs_jacobian(problem, t, y):
    """d(problem.rhs(t, y))/dy for a :class:`flexarm.integrate.Problem` (:meth:`~flexarm.integrate.Problem.jacobian`)."""
    return problem.jacobian(t, y)


def mass_matrix_derivatives(model, s):
    """(Mt, dMt/ds) at s = [L, theta, q]: dMt[i, j, a] = dMt_ij/ds_a (n, n, n)."""
    from .physics.jacobian import mass_matrix_derivatives as _md

    return _md(model.terms, s)


def bias_derivatives(model, s, sdot):
    """(b, db/ds, db/dsdot) of the bias b (:func:`flexarm.dynamics.bias_forces`)."""
    from .physics.jacobian import bias_derivatives as _bd

    return _bd(model.terms, s, sdot)
