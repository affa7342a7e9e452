r"""Analytic Jacobian of the plain path's ODE right-hand side, for SciPy's implicit methods.

:func:`rhs_jacobian` returns d(``_System.rhs``)/dy for the ODE state ``y = [s, sdot, W, D]``
of :mod:`flexarm.simulate` (s = [L, theta, q_1..q_k] in m, rad, m kg^1/2; W, D in J), to be
passed as ``jac=`` to ``Radau``, ``BDF`` or ``LSODA``.

Method
------
The equations of motion (:mod:`flexarm.dynamics`; AK96 eqs 13-46, docs/theory.md) are

    Mt(L, q) sddot + b(s, sdot) = Q,   b = h(s, sdot) + dV/ds + C(L) qdot,
    h_k = sum_ij (dMt_ki/ds_j - 1/2 dMt_ij/ds_k) sdot_i sdot_j.

Every entry of Mt (eq 40, the centrifugal coefficient c of eqs 28/41 in Mt_thth, and the
consistent variant's axial-inertia terms) is a sum of powers L^p times a constant, linear or
quadratic form in q built from the dimensionless integrals of :mod:`flexarm.integrals`
(beta = m_e/(rho L) and r = sqrt(rho L) only add half-integer powers). So, in closed form:

* ``dMt/ds`` (an (n, n, n) array, n = k + 2) and the second derivatives of Mt: d2/dL2 (n, n),
  d2/dL dq (n, n, k), and d2/dq2, which is nonzero only in the (L, L) and (theta, theta)
  entries (two k x k matrices). Mt does not depend on theta.
* ``db/dsdot = A1 + A2 - A2^T + diag(0, 0, C)`` with A1_km = sum_j dMt_km/ds_j sdot_j,
  A2_km = sum_j dMt_kj/ds_m sdot_j (b is quadratic in sdot);
* ``db/ds`` from the second derivatives of Mt contracted twice with sdot, the Hessian of
  V = V_s + V_g (eqs 22, 24, 41-43 and the consistent gravity terms) and dC/dL (modal damping
  c_i = 2 zeta_i omega_i + beta_K omega_i^2, omega_i ~ L^-2).

With the solved accelerations sddot, the rows U of the unknown accelerations (free joints and
modes) follow from differentiating the equations of motion:

    Mt_UU d(sddot_U) = (dQ - db - (dMt . sddot))_U          (sddot_K = drive accelerations),

one LU factorization of Mt_UU for all 2n columns. The work rate W' = F L_dot + T theta_dot
uses the inverse dynamics Q_K = (Mt sddot + b)_K of the prescribed joints, whose derivative
follows from the same pieces; D' = sum c_i qdot_i^2. Columns of prescribed joints' components
of y (and of W, D) are zero: the drive's exact (pos, vel, acc) override them.

All of it costs O(n^3) NumPy work and no quadrature. The one non-analytic part: a free joint
whose load is a state-feedback callable ``load(t, s, sdot)`` (:class:`flexarm.drives.Free`)
has its dQ/ds, dQ/dsdot from central finite differences of that callable alone (step
eps^(1/3) max(1, |x_j|) per component, 4 n calls); constant and ``load(t)`` loads have dQ/dy = 0.
Quasi-static modes (``dynamic_modes`` < k) are not supported.
"""

from __future__ import annotations

import numpy as np

from .drives import Free

__all__ = ["bias_derivatives", "mass_matrix_derivatives", "rhs_jacobian"]


def _dpow(p: float, m: int, L: float) -> float:
    """d^m/dL^m of L^p (m = 0, 1, 2)."""
    if m == 0:
        return L ** p
    if m == 1:
        return p * L ** (p - 1.0)
    return p * (p - 1.0) * L ** (p - 2.0)


def _lsum(terms, L, m):
    """sum_p C_p d^m/dL^m L^p for a list of (p, C_p)."""
    out = 0.0
    for p, C in terms:
        out = out + _dpow(p, m, L) * C
    return out


def _sym(A):
    return 0.5 * (A + A.T)


