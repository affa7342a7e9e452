"""The printed eqs 45 and 46 of AK96 as switches on the implemented equations (test only).

``PrintedAssembler(model, **flags)`` is :class:`numpy_eom.Assembler` (the implemented
equations, the Lagrange equations of the energies 13-29 / 40-41, checked against
``sympy_derive.py``) with, for every flag set, one term replaced by its printed form as read
in docs/theory.md ("The printed eqs 45 and 46, term by term"). With no flag set it is the
unswitched assembler. Nothing in ``src/`` imports this module; it exists only to measure
what each printed difference would do (``docs/scripts/printed_terms_effect.py``) and to test
that no switch is a no-op (``tests/test_printed_terms.py``).

Notation (as in ``flexarm.dynamics``): beta = m_e/(rho L), r = sqrt(rho L), p_i = phi_i(1) =
2(-1)^(i+1), s'_i = phi_i'(1), so the paper's (-1)^(i+j) = p_i p_j / 4, (-1)^(i+1) = p_i / 2,
and its Q_ij = rho L^4 Y_i'(L) Y_j'(L) = L s'_i s'_j (eq 32). l = L_dot, w = theta_dot,
v = q_dot. Every flag adds (printed - implemented) to the theta row (index 1, eq 45) or to
the modal rows (indices 2.., eq 46) of Mt or of the bias; Mt sddot + bias = Q as before.

Eq 45 (theta row) flags
-----------------------
eq45_thdd_S         theta_ddot coefficient: printed -S_ij q_i q_j, implemented -S_ij/2 q_i q_j
eq45_thdd_tip       theta_ddot coefficient: printed -m_e Q_ij/(rho L^2) q_i q_j, implemented -2 m_e Q_ij/(rho L^2)
eq45_thd_qd_tip     theta_dot q_dot term: printed -theta_dot 2 m_e Q_ij/(rho L^2) qdot_i q_j, implemented 4 m_e
eq45_ld_thd_tip     L_dot theta_dot term: printed +m_e Q_ij/(rho L^3) q_i q_j, implemented 2 m_e
eq45_ld2_tip        L_dot^2 term: printed +2 m_e (-1)^(i+1)/(L sqrt(rho L)) q_i, implemented 3/2
eq45_ld_qd_tip      L_dot q_dot term: printed -3 m_e (-1)^(i+1)/sqrt(rho L) qdot_i, implemented -2

Eq 46 (modal rows) flags
------------------------
Best reading of the garbled fourth term: -(L_dot^2/L^2) sum_j (N_rj - 2 m_e (-1)^(r+j)/(rho L)) q_j
(an L_dot^2 term, its q_j printed/extracted with a stray dot), with no L_dot q_dot term:

eq46_ld2            L_dot^2 term in the printed form; implemented -(L_dot^2/L^2) sum_j (N_rj + M_rj
                    - 3 m_e (-1)^(r+j)/(rho L)) q_j (adds +(L_dot^2/L^2) sum_j (M_rj - beta (-1)^(r+j)) q_j)
eq46_no_ld_qd       L_dot q_dot term (2 L_dot/L) sum_j (N_rj - 2 m_e (-1)^(r+j)/(rho L)) qdot_j missing

Alternative reading (the fourth term is the L_dot q_dot term, printed with a minus sign):

eq46_ld_qd_sign     L_dot q_dot term with the opposite sign
eq46_no_ld2         the whole L_dot^2 term missing

Readable in either reading:

eq46_ld_thd_tip_sign  L_dot theta_dot term: printed sqrt(rho L)(2a_r - b_r + c_r - 4 m_e (-1)^(r+1)/(rho L)),
                      implemented + 4 m_e (-1)^(r+1)/(rho L)

The tip-stiffening flags (eq45_thdd_tip, eq45_thd_qd_tip, eq45_ld_thd_tip) use the paper's
tip term (tip_stiffening = "paper", c_tip = 2 beta (s'.q)^2) whatever the model's option.
Damping, gravity and the consistent variant's terms are untouched by every flag.
"""

from __future__ import annotations

import numpy as np

from numpy_eom import Assembler

__all__ = ["PrintedAssembler", "FLAGS", "EQ45_FLAGS", "EQ46_FLAGS", "READING_B", "READING_A"]

EQ45_FLAGS = ("eq45_thdd_S", "eq45_thdd_tip", "eq45_thd_qd_tip", "eq45_ld_thd_tip", "eq45_ld2_tip",
              "eq45_ld_qd_tip")
