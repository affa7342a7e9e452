r"""Equations of motion from Lagrange's equations with the paper's energies (eqs 13-46).

State layout (owned by this module, used everywhere)
-----------------------------------------------------
Generalized coordinates ``s = [L, theta, q_1, ..., q_k]`` (index 0 = free length L [m],
1 = hub angle theta [rad], 2.. = modal coordinates q_i [m kg^1/2]) and their rates
``sdot``. The ODE state is ``y = [s, sdot, W]`` with ``W`` the work done by the joint
loads [J] (see :mod:`flexarm.simulate`).

Form of the equations
---------------------
All kinetic energy terms (eqs 14, 20, 40) are quadratic in sdot, and the centrifugal
energy V_r (eqs 25-28) is quadratic in theta_dot. Writing ``Lag = 1/2 sdot^T Mt sdot - V``
with the *effective* mass matrix ``Mt = M - diag(0, c, 0..)``, ``V_r = 1/2 c theta_dot^2``,
Lagrange's equations become

    Mt(L, q) sddot + h(s, sdot) + dV/ds = Q,       Q = (F, T, 0, ..., 0),

with ``h_k = sum_ij (d Mt_ki / d s_j - 1/2 d Mt_ij / d s_k) sdot_i sdot_j`` and
``V = V_s + V_g`` (eqs 22, 24). Every entry of Mt is a power of L times the dimensionless
integrals of :mod:`flexarm.integrals`, so ``h`` is assembled in closed form with O(k^2)
vectorized work and no quadrature. The entries (beta = m_e/(rho L), r = sqrt(rho L),
p_i = phi_i(1), s'_i = phi_i'(1)):

    Mt_LL  = m_b + m_e + (q^T M q + beta (p.q)^2 / 4) / L^2                 (eq 40, L_dot^2)
    Mt_Lth = r (d - 3/2 beta p) . q                                         (eq 40, L_dot th_dot)
    Mt_Lq  = (N q - beta/2 p (p.q)) / L                                     (eq 40, L_dot q_dot)
    Mt_thth = Jh + rho L^3/3 + rho (Lt-L)^3/3 + m_e L^2 + q.q + beta (p.q)^2 - c
    Mt_thq = r L (a + beta p)                                               (eq 40, th_dot q_dot)
    Mt_qq  = I + beta p p^T                                                 (eq 40, q_dot q_dot)
    c = 1/2 q^T S q + 2 beta (s'.q)^2        (tip_stiffening = "paper", eq 41)
    c = 1/2 q^T S q + beta q^T P q           (tip_stiffening = "consistent")
    V_s = 1/2 sum omega_i^2 q_i^2, omega_i^2 = eps_i^4 EI / (rho L^4)       (eqs 22, 41-43)
    V_g = g sin(theta) (rho (L Lt - Lt^2/2) + m_e L)                        (eq 24)

An independent symbolic derivation (``tests/reference/sympy_derive.py``) checks all of it.
"""

from __future__ import annotations

import numpy as np

from .model import Model

__all__ = [
    "mass_matrix",
    "kinetic_mass_matrix",
    "bias_forces",
    "equations",
    "kinetic_energy",
    "strain_energy",
    "gravity_energy",
    "centrifugal_energy",
    "jacobi_integral",
    "tip_deflection",
]


def _pieces(model: Model, s):
    """Shared scalars/vectors for one configuration s = [L, theta, q...]."""
    I = model.integrals
    rho = model.mass_per_length
    L = s[0]
    q = s[2:]
    beta = model.tip_mass / (rho * L)
    r = np.sqrt(rho * L)
    pq = I.tip @ q
    return I, rho, L, q, beta, r, pq


def _tip_c(model: Model, I, beta, q):
    """Tip-mass part of c (V_r,tip = 1/2 c_tip theta_dot^2) and its q-gradient."""
    if model.tip_stiffening == "paper":
        sq = I.tip_slope @ q
        return 2.0 * beta * sq * sq, 4.0 * beta * sq * I.tip_slope
    Pq = I.P @ q
    return beta * (q @ Pq), 2.0 * beta * Pq