class _Terms:
    """The power-of-L decomposition of Mt and V for one model (cached on ``model._cache``).

    Per block, a list of (p, C_p) with the block = sum_p L^p form_p(q):

    ========  ==========================  ==============================================
    block     form                        terms (beta0 = m_e/rho, sr = sqrt(rho))
    ========  ==========================  ==============================================
    LL        m_b + m_e + q^T K q         L^-2: M + ax H;  L^-3: beta0 (p p^T/4 + 2 ax P)
    Lth       u . q                       L^1/2: sr d;  L^-1/2: -3/2 sr beta0 p
    Lq        R q                         L^-1: N - ax H;  L^-2: -beta0 (p p^T/2 + ax P)
    thth      Rig(L) + q^T K q            L^0: cp I - cf S/2;  L^-1: beta0 (cp p p^T - cf T)
    thq       e                           L^3/2: sr a;  L^1/2: sr beta0 p
    qq        I + B                       L^-1: beta0 p p^T
    ========  ==========================  ==============================================

    with T = 2 s' s'^T (tip_stiffening "paper") or P ("consistent"), Rig(L) = Jh +
    rho (L^3 + (Lt - L)^3)/3 + m_e L^2 (eq 40 with eqs 28, 41 and docs/theory.md).
    """

    def __init__(self, model):
        I = model.integrals
        k = model.n_modes
        e = model.effects
        cf = 1.0 if e["centrifugal_stiffening"] else 0.0
        cp = 1.0 if e["centripetal_softening"] else 0.0
        ax = 1.0 if e["axial_inertia"] else 0.0
        self.ga = 1.0 if e["gravity_axial"] else 0.0
        self.gt = 1.0 if e["gravity_transverse"] else 0.0
        rho = model.mass_per_length
        sr = np.sqrt(rho)
        b0 = model.tip_mass / rho
        p, sl = I.tip, I.tip_slope
        pp = np.outer(p, p)
        M, S, P, H, N = _sym(I.M), _sym(I.S), _sym(I.P), _sym(I.H), np.array(I.N)
        eye = np.eye(k)
        tipT = 2.0 * np.outer(sl, sl) if model.tip_stiffening == "paper" else P
        self.k = k
        self.m0 = model.beam_mass + model.tip_mass
        self.LL = [(-2.0, M + ax * H), (-3.0, b0 * (0.25 * pp + 2.0 * ax * P))]
        self.Lth = [(0.5, sr * I.d), (-0.5, -1.5 * sr * b0 * p)]
        self.Lq = [(-1.0, N - ax * H), (-2.0, -b0 * (0.5 * pp + ax * P))]
        self.thth = [(0.0, cp * eye - 0.5 * cf * S), (-1.0, b0 * (cp * pp - cf * tipT))]
        self.thq = [(1.5, sr * I.a), (0.5, sr * b0 * p)]
        self.qq = [(-1.0, b0 * pp)]
        self.rho, self.Lt, self.me, self.Jh = rho, model.total_length, model.tip_mass, model.hub_inertia
        # potential: V = sin(th) A(L, q) + cos(th) B(L, q) + 1/2 q^T Ks(L) q  (eqs 22, 24, 41-43)
        self.g = model.gravity
        self.grav_lin = [(0.5, sr * I.c), (-0.5, sr * b0 * p)]          # B = g gt (.) . q
        self.grav_quad = [(-1.0, H), (-2.0, b0 * P)]                     # A -= g ga/2 q^T (.) q
        self.stiff = [(-4.0, np.diag(I.eps ** 4 * model.flexural_rigidity / rho))]
        self.zeta = np.asarray(model.modal_damping, dtype=float)
        self.beta_k = model.stiffness_damping
        self.om_l2 = I.eps ** 2 * np.sqrt(model.flexural_rigidity / rho)   # omega_i L^2 [m^2/s]
        self.damped = bool(np.any(self.zeta) or self.beta_k)

    def rigid_thth(self, L, m):
        """d^m/dL^m of Jh + rho (L^3 + (Lt - L)^3)/3 + m_e L^2 [kg m^(2-m)]."""
        rho, tail, me = self.rho, self.Lt - L, self.me
        if m == 0:
            return self.Jh + rho * (L ** 3 + tail ** 3) / 3.0 + me * L * L
        if m == 1:
            return rho * (L * L - tail * tail) + 2.0 * me * L
        return 2.0 * rho * self.Lt + 2.0 * me

    def damping(self, L):
        """(c_i, dc_i/dL) of the modal damping c_i = 2 zeta_i omega_i + beta_K omega_i^2 [1/s]."""
        om = self.om_l2 / (L * L)
        c = 2.0 * self.zeta * om + self.beta_k * om * om
        return c, -2.0 * (2.0 * self.zeta * om + 2.0 * self.beta_k * om * om) / L


