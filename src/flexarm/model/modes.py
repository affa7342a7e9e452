"""Clamped-free (cantilever) eigenfunctions, numerically stable for many modes.

Paper eqs (3)-(5). The paper's shape functions are

    Y_i(x, L) = phi_i(x / L) / sqrt(rho L)                                 (eq 4)

with eps_i the roots of the frequency equation

    1 + cos(eps) cosh(eps) = 0.                                             (eq 5)

Normalization (a finding, see ``docs/theory.md``): the bracket printed in eq (4),
``sin - sinh - a_i (cos - cosh)`` with ``a_i = (sin + sinh)/(cos + cosh)``, equals
``a_i * phi_i`` where ``phi_i`` is the unit-norm shape used here; ``a_1 = 1.362``, so the
printed eq (4) is *not* mass-normalized although the paper's tip-mass terms
``4 m_e (-1)^(i+j) / (rho L)`` assume that it is. flexarm uses the normalized form

    phi_i(xi) = cosh(e xi) - cos(e xi) - s_i (sinh(e xi) - sin(e xi)),
    s_i = (cosh e + cos e) / (sinh e + sin e),

for which  int_0^1 phi_i^2 dxi = 1  and  phi_i(1) = 2 (-1)^(i+1).

Stability: the textbook form subtracts numbers of size e^(eps_i) and loses all digits
past about mode 12. Writing cosh - s sinh = (1-s)/2 e^(e xi) + (1+s)/2 e^(-e xi) and
evaluating (1-s) e^(e xi) = e^(-e (1 - xi)) (sin e - cos e - e^(-e)) / (1 - e^(-2e) + 2 e^(-e) sin e)
keeps every exponential decaying, so the shapes are accurate to round-off for any i.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cantilever_roots", "mode_shapes", "paper_eq4_scale"]


def cantilever_roots(n: int) -> np.ndarray:
    """First ``n`` roots eps_i of 1 + cos(eps) cosh(eps) = 0 (eq 5) [-].

    Parameters
    ----------
    n : int
        Number of roots, ``n >= 1``.

    Returns
    -------
    ndarray, shape (n,)
        1.8751040687, 4.6940911330, 7.8547574382, ... ; for large i,
        eps_i -> (i - 1/2) pi.
    """
    n = int(n)
    if n < 1:
        raise ValueError(f"n_modes must be >= 1, got {n}")
    # Newton on the bounded form g = cos(e) + sech(e), from the asymptotic roots (i - 1/2) pi:
    # each root is simple and g' = -sin(e) - sech(e) tanh(e) stays near +-1 there, so the
    # iteration converges quadratically for every i (plain NumPy: no SciPy import at start-up)
    e = (np.arange(1, n + 1) - 0.5) * np.pi
    for _ in range(60):
        x = np.exp(-e)
        sech = 2.0 * x / (1.0 + x * x)  # 1/cosh without overflow
        g = np.cos(e) + sech
        dg = -np.sin(e) - np.tanh(e) * sech
        step = g / dg
        e = e - step
        if np.all(np.abs(step) <= 4 * np.finfo(float).eps * e):
            break
    else:  # pragma: no cover - not reached for n up to 10^5 (tests/test_modes.py)
        raise RuntimeError("cantilever_roots: Newton iteration did not converge")
    return e


def _stable_parts(eps: np.ndarray, xi: np.ndarray):
    """Return the decaying pieces of phi for roots ``eps`` (m,) at points ``xi`` (p,)."""
    e = eps[:, None]
    x = np.asarray(xi, dtype=float)[None, :]
    em = np.exp(-eps)
    denom = 1.0 - em**2 + 2.0 * em * np.sin(eps)          # 2 e^-eps (sinh + sin)
    sigma = (1.0 + em**2 + 2.0 * em * np.cos(eps)) / denom  # (cosh + cos)/(sinh + sin)
    grow = (np.exp(-e * (1.0 - x)) * ((np.sin(eps) - np.cos(eps) - em) / denom)[:, None])  # (1-s)/2 e^(e x)
    decay = 0.5 * (1.0 + sigma)[:, None] * np.exp(-e * x)                                     # (1+s)/2 e^(-e x)
    s = sigma[:, None]
    return e, x, s, grow, decay


def mode_shapes(eps: np.ndarray, xi, derivative: int = 0) -> np.ndarray:
    """Unit-norm cantilever shapes phi_i(xi) or their derivatives d^n phi_i / d xi^n.

    Parameters
    ----------
    eps : array_like, shape (m,)
        Roots of eq (5), from :func:`cantilever_roots`.
    xi : array_like, shape (p,)
        Dimensionless position x / L in [0, 1].
    derivative : {0, 1, 2, 3}
        Order of the derivative with respect to xi (not x).

    Returns
    -------
    ndarray, shape (m, p)
        ``phi[i, j] = d^n phi_i / d xi^n (xi_j)``; multiply by ``L**-n / sqrt(rho L)`` for
        ``d^n Y_i / d x^n`` [kg^-1/2 m^-n].
    """
    eps = np.atleast_1d(np.asarray(eps, dtype=float))
    e, x, s, grow, decay = _stable_parts(eps, xi)
    c, sn = np.cos(e * x), np.sin(e * x)
    if derivative == 0:
        out = grow + decay - c + s * sn
    elif derivative == 1:
        out = e * (grow - decay + sn + s * c)
    elif derivative == 2:
        out = e**2 * (grow + decay + c - s * sn)
    elif derivative == 3:
        out = e**3 * (grow - decay - sn - s * c)
    else:
        raise ValueError(f"derivative must be 0, 1, 2 or 3, got {derivative}")
    return out


def paper_eq4_scale(eps: np.ndarray) -> np.ndarray:
    """Factor a_i = (sin e + sinh e)/(cos e + cosh e) by which the paper's printed eq (4)
    exceeds the unit-norm shape: printed bracket = a_i * phi_i (a_1 = 1.3622) [-]."""
    eps = np.asarray(eps, dtype=float)
    em = np.exp(-eps)
    return (1.0 - em**2 + 2.0 * em * np.sin(eps)) / (1.0 + em**2 + 2.0 * em * np.cos(eps))