EQ46_FLAGS = ("eq46_ld2", "eq46_no_ld_qd", "eq46_ld_qd_sign", "eq46_no_ld2", "eq46_ld_thd_tip_sign")
FLAGS = EQ45_FLAGS + EQ46_FLAGS
#: every printed difference of eq 46 under the best reading, and under the alternative one
READING_B = ("eq46_ld2", "eq46_no_ld_qd", "eq46_ld_thd_tip_sign")
READING_A = ("eq46_ld_qd_sign", "eq46_no_ld2", "eq46_ld_thd_tip_sign")


class PrintedAssembler(Assembler):
    """:class:`numpy_eom.Assembler` with printed terms of eqs 45-46 switched in (see module doc).

    ``PrintedAssembler(model, eq46_no_ld_qd=True)``; unknown flags raise. Returns the same
    preallocated arrays as the base class (copy them to keep them).
    """

    def __init__(self, model, **flags):
        super().__init__(model)
        unknown = set(flags) - set(FLAGS)
        if unknown:
            raise ValueError(f"unknown flags {sorted(unknown)}; known: {FLAGS}")
        self.flags = {f: bool(flags.get(f, False)) for f in FLAGS}
        if self.flags["eq46_ld2"] and self.flags["eq46_no_ld2"]:
            raise ValueError("eq46_ld2 and eq46_no_ld2 are two readings of one term: set at most one")
        if self.flags["eq46_no_ld_qd"] and self.flags["eq46_ld_qd_sign"]:
            raise ValueError("eq46_no_ld_qd and eq46_ld_qd_sign are two readings of one term: set at most one")
        I = model.integrals
        self.Mmat = I.M

    def __call__(self, s, sdot):
        M, b = super().__call__(s, sdot)
        f = self.flags
        if not any(f.values()):
            return M, b
        L = s[0]
        q = s[2:]
        l, w, v = sdot[0], sdot[1], sdot[2:]
        beta = self.me / (self.rho * L)
        r = np.sqrt(self.rho * L)
        p, sl = self.p, self.sl
        pq, pv = p @ q, p @ v
        sq, sv = sl @ q, sl @ v
        cf = self.cf
        # ---------------------------------------------------------------- eq 45 (theta row)
        if f["eq45_thdd_S"]:            # -S_ij instead of -S_ij/2
            M[1, 1] -= cf * 0.5 * (q @ (self.mats[self.k:2 * self.k] @ q))
        if f["eq45_thdd_tip"]:          # -m_e Q/(rho L^2) = -beta (s'.q)^2 instead of -2 beta (s'.q)^2
            M[1, 1] += cf * beta * sq * sq
        if f["eq45_thd_qd_tip"]:        # -w 2 beta (s'.v)(s'.q) instead of -w 4 beta (s'.v)(s'.q)
            b[1] += cf * 2.0 * beta * w * sv * sq
        if f["eq45_ld_thd_tip"]:        # +l w beta (s'.q)^2 / L instead of 2 beta (s'.q)^2 / L
            b[1] -= cf * beta * l * w * sq * sq / L
        if f["eq45_ld2_tip"]:           # l^2 * 2 m_e(-1)^(i+1)/(L r) q_i instead of 3/2: + l^2 r beta (p.q)/(4L)
            b[1] += l * l * r * beta * pq / (4.0 * L)
        if f["eq45_ld_qd_tip"]:         # -3 m_e(-1)^(i+1)/r instead of -2: - l r beta (p.v)/2
            b[1] -= 0.5 * l * r * beta * pv
        # ---------------------------------------------------------------- eq 46 (modal rows)
        bq = b[2:]
        if f["eq46_ld2"]:               # -(l/L)^2 (N - beta pp^T/2) q instead of -(l/L)^2 (N + M - 3 beta pp^T/4) q
            bq += (l * l / (L * L)) * (self.Mmat @ q - 0.25 * beta * pq * p)
        if f["eq46_no_ld2"]:            # whole (paper part of the) L_dot^2 term removed
            bq += (l * l / (L * L)) * (self.N @ q + self.Mmat @ q - 0.75 * beta * pq * p)
        ld_qd = (2.0 * l / L) * (self.N @ v) - ((beta / L) * l * pv) * p
        if f["eq46_no_ld_qd"]:
            bq -= ld_qd
        if f["eq46_ld_qd_sign"]:
            bq -= 2.0 * ld_qd
        if f["eq46_ld_thd_tip_sign"]:   # r l w (... - 2 beta p) instead of (... + 2 beta p)
            bq -= (4.0 * r * beta * l * w) * p
        return M, b