def _terms(model) -> _Terms:
    cache = model._cache
    t = cache.get("jacobian_terms")
    if t is None:
        t = cache["jacobian_terms"] = _Terms(model)
    return t


def _mass_pieces(T: _Terms, s, order: int):
    """Mt, dMt/ds (n, n, n) and, for order 2, d2Mt/dL2 (n, n), d2Mt/dL dq (n, n, k) and the
    q-Hessians of Mt_LL and Mt_thth (k, k)."""
    k = T.k
    n = k + 2
    L = float(s[0])
    q = np.asarray(s[2:], dtype=float)
    out = []
    # m-th L-derivative of Mt (m = 0, 1, 2) and of its q-gradient (m = 0, 1)
    for m in range(order + 1):
        KLL, u, R = _lsum(T.LL, L, m), _lsum(T.Lth, L, m), _lsum(T.Lq, L, m)
        Kth, e, B = _lsum(T.thth, L, m), _lsum(T.thq, L, m), _lsum(T.qq, L, m)
        A = np.zeros((n, n))
        A[0, 0] = q @ KLL @ q + (T.m0 if m == 0 else 0.0)
        A[0, 1] = A[1, 0] = u @ q
        A[0, 2:] = A[2:, 0] = R @ q
        A[1, 1] = T.rigid_thth(L, m) + q @ Kth @ q
        A[1, 2:] = A[2:, 1] = e
        A[2:, 2:] = B + (np.eye(k) if m == 0 else 0.0)
        G = None
        if m < order:   # d/dq_c of this L-derivative: G[i, j, c]
            G = np.zeros((n, n, k))
            G[0, 0] = 2.0 * (KLL @ q)
            G[0, 1] = G[1, 0] = u
            G[0, 2:] = G[2:, 0] = R
            G[1, 1] = 2.0 * (Kth @ q)
        out.append((A, G, 2.0 * KLL, 2.0 * Kth))
    Mt = out[0][0]
    dM = np.zeros((n, n, n))
    dM[:, :, 0] = out[1][0]
    dM[:, :, 2:] = out[0][1]
    if order == 1:
        return Mt, dM
    return Mt, dM, out[2][0], out[1][1], out[0][2], out[0][3]


def mass_matrix_derivatives(model, s):
    """(Mt, dMt/ds) at s = [L, theta, q]: Mt (n, n) of eq 40 (with -c of eqs 28/41 in the
    (theta, theta) entry and the consistent terms) and dMt[i, j, a] = dMt_ij/ds_a (n, n, n)
    in mixed SI units. No quadrature: powers of L times the model's modal integrals."""
    return _mass_pieces(_terms(model), np.asarray(s, dtype=float), 1)


