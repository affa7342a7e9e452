"""An independent reference for rotating cantilevers: Rayleigh-Ritz with a polynomial basis.

Basis u_n(xi) = xi^2 P_n(2 xi - 1) (shifted Legendre times xi^2: clamped at xi = 0), so it
shares nothing with flexarm's cantilever eigenfunctions. Energies of a beam clamped at the
rotation axis, spinning at Omega, with a tip mass m_e (no rotary inertia):

    K = int EI u''^2 dx + int T(x) u'^2 dx,  T(x) = rho Omega^2 (L^2 - x^2)/2 + m_e Omega^2 L,
    M = int rho u^2 dx + m_e u(L)^2.

The flapwise frequencies solve K c = omega^2 M c; in-plane (lead-lag) motion adds the
centripetal softening -Omega^2 M, so omega_c^2 = omega_f^2 - Omega^2 exactly.
"""

import numpy as np
from numpy.polynomial import legendre as leg
from scipy.linalg import eigh


def rotating_cantilever_frequencies(L, rho, EI, Omega, tip_mass=0.0, n_basis=16, n_quad=64):
    """Flapwise frequencies [rad/s] of the rotating cantilever, ascending."""
    x, w = leg.leggauss(n_quad)
    xi = 0.5 * (x + 1.0)
    w = 0.5 * w
    z = 2 * xi - 1
    U, dU, ddU = [], [], []
    for n in range(n_basis):
        c = np.zeros(n + 1)
        c[n] = 1.0
        P = leg.legval(z, c)
        dP = 2 * leg.legval(z, leg.legder(c))
        ddP = 4 * leg.legval(z, leg.legder(c, 2))
        U.append(xi**2 * P)
        dU.append(2 * xi * P + xi**2 * dP)
        ddU.append(2 * P + 4 * xi * dP + xi**2 * ddP)
    U, dU, ddU = (np.array(a) for a in (U, dU, ddU))
    tip = np.array([leg.legval(1.0, np.eye(n + 1)[n]) for n in range(n_basis)])  # xi^2 P_n(1) at xi = 1
    T = rho * Omega**2 * L**2 * (1 - xi**2) / 2 + tip_mass * Omega**2 * L
    # x = L xi: d/dx = (1/L) d/dxi, dx = L dxi
    K = EI / L**3 * (ddU * w) @ ddU.T + (dU * (w * T / L)) @ dU.T
    M = rho * L * (U * w) @ U.T + tip_mass * np.outer(tip, tip)
    return np.sqrt(eigh(K, M, eigvals_only=True))