def _mass(model: Model, s, centrifugal: bool):
    I, rho, L, q, beta, r, pq = _pieces(model, s)
    k = model.n_modes
    n = k + 2
    M = np.empty((n, n))
    Lt = model.total_length
    me = model.tip_mass
    M[0, 0] = model.beam_mass + me + ((q @ (I.M @ q)) + 0.25 * beta * pq * pq) / L**2
    M[0, 1] = M[1, 0] = r * ((I.d - 1.5 * beta * I.tip) @ q)
    M[0, 2:] = M[2:, 0] = (I.N @ q - 0.5 * beta * pq * I.tip) / L
    Mthth = (model.hub_inertia + rho * L**3 / 3.0 + rho * (Lt - L) ** 3 / 3.0 + me * L * L
             + q @ q + beta * pq * pq)
    if centrifugal:
        ctip, _ = _tip_c(model, I, beta, q)
        Mthth -= 0.5 * (q @ (I.S @ q)) + ctip
    M[1, 1] = Mthth
    M[1, 2:] = M[2:, 1] = r * L * (I.a + beta * I.tip)
    M[2:, 2:] = beta * np.outer(I.tip, I.tip)
    M[2:, 2:] += np.eye(k)
    return M


def mass_matrix(model: Model, s) -> np.ndarray:
    """Effective mass matrix Mt(L, q) of the equations of motion, (k+2, k+2).

    Includes the centrifugal term -d^2 V_r / d theta_dot^2 in the (theta, theta) entry
    (eqs 28, 45). Symmetric positive definite over the valid domain. Units are mixed
    (kg, kg m, kg m^2, ...) as the coordinates are.
    """
    return _mass(model, np.asarray(s, dtype=float), centrifugal=True)


def kinetic_mass_matrix(model: Model, s) -> np.ndarray:
    """Mass matrix of the kinetic energy alone, T = 1/2 sdot^T M sdot (eqs 14, 20, 40)."""
    return _mass(model, np.asarray(s, dtype=float), centrifugal=False)


def bias_forces(model: Model, s, sdot) -> np.ndarray:
    """h(s, sdot) + dV/ds: everything in Lagrange's equations except Mt sddot and Q.

    Returns a (k+2,) array [N, N m, N kg^-1/2 ...] such that Mt sddot + bias = Q.
    """
    s = np.asarray(s, dtype=float)
    sdot = np.asarray(sdot, dtype=float)
    return _bias(model, s, sdot)


def _bias(model: Model, s, sdot):
    I, rho, L, q, beta, r, pq = _pieces(model, s)
    Lt = model.total_length
    me = model.tip_mass
    l, w, v = sdot[0], sdot[1], sdot[2:]
    Mq = I.M @ q
    Sq = I.S @ q
    Nq = I.N @ q
    ctip, grad_ctip = _tip_c(model, I, beta, q)

    # partial derivatives of Mt (see module docstring)
    A_L = -(2.0 * (q @ Mq) + 0.75 * beta * pq * pq) / L**3
    gA = (2.0 * Mq + 0.5 * beta * pq * I.tip) / L**2
    B_L = r / (2.0 * L) * ((I.d + 1.5 * beta * I.tip) @ q)
    gB = r * (I.d - 1.5 * beta * I.tip)
    C_L = (-Nq + beta * pq * I.tip) / L**2
    D_L = rho * L * L - rho * (Lt - L) ** 2 + 2.0 * me * L - (beta * pq * pq - ctip) / L
    gD = 2.0 * q + 2.0 * beta * pq * I.tip - Sq - grad_ctip
    E_L = r * (1.5 * I.a + 0.5 * beta * I.tip)
    pv = I.tip @ v

    out = np.empty(s.size)
    # L row: the (1/L) v^T N v and mass-matrix L-derivative terms cancel exactly (N skew)
    out[0] = 0.5 * A_L * l * l + l * (gA @ v) + w * (gB @ v) - 0.5 * D_L * w * w - w * (E_L @ v)
    out[1] = l * (B_L * l + gB @ v) + w * (D_L * l + gD @ v) + l * (E_L @ v)
    out[2:] = (l * l * (C_L - 0.5 * gA) + l * w * (E_L - gB) + (2.0 * l / L) * (I.N @ v)
               - (beta / L) * l * pv * I.tip - 0.5 * w * w * gD)

    # potential: bending (eqs 22, 43) and rigid-body gravity (eq 24)
    om2 = I.eps**4 * (model.flexural_rigidity / (rho * L**4))
    g = model.gravity
    th = s[1]
    out[0] += -2.0 * (om2 @ (q * q)) / L + g * np.sin(th) * (model.beam_mass + me)
    out[1] += g * np.cos(th) * (rho * (L * Lt - 0.5 * Lt * Lt) + me * L)
    out[2:] += om2 * q
    return out