def _potential_hessian(T: _Terms, s):
    """(dV/ds, d2V/ds2) of V = V_s + V_g (eqs 22, 24, 41-43; consistent gravity terms)."""
    k = T.k
    n = k + 2
    L, th = float(s[0]), float(s[1])
    q = np.asarray(s[2:], dtype=float)
    grad = np.zeros(n)
    hess = np.zeros((n, n))
    Ks = [_lsum(T.stiff, L, m) for m in range(3)]
    # C = 1/2 q^T Ks q (bending, eqs 22, 41-43)
    grad[0] += 0.5 * q @ Ks[1] @ q
    grad[2:] += Ks[0] @ q
    hess[0, 0] += 0.5 * q @ Ks[2] @ q
    hess[0, 2:] += Ks[1] @ q
    hess[2:, 0] += Ks[1] @ q
    hess[2:, 2:] += Ks[0]
    g = T.g
    if g:
        sn, cs = np.sin(th), np.cos(th)
        rho, Lt, me = T.rho, T.Lt, T.me
        # A = g (rho (L Lt - Lt^2/2) + m_e L) - g ga/2 q^T Kg q   (eq 24; axial gravity)
        A = g * (rho * (L * Lt - 0.5 * Lt * Lt) + me * L)
        Ag = np.zeros(k + 1)            # d/d(L, q)
        Ah = np.zeros((k + 1, k + 1))
        Ag[0] = g * (rho * Lt + me)
        # B = g gt t(L) . q  (transverse gravity)
        Bv = 0.0
        Bg = np.zeros(k + 1)
        Bh = np.zeros((k + 1, k + 1))
        if T.ga:
            Kg = [_lsum(T.grav_quad, L, m) for m in range(3)]
            f = -0.5 * g
            A += f * (q @ Kg[0] @ q)
            Ag[0] += f * (q @ Kg[1] @ q)
            Ag[1:] += f * 2.0 * (Kg[0] @ q)
            Ah[0, 0] += f * (q @ Kg[2] @ q)
            Ah[0, 1:] += f * 2.0 * (Kg[1] @ q)
            Ah[1:, 0] = Ah[0, 1:]
            Ah[1:, 1:] += f * 2.0 * Kg[0]
        if T.gt:
            tv = [_lsum(T.grav_lin, L, m) for m in range(3)]
            Bv = g * (tv[0] @ q)
            Bg[0] = g * (tv[1] @ q)
            Bg[1:] = g * tv[0]
            Bh[0, 0] = g * (tv[2] @ q)
            Bh[0, 1:] = Bh[1:, 0] = g * tv[1]
        idx = np.r_[0, 2:n]
        grad[idx] += sn * Ag + cs * Bg
        grad[1] += cs * A - sn * Bv
        hess[np.ix_(idx, idx)] += sn * Ah + cs * Bh
        cross = cs * Ag - sn * Bg
        hess[1, idx] += cross
        hess[idx, 1] += cross
        hess[1, 1] += -sn * A - cs * Bv
    return grad, hess


def bias_derivatives(model, s, sdot):
    """(b, db/ds, db/dsdot) of b = h(s, sdot) + dV/ds + damping (see the module docstring).

    b [N, N m, N kg^-1/2 ...] equals ``flexarm.dynamics.bias_forces``; db/ds and db/dsdot are
    (n, n) arrays, row = equation, column = coordinate.
    """
    T = _terms(model)
    s = np.asarray(s, dtype=float)
    v = np.asarray(sdot, dtype=float)
    _, dM, d2L, d2Lq, GLL, Gth = _mass_pieces(T, s, 2)
    return _bias_from_pieces(T, s, v, dM, d2L, d2Lq, GLL, Gth)


def _bias_from_pieces(T, s, v, dM, d2L, d2Lq, GLL, Gth):
    k = T.k
    n = k + 2
    vq = v[2:]
    A1 = dM @ v                                  # A1[k, m] = sum_j dMt_km/ds_j v_j
    A2 = np.einsum("kjm,j->km", dM, v)           # A2[k, m] = sum_j dMt_kj/ds_m v_j
    h = A1 @ v - 0.5 * (v @ A2)
    dbv = A1 + A2 - A2.T
    # second derivatives: X[k, l] = sum_ij d2Mt_ki/ds_j ds_l v_i v_j,
    #                     Y[k, l] = sum_ij d2Mt_ij/ds_k ds_l v_i v_j
    X = np.zeros((n, n))
    Y = np.zeros((n, n))
    Wq = d2Lq @ vq                                # [k, i] = sum_c d2Mt_ki/dL dq_c v_c
    X[:, 0] = (d2L @ v) * v[0] + Wq @ v
    Vq = np.einsum("kic,i->kc", d2Lq, v)          # [k, d] = sum_i d2Mt_ki/dL dq_d v_i
    X[:, 2:] = v[0] * Vq
    X[0, 2:] += v[0] * (GLL @ vq)
    X[1, 2:] += v[1] * (Gth @ vq)
    Y[0, 0] = v @ d2L @ v
    Y[0, 2:] = Y[2:, 0] = v @ Vq
    Y[2:, 2:] = v[0] ** 2 * GLL + v[1] ** 2 * Gth
    dbs = X - 0.5 * Y
    gV, hV = _potential_hessian(T, s)
    b = h + gV
    dbs += hV
    if T.damped:
        c, dc = T.damping(float(s[0]))
        b[2:] += c * vq
        dbs[2:, 0] += dc * vq
        dbv[2:, 2:] += np.diag(c)
    return b, dbs, dbv


