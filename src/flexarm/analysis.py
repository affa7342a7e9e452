"""Frozen-time linear analysis: natural frequencies about a steady motion.

At a frozen free length L and a constant hub rate Omega (both joints locked on their
prescribed motion), the modal equations linearized about q = 0 read

    M_qq q'' + G q' + K(Omega) q = 0,

with M_qq = I + beta p p^T (eq 40), K = d(bias)/dq and G = d(bias)/dq' from
:func:`flexarm.dynamics.bias_forces`. The stiffness contains the bending term
eps_i^4 EI/(rho L^4) (eq 43), the centrifugal stiffening of eqs (28)/(41) and the in-plane
centripetal softening -Omega^2 M_qq (the fifth term of eq 46). The derivatives are taken
by central differences of the full nonlinear bias, so this is an independent check of the
stiffness terms rather than a second copy of them.
"""

from __future__ import annotations

import numpy as np

from .dynamics import Assembler
from .model import Model

__all__ = ["frozen_frequencies", "linearized_modal_matrices", "exact_cantilever_frequencies"]


def linearized_modal_matrices(model: Model, length: float, angle_rate: float = 0.0, angle: float = 0.0):
    """(M, G, K) of the modal equations linearized about q = 0, q' = 0 at fixed L, theta' = Omega.

    Parameters
    ----------
    model : Model
    length : float
        Frozen free length L [m], 0 < L < Lt.
    angle_rate : float
        Constant hub rate Omega [rad/s].
    angle : float
        Hub angle theta [rad] (matters only with gravity; rigid-body gravity does not load q).
    """
    L = model.check_length(length)
    k = model.n_modes
    s0 = np.zeros(k + 2)
    s0[0], s0[1] = L, angle
    sd0 = np.zeros(k + 2)
    sd0[1] = angle_rate
    asm = Assembler(model)
    _bias = lambda m, s, sd: asm(s, sd)[1].copy()  # noqa: E731
    M = asm(s0, sd0)[0][2:, 2:].copy()
    K = np.empty((k, k))
    G = np.empty((k, k))
    scale = np.sqrt(model.mass_per_length * L) * L * 1e-6  # q giving ~1e-6 L tip deflection
    for j in range(k):
        e = np.zeros(k + 2)
        e[2 + j] = scale
        K[:, j] = (_bias(model, s0 + e, sd0)[2:] - _bias(model, s0 - e, sd0)[2:]) / (2 * scale)
        hv = 1e-6 * max(1.0, abs(angle_rate) * L)
        e[2 + j] = hv
        G[:, j] = (_bias(model, s0, sd0 + e)[2:] - _bias(model, s0, sd0 - e)[2:]) / (2 * hv)
    return M, G, K


def frozen_frequencies(model: Model, length: float, angle_rate: float = 0.0, angle: float = 0.0) -> np.ndarray:
    """Natural frequencies [rad/s] of the modal equations at frozen L and constant hub rate.

    Both joints locked on their motion (L constant, theta' = Omega constant). Returns the
    k frequencies in increasing order; an unstable (buckled) mode gives NaN.
    """
    M, G, K = linearized_modal_matrices(model, length, angle_rate, angle)
    k = model.n_modes
    Minv_K = np.linalg.solve(M, K)
    Minv_G = np.linalg.solve(M, G)
    A = np.block([[np.zeros((k, k)), np.eye(k)], [-Minv_K, -Minv_G]])
    lam = np.linalg.eigvals(A)
    im = np.sort(np.abs(lam.imag))[::2] if np.allclose(lam.real, 0, atol=1e-6 * np.abs(lam).max()) else None
    if im is None:
        # fall back to the conservative part: generalized symmetric eigenproblem
        w2 = np.linalg.eigvals(Minv_K).real
        w2.sort()
        return np.where(w2 > 0, np.sqrt(np.abs(w2)), np.nan)
    return im


def exact_cantilever_frequencies(model: Model, length: float) -> np.ndarray:
    """Exact clamped-free frequencies [rad/s] at rest, with the model's tip mass.

    Roots beta_i of 1 + cos b cosh b + mu b (cos b sinh b - sin b cosh b) = 0,
    mu = m_e/(rho L) (Laura, Pombo & Susemihl, JSV 37(2), 1974; mu = 0 gives eq 5), and
    omega_i = beta_i^2 sqrt(EI/(rho L^4)). Root i lies in ((i - 5/4) pi, eps_i].
    """
    from scipy.optimize import brentq

    L = model.check_length(length)
    eps = model.integrals.eps
    mu = model.tip_mass / (model.mass_per_length * L)
    scale = np.sqrt(model.flexural_rigidity / (model.mass_per_length * L**4))
    if mu == 0.0:
        return eps**2 * scale

    def f(b):  # the frequency equation divided by cosh b (bounded)
        return 1.0 / np.cosh(b) + np.cos(b) + mu * b * (np.cos(b) * np.tanh(b) - np.sin(b))

    roots = []
    for i, e in enumerate(eps, start=1):
        lo = max(1e-9, (i - 1.25) * np.pi + 1e-9)
        roots.append(brentq(f, lo, e + 1e-12, xtol=1e-14))
    return np.array(roots) ** 2 * scale