def equations(model: Model, s, sdot):
    """(Mt, bias): the equations of motion Mt sddot + bias = Q at one state."""
    s = np.asarray(s, dtype=float)
    sdot = np.asarray(sdot, dtype=float)
    return _mass(model, s, True), _bias(model, s, sdot)


class Assembler:
    """Fused, allocation-light assembly of (Mt, bias) for the ODE right-hand side.

    The same equations as :func:`_mass` and :func:`_bias` (tested equal), with the modal
    matrices stacked so that one matrix-vector product per state gives every vector that the
    equations need, and the scalar factors of L precomputed per call. Per-call data only: the
    model is not modified.
    """

    def __init__(self, model: Model):
        I = model.integrals
        k = model.n_modes
        self.k = k
        self.model = model
        paper = model.tip_stiffening == "paper"
        self.paper = paper
        # stacked: rows [M; S; N; P] (4k x k) and vectors [d; p; s'] (3 x k)
        self.mats = np.vstack([I.M, I.S, I.N, I.P])
        self.vecs = np.vstack([I.d, I.tip, I.tip_slope])
        self.a, self.p, self.sl = I.a, I.tip, I.tip_slope
        self.N = I.N
        self.eps4 = I.eps**4
        self.pp = np.outer(I.tip, I.tip)
        self.eye = np.eye(k)
        self.rho = model.mass_per_length
        self.Lt = model.total_length
        self.me = model.tip_mass
        self.Jh = model.hub_inertia
        self.mb = model.beam_mass
        self.EI = model.flexural_rigidity
        self.g = model.gravity
        self.M = np.empty((k + 2, k + 2))
        self.b = np.empty(k + 2)

    def __call__(self, s, sdot):
        """Return (Mt, bias) in preallocated arrays (overwritten by the next call)."""
        k = self.k
        rho, Lt, me = self.rho, self.Lt, self.me
        L, th = s[0], s[1]
        q = s[2:]
        l, w, v = sdot[0], sdot[1], sdot[2:]
        beta = me / (rho * L)
        r = np.sqrt(rho * L)
        mq = self.mats @ q
        Mq, Sq, Nq, Pq = mq[:k], mq[k:2 * k], mq[2 * k:3 * k], mq[3 * k:]
        dq, pq, sq = self.vecs @ q
        qMq, qq, qSq = q @ Mq, q @ q, q @ Sq
        p = self.p
        if self.paper:
            ctip = 2.0 * beta * sq * sq
            grad_ctip = (4.0 * beta * sq) * self.sl
        else:
            ctip = beta * (q @ Pq)
            grad_ctip = (2.0 * beta) * Pq
        L2 = L * L
        M = self.M
        M[0, 0] = self.mb + me + (qMq + 0.25 * beta * pq * pq) / L2
        M[0, 1] = M[1, 0] = r * (dq - 1.5 * beta * pq)
        row = (Nq - (0.5 * beta * pq) * p) / L
        M[0, 2:] = row
        M[2:, 0] = row
        tail = Lt - L
        M[1, 1] = (self.Jh + rho * (L2 * L + tail**3) / 3.0 + me * L2 + qq + beta * pq * pq
                   - 0.5 * qSq - ctip)
        E = (r * L) * (self.a + beta * p)
        M[1, 2:] = E
        M[2:, 1] = E
        M[2:, 2:] = self.eye + beta * self.pp

        A_L = -(2.0 * qMq + 0.75 * beta * pq * pq) / (L2 * L)
        gA = (2.0 * Mq + (0.5 * beta * pq) * p) / L2
        B_L = r / (2.0 * L) * (dq + 1.5 * beta * pq)
        gB = r * (self.vecs[0] - (1.5 * beta) * p)
        C_L = ((beta * pq) * p - Nq) / L2
        D_L = rho * (L2 - tail * tail) + 2.0 * me * L - (beta * pq * pq - ctip) / L
        gD = 2.0 * q + (2.0 * beta * pq) * p - Sq - grad_ctip
        E_L = r * (1.5 * self.a + (0.5 * beta) * p)
        pv = p @ v
        gAv, gBv, ELv, gDv = gA @ v, gB @ v, E_L @ v, gD @ v
        om2 = self.eps4 * (self.EI / (rho * L2 * L2))
        b = self.b
        b[0] = (0.5 * A_L * l * l + l * gAv + w * gBv - 0.5 * D_L * w * w - w * ELv
                - 2.0 * (om2 @ (q * q)) / L + self.g * np.sin(th) * (self.mb + me))
        b[1] = (l * (B_L * l + gBv) + w * (D_L * l + gDv) + l * ELv
                + self.g * np.cos(th) * (rho * (L * Lt - 0.5 * Lt * Lt) + me * L))
        b[2:] = ((l * l) * (C_L - 0.5 * gA) + (l * w) * (E_L - gB) + (2.0 * l / L) * (self.N @ v)
                 - ((beta / L) * l * pv) * p - (0.5 * w * w) * gD + om2 * q)
        return M, b


