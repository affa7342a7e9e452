r"""Energies on output rows (eqs 13-29), from the kernel :func:`flexarm.physics.eom.assemble`.

For each state (s, sdot): the kinetic energy U = 1/2 sdot^T Mt sdot + 1/2 c theta_dot^2 (eqs
13-21, 40; Mt holds -c in its theta-theta entry), the bending energy V_s (eq 22), gravity V_g
(eq 24, plus the consistent model's terms), the centrifugal energy V_r = 1/2 c theta_dot^2
(eqs 25-28, 41) and the Jacobi integral h = U + V_s + V_g - V_r [J].
"""

from __future__ import annotations

import numpy as np

from ..model.terms import K
from .jit import KERNEL, njit
from .eom import assemble
from .state import N_ROWS, N_XSLOTS, SD, X_C, X_VG, X_VS, S, as_params, scalar_offset

__all__ = ["energies", "ENERGY_NAMES"]

#: columns of :func:`energies`
ENERGY_NAMES = ("kinetic", "strain", "gravity", "centrifugal", "jacobi")


@njit(**KERNEL)
def _energy_rows(P, S_rows, SD_rows, out):
    k = int(P[K])
    n = k + 2
    xs = scalar_offset(n)
    W = np.zeros(xs + N_XSLOTS)
    oM = N_ROWS * n
    for r in range(S_rows.shape[0]):
        for i in range(n):
            W[S * n + i] = S_rows[r, i]
            W[SD * n + i] = SD_rows[r, i]
        assemble(P, W, k)
        T = 0.0
        for i in range(n):
            x = 0.0
            for j in range(n):
                x += W[oM + i * n + j] * SD_rows[r, j]
            T += SD_rows[r, i] * x
        Vr = 0.5 * W[xs + X_C] * SD_rows[r, 1] * SD_rows[r, 1]
        out[r, 0] = 0.5 * T + Vr
        out[r, 1] = W[xs + X_VS]
        out[r, 2] = W[xs + X_VG]
        out[r, 3] = Vr
        out[r, 4] = out[r, 0] + out[r, 1] + out[r, 2] - Vr


def energies(P, s, sdot) -> np.ndarray:
    """(m, 5) array of :data:`ENERGY_NAMES` [J] for m states (rows of s, sdot; (k+2,) or
    (m, k+2)); ``P`` is a model's ``terms`` (all modes dynamic)."""
    S_rows = np.ascontiguousarray(np.atleast_2d(np.asarray(s, dtype=float)))
    SD_rows = np.ascontiguousarray(np.atleast_2d(np.asarray(sdot, dtype=float)))
    out = np.empty((S_rows.shape[0], 5))
    _energy_rows(as_params(P), S_rows, SD_rows, out)
    return out