def _load_gradient(drive, t, s, sdot, cols):
    """(dQ/ds, dQ/dsdot) of a free joint's load on the components ``cols``: zero for a
    constant or ``load(t)``, central finite differences of ``load(t, s, sdot)`` otherwise."""
    n = s.size
    gs, gv = np.zeros(n), np.zeros(n)
    if isinstance(drive, Free) and drive._arity < 3:
        return gs, gv
    h0 = np.finfo(float).eps ** (1.0 / 3.0)
    for x, g in ((s, gs), (sdot, gv)):
        for j in cols:
            h = h0 * max(1.0, abs(x[j]))
            xj = x[j]
            x[j] = xj + h
            fp = drive.value(t, s.copy(), sdot.copy())
            x[j] = xj - h
            fm = drive.value(t, s.copy(), sdot.copy())
            x[j] = xj
            g[j] = (fp - fm) / (2.0 * h)
    return gs, gv


def rhs_jacobian(system, t, y) -> np.ndarray:
    """d(system.rhs(t, y))/dy, shape (y.size, y.size), for a ``flexarm.simulate._System``.

    ``y = [s, sdot, W, D]`` (n = k + 2 components each for s and sdot): rows and columns in
    that order. Analytic (module docstring) except for a state-feedback load
    ``Free(load=f(t, s, sdot))``, differenced centrally. Columns of prescribed joints'
    components of y and of W, D are zero (the drive's exact values replace them); so are
    the rows d(s_K)/dt, d(sdot_K)/dt of prescribed joints.

    Raises NotImplementedError for a system with quasi-static modes (``dynamic_modes`` < k).
    """
    if system.quasi_static:
        raise NotImplementedError("rhs_jacobian supports only all-dynamic systems (dynamic_modes = n_modes)")
    y = np.asarray(y, dtype=float)
    model = system.model
    T = _terms(model)
    n = system.n
    U, K = system.unknown, system.known
    s, sdot, acc = system.joint_state(t, y)
    sddot, Q = system.accelerations(t, s, sdot, acc)
    Mt, dM, d2L, d2Lq, GLL, Gth = _mass_pieces(T, s, 2)
    _, dbs, dbv = _bias_from_pieces(T, s, sdot, dM, d2L, d2Lq, GLL, Gth)
    Z = np.einsum("ima,m->ia", dM, sddot)        # (dMt/ds_a) sddot
    # the residual r = Q - b - Mt sddot, differentiated at fixed sddot
    rs = -dbs - Z
    rv = -dbv
    dQs, dQv = {}, {}
    for j, d in system.free_drives:
        gs, gv = _load_gradient(d, t, s.copy(), sdot.copy(), U)
        dQs[j], dQv[j] = gs, gv
        rs[j] += gs
        rv[j] += gv
    ny = y.size
    J = np.zeros((ny, ny))
    cs, cv = U, n + U
    # d(s)/dt = sdot
    J[cs, cv] = 1.0
    # d(sddot_U)/dy = Mt_UU^-1 (dr/dy)_U, columns of the unknown components only
    rhs = np.hstack([rs[np.ix_(U, U)], rv[np.ix_(U, U)]])
    sol = np.linalg.solve(Mt[np.ix_(U, U)], rhs)
    m = U.size
    Sdd = np.zeros((n, ny))                      # d(sddot)/dy
    Sdd[np.ix_(U, cs)] = sol[:, :m]
    Sdd[np.ix_(U, cv)] = sol[:, m:]
    J[n:2 * n] = Sdd
    # W' = F L_dot + T theta_dot
    dW = np.zeros(ny)
    for j in (0, 1):
        if j in K:   # Q_j = (Mt sddot + b)_j, inverse dynamics; sdot_j = drive rate
            dQj = Mt[j] @ Sdd
            dQj[cs] += (Z[j] + dbs[j])[U]
            dQj[cv] += dbv[j][U]
            dW += sdot[j] * dQj
        else:
            dW[cs] += sdot[j] * dQs[j][U]
            dW[cv] += sdot[j] * dQv[j][U]
            dW[n + j] += Q[j]
    J[-2] = dW
    # D' = sum c_i qdot_i^2
    if T.damped:
        c, dc = T.damping(float(s[0]))
        vq = sdot[2:]
        if 0 in U:
            J[-1, 0] = dc @ (vq * vq)
        J[-1, n + 2:2 * n] = 2.0 * c * vq
    if 0 in U and y[0] < system.L_floor:
        J[:, 0] = 0.0    # joint_state floors L there: the right-hand side does not depend on y_0
    return J
