"""Frozen-time linear analysis: natural frequencies about a steady motion.

At a frozen free length L and a constant hub rate Omega (both joints locked on their
prescribed motion), the modal equations linearized about q = 0 read

    M_qq q'' + G q' + K(Omega) q = 0,

with M_qq = I + beta p p^T (eq 40), K = d(bias)/dq and G = d(bias)/dq' of the bias of
:func:`flexarm.dynamics.bias_forces`. The stiffness contains the bending term
eps_i^4 EI/(rho L^4) (eq 43), the centrifugal stiffening of eqs (28)/(41) and the in-plane
centripetal softening -Omega^2 M_qq (the fifth term of eq 46). The derivatives are exact: the
kernel's derivative mode (:mod:`flexarm.physics.jacobian`), so the linear models are those of
the same equations :func:`flexarm.simulate` integrates; the published frequencies in
tests/validation check them independently.
"""

from __future__ import annotations

import numpy as np

from .model import Model

__all__ = ["frozen_frequencies", "linearized_modal_matrices", "exact_cantilever_frequencies", "static_equilibrium",
           "modal_analysis", "ModalAnalysis", "campbell"]


def _steady_state(model: Model, length, angle, angle_rate):
    """(s, sdot) of the steady motion: L frozen, theta at ``angle`` turning at ``angle_rate``, q = 0."""
    k = model.n_modes
    s0 = np.zeros(k + 2)
    s0[0], s0[1] = model.check_length(length), angle
    sd0 = np.zeros(k + 2)
    sd0[1] = angle_rate
    return s0, sd0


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
    from .dynamics import mass_matrix
    from .jacobian import bias_derivatives

    s0, sd0 = _steady_state(model, length, angle, angle_rate)

    M = mass_matrix(model, s0)[2:, 2:]
    _, dbs, dbv = bias_derivatives(model, s0, sd0)
    return M, dbv[2:, 2:], dbs[2:, 2:]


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


def static_equilibrium(model: Model, length: float, angle: float = 0.0, angle_rate: float = 0.0) -> np.ndarray:
    """Modal coordinates q* [m kg^1/2] of the steady deflection at frozen L, theta and a
    constant hub rate (joints locked): K q* = -f with K, f from the bias forces (the modal
    equations are linear in q at fixed joints). With gravity on the deflection (consistent
    model) this is the sag; without any load it is zero."""
    from .dynamics import bias_forces

    s0, sd0 = _steady_state(model, length, angle, angle_rate)
    f = bias_forces(model, s0, sd0)[2:]
    _, _, K = linearized_modal_matrices(model, s0[0], angle_rate, angle)
    return np.linalg.solve(K, -f)


class ModalAnalysis:
    """Frozen-time modes of the full coupled linearized system (see :func:`modal_analysis`).

    Attributes
    ----------
    frequencies : ndarray (m,)
        Damped natural frequencies [rad/s], ascending (rigid-body motion removed).
    damping_ratios : ndarray (m,)
        -Re(lambda)/|lambda| of each mode [-] (zero without damping).
    vectors : ndarray (n, m)
        Complex modal vectors in s = (L, theta, q) coordinates (the displacement part).
    unstable : bool
        Whether any eigenvalue has a positive real part (buckling, divergence).
    """

    def __init__(self, model, length, angle, angle_rate, hub, q_static, eigenvalues, vectors):
        self.model, self.length, self.angle, self.angle_rate, self.hub = model, length, angle, angle_rate, hub
        self.q_static = q_static
        self.eigenvalues = eigenvalues
        lam = eigenvalues
        self.frequencies = np.abs(lam.imag)
        self.damping_ratios = np.where(np.abs(lam) > 0, -lam.real / np.maximum(np.abs(lam), 1e-300), 0.0)
        self.vectors = vectors
        self.unstable = bool(np.any(lam.real > 1e-7 * np.maximum(1.0, np.abs(lam))))

    def shape(self, mode: int, x=None):
        """Real mode shape u(x) of mode ``mode`` (0-based) on the free part, normalized to a
        unit peak [-], at points x [m] (default 101 points on [0, L])."""
        from .model.modes import mode_shapes

        L = self.length
        x = np.linspace(0.0, L, 101) if x is None else np.asarray(x, dtype=float)
        v = self.vectors[:, mode]
        v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))  # rotate to mostly real
        qv = v.real[-self.model.n_modes:]
        u = (qv @ mode_shapes(self.model.integrals.eps, x / L, 0)) / np.sqrt(self.model.mass_per_length * L)
        peak = np.max(np.abs(u))
        return x, u / peak if peak > 0 else u


