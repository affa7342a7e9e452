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

Consistent second-order model (``variant = "consistent"``, docs/theory.md)
-------------------------------------------------------------------------
Material points sit at (x + w, u) with the foreshortening w(x) = -1/2 int_0^x u'^2. Keeping
the energies to second order in q, the centrifugal terms above come out of the kinetic
energy (theta_dot^2 x w, with the tip's c = beta q^T P q), and three effects are added
(H = int (1 - xi) phi' phi'^T, Hb = H + beta P, H2 = H + 2 beta P):

    Mt_LL += q^T H2 q / L^2,   Mt_Lq += -Hb q / L            (axial inertia: L_ddot stiffens)
    V     += -g sin(theta) q^T Hb q / (2L)                   (gravity's axial load)
    V     += g cos(theta) r (c + beta p) . q                 (gravity's transverse load: sag)

Each effect (centrifugal stiffening, centripetal softening -- the theta_dot^2 u^2 terms --,
axial inertia, gravity axial, gravity transverse) is a model switch. Damping: a modal force
-diag(2 zeta_i omega_i + beta_K omega_i^2) qdot on the modal equations.

Independent symbolic derivations (``tests/reference/sympy_derive.py`` for the paper's model,
``sympy_derive_consistent.py`` for the consistent one) check all of it.
"""

from __future__ import annotations

import numpy as np

from .model import Model

__all__ = [
    "Assembler",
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



class Assembler:
    """Assembly of the equations of motion Mt(s) sddot + bias(s, sdot) = Q for one model.

    The modal matrices are stacked so that one matrix-vector product per state gives every
    vector the equations need; all L-dependence is explicit powers of L. Calls return
    preallocated arrays (overwritten by the next call): copy them to keep them. Per-call data
    only; the model is never modified.
    """

    def __init__(self, model: Model):
        I = model.integrals
        k = model.n_modes
        self.k = k
        self.model = model
        e = model.effects
        self.paper_tip = model.tip_stiffening == "paper"
        self.cf = 1.0 if e["centrifugal_stiffening"] else 0.0
        self.cp = 1.0 if e["centripetal_softening"] else 0.0
        self.ax = 1.0 if e["axial_inertia"] else 0.0
        self.ga = 1.0 if e["gravity_axial"] else 0.0
        self.gt = 1.0 if e["gravity_transverse"] else 0.0
        self.mats = np.vstack([I.M, I.S, I.N, I.P, I.H])
        self.vecs = np.vstack([I.d, I.tip, I.tip_slope, I.c])
        self.a, self.p, self.sl, self.c = I.a, I.tip, I.tip_slope, I.c
        self.N, self.H, self.P = I.N, I.H, I.P
        self.eps2 = I.eps**2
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
        self.zeta = np.asarray(model.modal_damping, dtype=float)
        self.beta_k = model.stiffness_damping
        self.damped = bool(np.any(self.zeta) or self.beta_k)
        self.M = np.empty((k + 2, k + 2))
        self.b = np.empty(k + 2)

    # -------------------------------------------------------------- shared pieces
    def _common(self, s):
        k = self.k
        L = s[0]
        q = s[2:]
        mq = self.mats @ q
        Mq, Sq, Nq, Pq, Hq = mq[:k], mq[k:2 * k], mq[2 * k:3 * k], mq[3 * k:4 * k], mq[4 * k:]
        dq, pq, sq, cq = self.vecs @ q
        beta = self.me / (self.rho * L)
        if self.paper_tip:
            ctip = 2.0 * beta * sq * sq
            grad_ctip = (4.0 * beta * sq) * self.sl
        else:
            ctip = beta * (q @ Pq)
            grad_ctip = (2.0 * beta) * Pq
        return L, q, Mq, Sq, Nq, Pq, Hq, dq, pq, cq, beta, ctip, grad_ctip

    def centrifugal_coefficient(self, s):
        """c(L, q) with V_r = 1/2 c theta_dot^2 (eqs 28, 41) [kg m^2]."""
        L, q, Mq, Sq, Nq, Pq, Hq, dq, pq, cq, beta, ctip, _ = self._common(s)
        return self.cf * (0.5 * (q @ Sq) + ctip)

    def potential(self, s):
        """(V_s, V_g) [J]: bending (eq 22) and gravity (eq 24, plus the consistent terms)."""
        L, q, Mq, Sq, Nq, Pq, Hq, dq, pq, cq, beta, ctip, _ = self._common(s)
        rho, Lt, g, th = self.rho, self.Lt, self.g, s[1]
        Vs = 0.5 * (self.eps4 @ (q * q)) * self.EI / (rho * L**4)
        Vg = g * np.sin(th) * (rho * (L * Lt - 0.5 * Lt * Lt) + self.me * L)
        if g:
            r = np.sqrt(rho * L)
            Vg += self.gt * g * np.cos(th) * r * (cq + beta * pq)
            Vg -= self.ga * g * np.sin(th) / (2.0 * L) * ((q @ Hq) + beta * (q @ Pq))
        return float(Vs), float(Vg)

    def __call__(self, s, sdot):
        """Return (Mt, bias) at one state (preallocated arrays, see class doc)."""
        rho, Lt, me = self.rho, self.Lt, self.me
        L, q, Mq, Sq, Nq, Pq, Hq, dq, pq, cq, beta, ctip, grad_ctip = self._common(s)
        th = s[1]
        l, w, v = sdot[0], sdot[1], sdot[2:]
        r = np.sqrt(rho * L)
        p = self.p
        cf, cp, ax = self.cf, self.cp, self.ax
        qMq, qq, qSq, qHq, qPq = q @ Mq, q @ q, q @ Sq, q @ Hq, q @ Pq
        L2 = L * L
        tail = Lt - L
        M = self.M
        M[0, 0] = self.mb + me + (qMq + 0.25 * beta * pq * pq + ax * (qHq + 2.0 * beta * qPq)) / L2
        M[0, 1] = M[1, 0] = r * (dq - 1.5 * beta * pq)
        row = (Nq - (0.5 * beta * pq) * p - ax * (Hq + beta * Pq)) / L
        M[0, 2:] = row
        M[2:, 0] = row
        M[1, 1] = (self.Jh + rho * (L2 * L + tail**3) / 3.0 + me * L2 + cp * (qq + beta * pq * pq)
                   - cf * (0.5 * qSq + ctip))
        E = (r * L) * (self.a + beta * p)
        M[1, 2:] = E
        M[2:, 1] = E
        M[2:, 2:] = self.eye + beta * self.pp

        # partial derivatives of Mt with respect to L and q (module docstring)
        A_L = -(2.0 * qMq + 0.75 * beta * pq * pq + ax * (2.0 * qHq + 6.0 * beta * qPq)) / (L2 * L)
        gA = (2.0 * Mq + (0.5 * beta * pq) * p + ax * (2.0 * Hq + (4.0 * beta) * Pq)) / L2
        B_L = r / (2.0 * L) * (dq + 1.5 * beta * pq)
        gB = r * (self.vecs[0] - (1.5 * beta) * p)
        C_L = ((beta * pq) * p - Nq + ax * (Hq + (2.0 * beta) * Pq)) / L2
        D_L = rho * (L2 - tail * tail) + 2.0 * me * L - (cp * beta * pq * pq - cf * ctip) / L
        gD = cp * (2.0 * q + (2.0 * beta * pq) * p) - cf * (Sq + grad_ctip)
        E_L = r * (1.5 * self.a + (0.5 * beta) * p)
        pv = p @ v
        gAv, gBv, ELv, gDv = gA @ v, gB @ v, E_L @ v, gD @ v
        om2 = self.eps4 * (self.EI / (rho * L2 * L2))
        b = self.b
        # L row: the (1/L) v^T N v and dMt_qq/dL terms cancel (N skew); Hb does not
        b[0] = (0.5 * A_L * l * l + l * gAv + w * gBv - 0.5 * D_L * w * w - w * ELv
                - ax * ((v @ (self.H @ v)) + beta * (v @ (self.P @ v))) / L
                - 2.0 * (om2 @ (q * q)) / L)
        b[1] = l * (B_L * l + gBv) + w * (D_L * l + gDv) + l * ELv
        b[2:] = ((l * l) * (C_L - 0.5 * gA) + (l * w) * (E_L - gB) + (2.0 * l / L) * (self.N @ v)
                 - ((beta / L) * l * pv) * p - (0.5 * w * w) * gD + om2 * q)
        g = self.g
        if g:
            sn, cs = np.sin(th), np.cos(th)
            b[0] += g * sn * (self.mb + me)
            b[1] += g * cs * (rho * (L * Lt - 0.5 * Lt * Lt) + me * L)
            if self.gt:
                t_vec = self.c + beta * p
                b[0] += g * cs * (r / (2.0 * L)) * (cq - beta * pq)
                b[1] -= g * sn * r * (cq + beta * pq)
                b[2:] += (g * cs * r) * t_vec
            if self.ga:
                b[0] += g * sn / (2.0 * L2) * (qHq + 2.0 * beta * qPq)
                b[1] -= g * cs / (2.0 * L) * (qHq + beta * qPq)
                b[2:] -= (g * sn / L) * (Hq + beta * Pq)
        if self.damped:
            b[2:] += self.damping_coefficients(L) * v
        return M, b

    def damping_coefficients(self, L):
        """Modal damping c_i = 2 zeta_i omega_i + beta_K omega_i^2 [1/s] at free length L."""
        om = self.eps2 * np.sqrt(self.EI / (self.rho * L**4))
        return 2.0 * self.zeta * om + self.beta_k * om * om

    def dissipation(self, s, sdot):
        """Power dissipated by the modal damping, sum c_i qdot_i^2 [W]."""
        if not self.damped:
            return 0.0
        v = sdot[2:]
        return float(self.damping_coefficients(s[0]) @ (v * v))


def _assembler(model: Model) -> Assembler:
    cache = model._cache
    asm = cache.get("assembler")
    if asm is None:
        asm = cache["assembler"] = Assembler(model)
    return asm


def mass_matrix(model: Model, s) -> np.ndarray:
    """Effective mass matrix Mt(L, q) of the equations of motion, (k+2, k+2).

    Includes the centrifugal term -d^2 V_r / d theta_dot^2 in the (theta, theta) entry
    (eqs 28, 45). Symmetric positive definite over the valid domain. Units are mixed
    (kg, kg m, kg m^2, ...) as the coordinates are.
    """
    s = np.asarray(s, dtype=float)
    return _assembler(model)(s, np.zeros_like(s))[0].copy()


def kinetic_mass_matrix(model: Model, s) -> np.ndarray:
    """Mass matrix of the kinetic energy without the centrifugal term: Mt + c e_theta e_theta^T
    (for the paper's model exactly T = 1/2 sdot^T M sdot of eqs 14, 20, 40)."""
    s = np.asarray(s, dtype=float)
    asm = _assembler(model)
    M = asm(s, np.zeros_like(s))[0].copy()
    M[1, 1] += asm.centrifugal_coefficient(s)
    return M


def bias_forces(model: Model, s, sdot) -> np.ndarray:
    """h(s, sdot) + dV/ds (+ damping): everything in Lagrange's equations except Mt sddot and Q.

    Returns a (k+2,) array [N, N m, N kg^-1/2 ...] such that Mt sddot + bias = Q.
    """
    return _assembler(model)(np.asarray(s, dtype=float), np.asarray(sdot, dtype=float))[1].copy()


def equations(model: Model, s, sdot):
    """(Mt, bias): the equations of motion Mt sddot + bias = Q at one state (copies)."""
    M, b = _assembler(model)(np.asarray(s, dtype=float), np.asarray(sdot, dtype=float))
    return M.copy(), b.copy()


# ---------------------------------------------------------------------------- energies
def _rows(s, sdot=None):
    S = np.atleast_2d(np.asarray(s, dtype=float))
    if sdot is None:
        return S, None
    return S, np.atleast_2d(np.asarray(sdot, dtype=float))


def _scalar_or_array(out, s):
    return out if np.ndim(s) > 1 else float(out[0])


def kinetic_energy(model: Model, s, sdot):
    """Kinetic energy U [J] (eqs 13-21, 40), without the centrifugal term c theta_dot^2/2.

    ``s`` and ``sdot`` may be (k+2,) or (n, k+2) for n states; returns scalar or (n,). For the
    consistent model U also holds the axial-inertia terms of the foreshortening; its
    centrifugal term -V_r is reported by :func:`centrifugal_energy`.
    """
    S, Sd = _rows(s, sdot)
    asm = _assembler(model)
    z = np.zeros(S.shape[1])
    out = np.empty(len(S))
    for j, (si, sd) in enumerate(zip(S, Sd)):
        M = asm(si, z)[0]
        out[j] = 0.5 * (sd @ M @ sd) + 0.5 * asm.centrifugal_coefficient(si) * sd[1] ** 2
    return _scalar_or_array(out, s)


def strain_energy(model: Model, s):
    """Bending strain energy V_s = 1/2 sum eps_i^4 EI/(rho L^4) q_i^2 [J] (eqs 22, 41)."""
    S, _ = _rows(s)
    asm = _assembler(model)
    return _scalar_or_array(np.array([asm.potential(si)[0] for si in S]), s)


def gravity_energy(model: Model, s):
    """Gravitational energy [J]: rigid body (eq 24), plus, in the consistent model, gravity on
    the deflection (transverse) and on the foreshortening (axial)."""
    S, _ = _rows(s)
    asm = _assembler(model)
    return _scalar_or_array(np.array([asm.potential(si)[1] for si in S]), s)


def centrifugal_energy(model: Model, s, sdot):
    """Centrifugal energy V_r = 1/2 c(L, q) theta_dot^2 [J] (eqs 25-28, 41)."""
    S, Sd = _rows(s, sdot)
    asm = _assembler(model)
    out = np.array([0.5 * asm.centrifugal_coefficient(si) * sd[1] ** 2 for si, sd in zip(S, Sd)])
    return _scalar_or_array(out, s)


def jacobi_integral(model: Model, s, sdot):
    """Jacobi integral h = sum sdot dLag/dsdot - Lag = U + V_s + V_g - V_r [J].

    Constant when both joints are force-driven with F = T = 0 and no damping; otherwise its
    change equals the work of the joint loads minus the dissipated energy (validation-cases
    V5). Note the minus sign of V_r: the centrifugal term depends on theta_dot, so h differs
    from U + V.
    """
    return (kinetic_energy(model, s, sdot) + strain_energy(model, s) + gravity_energy(model, s)
            - centrifugal_energy(model, s, sdot))


def tip_deflection(model: Model, s):
    """Transverse tip deflection u(L, t) = sum phi_i(1) q_i / sqrt(rho L) in the hub frame [m]."""
    S = np.atleast_2d(np.asarray(s, dtype=float))
    out = (S[:, 2:] @ model.integrals.tip) / np.sqrt(model.mass_per_length * S[:, 0])
    return out if np.ndim(s) > 1 else float(out[0])