# ---------------------------------------------------------------------------- energies
def _state_arrays(s, sdot):
    s = np.atleast_2d(np.asarray(s, dtype=float))
    sdot = np.atleast_2d(np.asarray(sdot, dtype=float))
    return s, sdot


def kinetic_energy(model: Model, s, sdot):
    """Total kinetic energy U = U_b + U_e + 1/2 Jh theta_dot^2 [J] (eqs 13-21, 40).

    ``s`` and ``sdot`` may be (k+2,) or (n, k+2) for n states; returns scalar or (n,).
    """
    S, Sd = _state_arrays(s, sdot)
    out = np.array([0.5 * sd @ _mass(model, si, False) @ sd for si, sd in zip(S, Sd)])
    return out if np.ndim(s) > 1 else float(out[0])


def strain_energy(model: Model, s):
    """Bending strain energy V_s = 1/2 sum eps_i^4 EI/(rho L^4) q_i^2 [J] (eqs 22, 41)."""
    S = np.atleast_2d(np.asarray(s, dtype=float))
    L = S[:, 0]
    om2 = model.integrals.eps[None, :] ** 4 * model.flexural_rigidity / (model.mass_per_length * L[:, None] ** 4)
    out = 0.5 * np.sum(om2 * S[:, 2:] ** 2, axis=1)
    return out if np.ndim(s) > 1 else float(out[0])


def gravity_energy(model: Model, s):
    """Rigid-body gravitational energy V_g = g sin(theta)(rho(L Lt - Lt^2/2) + m_e L) [J] (eq 24)."""
    S = np.atleast_2d(np.asarray(s, dtype=float))
    L, th = S[:, 0], S[:, 1]
    Lt = model.total_length
    out = model.gravity * np.sin(th) * (model.mass_per_length * (L * Lt - 0.5 * Lt * Lt) + model.tip_mass * L)
    return out if np.ndim(s) > 1 else float(out[0])


def centrifugal_energy(model: Model, s, sdot):
    """Centrifugal strain energy V_r = 1/2 c(L, q) theta_dot^2 [J] (eqs 25-28, 41)."""
    S, Sd = _state_arrays(s, sdot)
    out = np.empty(len(S))
    for j, (si, sd) in enumerate(zip(S, Sd)):
        I, rho, L, q, beta, r, pq = _pieces(model, si)
        ctip, _ = _tip_c(model, I, beta, q)
        out[j] = 0.5 * (0.5 * (q @ (I.S @ q)) + ctip) * sd[1] ** 2
    return out if np.ndim(s) > 1 else float(out[0])


def jacobi_integral(model: Model, s, sdot):
    """Jacobi integral h = sum sdot dLag/dsdot - Lag = U + V_s + V_g - V_r [J].

    Constant when both joints are force-driven with F = T = 0; otherwise its change
    equals the work of the joint loads (validation-cases V5). Note the minus sign of V_r:
    the centrifugal term depends on theta_dot, so h differs from U + V.
    """
    return (kinetic_energy(model, s, sdot) + strain_energy(model, s) + gravity_energy(model, s)
            - centrifugal_energy(model, s, sdot))


def tip_deflection(model: Model, s):
    """Transverse tip deflection u(L, t) = sum phi_i(1) q_i / sqrt(rho L) in the hub frame [m]."""
    S = np.atleast_2d(np.asarray(s, dtype=float))
    out = (S[:, 2:] @ model.integrals.tip) / np.sqrt(model.mass_per_length * S[:, 0])
    return out if np.ndim(s) > 1 else float(out[0])
