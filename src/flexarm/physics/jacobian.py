r"""Derivatives of the equations of motion from the kernel's derivative mode (complex step).

:func:`flexarm.physics.eom.assemble` is generic in its number type. Evaluated at s + i h e_a
(h = 1e-30, far below any state's scale) it returns f(s) + i h df/ds_a + O(h^2): the imaginary
part divided by h is the exact first derivative, with no subtractive cancellation (Squire &
Trapp, SIAM Rev. 40(1), 110-112, 1998; Martins, Sturdza & Alonso, ACM TOMS 29(3), 2003). The
derivatives are therefore those of the one production kernel, not of a second copy of the
equations: Mt(s), b(s, sdot), and (through :mod:`flexarm.physics.solve`) the ODE right-hand
side, whose Jacobian :meth:`flexarm.integrate.Problem.jacobian` assembles column by column.
"""

from __future__ import annotations

import numpy as np

from ..model.terms import K
from .eom import equations

__all__ = ["STEP", "mass_matrix_derivatives", "bias_derivatives"]

#: the complex step h [same units as each perturbed component]
STEP = 1e-30


def mass_matrix_derivatives(P, s):
    """(Mt, dMt/ds) at s = [L, theta, q]: Mt (n, n) and dMt[i, j, a] = dMt_ij/ds_a (n, n, n)."""
    n = int(P[K]) + 2
    s = np.asarray(s, dtype=float)
    z = np.zeros(n, dtype=complex)
    dM = np.empty((n, n, n))
    Mt = None
    for a in range(n):
        sc = s.astype(complex)
        sc[a] += 1j * STEP
        Mc, _ = equations(P, sc, z, complex)
        dM[:, :, a] = Mc.imag / STEP
        if Mt is None:
            Mt = Mc.real.copy()
    return Mt, dM


def bias_derivatives(P, s, sdot):
    """(b, db/ds, db/dsdot) of the bias b(s, sdot) (everything in Lagrange's equations except
    Mt sddot and Q): (n,), (n, n), (n, n); row = equation, column = coordinate."""
    n = int(P[K]) + 2
    s = np.asarray(s, dtype=float)
    v = np.asarray(sdot, dtype=float)
    dbs = np.empty((n, n))
    dbv = np.empty((n, n))
    b = None
    for a in range(n):
        sc = s.astype(complex)
        sc[a] += 1j * STEP
        _, bc = equations(P, sc, v.astype(complex), complex)
        dbs[:, a] = bc.imag / STEP
        if b is None:
            b = bc.real.copy()
        vc = v.astype(complex)
        vc[a] += 1j * STEP
        _, bc = equations(P, s.astype(complex), vc, complex)
        dbv[:, a] = bc.imag / STEP
    return b, dbs, dbv
