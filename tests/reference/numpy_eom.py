"""An independent NumPy implementation of the equations of motion (test oracle only).

This is the vectorized NumPy assembly of Mt and the bias (eqs 40-46 with the consistent
variant's terms, gravity and damping) that flexarm shipped before the equations were written
once in ``flexarm.physics.eom``. It lives under ``tests/`` as a second, differently structured
implementation (stacked matrix-vector products instead of scalar loops) that the compiled
kernel is checked against at random states; it is never imported by ``src/``.
Its form and notation are documented in docs/theory.md.
"""

from __future__ import annotations

import numpy as np


class Assembler:
    """Assembly of the equations of motion Mt(s) sddot + bias(s, sdot) = Q for one model.

    The modal matrices are stacked so that one matrix-vector product per state gives every
    vector the equations need; all L-dependence is explicit powers of L. Calls return
    preallocated arrays (overwritten by the next call): copy them to keep them. Per-call data
    only; the model is never modified.
    """

    def __init__(self, model):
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