def modal_analysis(model: Model, length: float, angle_rate: float = 0.0, angle: float = 0.0,
                   hub: str = "locked") -> ModalAnalysis:
    """Natural frequencies and mode shapes of the full coupled system linearized about a
    steady motion: free length L locked, hub at angle theta turning at constant rate Omega,
    the beam in its static equilibrium q* (the sag, with gravity in the consistent model).

    Parameters
    ----------
    model : Model
    length : float
        Frozen free length L [m].
    angle_rate : float
        Hub rate Omega [rad/s].
    angle : float
        Hub angle theta [rad] (matters with gravity).
    hub : {"locked", "free"}
        ``"locked"``: theta follows its steady motion (a prescribed joint). ``"free"``: the hub
        is a degree of freedom loaded by the constant torque that holds the steady motion, so
        the hub inertia Jh and the coupling of hub and beam change the frequencies (a hub
        with Jh -> infinity gives the locked values).

    Linearization: the exact Jacobian of the right-hand side that :func:`flexarm.simulate`
    integrates (:meth:`flexarm.integrate.Problem.jacobian`); the rigid-body hub rotation (a
    zero eigenvalue pair when the hub is free) is removed.
    """
    from . import drives
    from .dynamics import bias_forces
    from .integrate.problem import Problem, initial_state

    if hub not in ("locked", "free"):
        raise ValueError(f"hub must be 'locked' or 'free', got {hub!r}")
    L = model.check_length(length)
    k = model.n_modes
    qs = static_equilibrium(model, L, angle, angle_rate)
    L_drive = drives.Constant(L)
    if hub == "locked":
        th_drive = drives.ConstantRate(angle, angle_rate)
        ss = Problem(model, L_drive, th_drive)
        y0 = initial_state(model, L_drive, th_drive, q0=qs)
        dof = np.r_[2:k + 2]
    else:
        s0 = np.r_[L, angle, qs]
        sd0 = np.zeros(k + 2)
        sd0[1] = angle_rate
        T_hold = float(bias_forces(model, s0, sd0)[1])
        th_drive = drives.Free(angle, angle_rate, T_hold)
        ss = Problem(model, L_drive, th_drive)
        y0 = initial_state(model, L_drive, th_drive, q0=qs)
        dof = np.r_[1:k + 2]
    n = k + 2
    idx = np.r_[dof, n + dof]  # positions and rates of the degrees of freedom
    # frozen time t = 0: the steady motion's angle drifts but only gravity depends on it
    A = ss.jacobian(0.0, y0)[np.ix_(idx, idx)]
    lam, vec = np.linalg.eig(A)
    # one eigenvalue per oscillatory pair (Im > 0) plus real unstable roots; drop the
    # rigid-body rotation of a free hub (|lambda| ~ 0)
    oscillatory = lam.imag > 0
    divergent = (lam.imag == 0) & (lam.real > 0)
    keep = (oscillatory | divergent) & (np.abs(lam) > 1e-5 * max(1.0, np.abs(lam).max()))
    lam, vec = lam[keep], vec[:, keep]
    order = np.argsort(np.abs(lam.imag) + 1e-9 * np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    nd = dof.size
    full = np.zeros((n, lam.size), dtype=complex)
    full[dof] = vec[:nd]
    return ModalAnalysis(model, L, angle, angle_rate, hub, qs, lam, full)


def campbell(model: Model, lengths, rates, length: float, rate: float, angle: float = 0.0, hub: str = "locked"):
    """Frequencies [rad/s] against the free length (at hub rate ``rate``) and against the hub
    rate (at free length ``length``): ``(f_vs_length (nL, k), f_vs_rate (nW, k))``; NaN marks
    an unstable mode."""
    k = model.n_modes

    def row(L, W):
        ma = modal_analysis(model, L, W, angle, hub)
        out = np.full(k, np.nan)
        f = ma.frequencies[ma.frequencies > 0][:k] if not ma.unstable else ma.frequencies[:k]
        out[: f.size] = f
        if ma.unstable:
            out[0] = np.nan
        return out

    fL = np.array([row(L, rate) for L in lengths])
    fW = np.array([row(length, W) for W in rates])
    return fL, fW
