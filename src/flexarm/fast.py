"""Compiled single-run and batch path: the right-hand side *and* the integrator loop in numba.

Why numba (docs/performance.md): the equations are a few hundred flops for k = 3, so the cost
of the plain path is the Python interpreter (about 50 us per right-hand-side call against
well under 1 us of arithmetic). numba compiles the assembly, the Cholesky solve, the drive
profiles and an explicit Runge-Kutta loop (SciPy's DOP853 tableau, read from the installed
SciPy at import, with SciPy's step-size controller and error estimate) to machine code, with
``cache=True`` so only the first run after installation compiles. A compiled extension built
at install time would need a compiler on every user machine; numba ships wheels.

Differences from the plain path (both are tested to agree to the tolerance):

* steps are shortened to land exactly on the output times, so outputs carry the full
  integrator accuracy without dense-output interpolation;
* built-in drives only (Constant, ConstantRate, Smooth, Sinusoid, SpinUp, and Free with a
  constant load); anything else (user callables, feedback loads, progress callbacks) runs on
  the plain path;
* the terminal events are located by bisection on the step size (to 1e-12 s).

The equations are those of :class:`flexarm.dynamics.Assembler` (same variables, same order),
written as loops over the modes with preallocated work arrays.
"""

from __future__ import annotations

import math

import numpy as np

try:  # numba is a dependency, but the library must still import without it
    import numba
    from numba import njit, prange

    AVAILABLE = True
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None
    AVAILABLE = False

    def njit(*a, **k):
        def wrap(f):
            return f
        return wrap if not a or not callable(a[0]) else a[0]

    prange = range

from . import drives as _drives

__all__ = ["AVAILABLE", "eligible", "simulate_fast", "simulate_batch"]

# drive kinds for the kernel
_CONST, _RATE, _SMOOTH, _SINE, _SPIN, _FREE = 0, 1, 2, 3, 4, 5
# scalar parameter slots
(_RHO, _LT, _ME, _JH, _MB, _EI, _G, _PTIP, _CF, _CP, _AX, _GA, _GT, _BK, _DAMPED, _LMIN, _RATIO, _ND, _QSTOL) = range(19)
N_SCALARS = 19

_TABLEAU = None
#: the quasi-static modes' coordinates are iterated to QS_TOL_FACTOR * rtol of the largest
#: modal coordinate (their last correction below it is dropped)
QS_TOL_FACTOR = 1e-2


def _dop853_coefficients():
    """SciPy's DOP853 tableau module, read from its file: ``import scipy.integrate`` would also
    import scipy.optimize, linalg and sparse (~0.3 s at every start of the command line)."""
    import importlib.util
    from pathlib import Path

    import scipy

    path = Path(scipy.__file__).parent / "integrate" / "_ivp" / "dop853_coefficients.py"
    spec = importlib.util.spec_from_file_location("_flexarm_dop853_coefficients", path)
    if spec is None or not path.is_file():  # another layout: the regular import
        from scipy.integrate._ivp import dop853_coefficients

        return dop853_coefficients
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _tableau():
    global _TABLEAU
    if _TABLEAU is None:
        dc = _dop853_coefficients()

        n = dc.N_STAGES
        _TABLEAU = (np.ascontiguousarray(dc.A[:n, :n]), np.ascontiguousarray(dc.B), np.ascontiguousarray(dc.C[:n]),
                    np.ascontiguousarray(dc.E3), np.ascontiguousarray(dc.E5))
    return _TABLEAU


def encode_drive(d):
    """(kind, params[5]) of a built-in drive, or None if the drive needs the plain path."""
    p = np.zeros(5)
    if isinstance(d, _drives.Constant):
        p[0] = d.initial
        return _CONST, p
    if isinstance(d, _drives.ConstantRate):
        p[:2] = d.initial, d.rate
        return _RATE, p
    if isinstance(d, _drives.Smooth):
        p[:4] = d.initial, d.final, d.duration, d.start
        return _SMOOTH, p
    if isinstance(d, _drives.Sinusoid):
        p[:4] = d.initial, d.amplitude, d.frequency, d.phase
        return _SINE, p
    if isinstance(d, _drives.SpinUp):
        p[:3] = d.final_rate, d.duration, d.initial
        return _SPIN, p
    if isinstance(d, _drives.Free) and d._arity == 0:
        p[:3] = d.initial, d.rate, d.load
        return _FREE, p
    return None


def eligible(length, angle, method, progress, atol=0.0) -> bool:
    """Whether a run can take the compiled path: numba, DOP853, built-in drives, no progress
    callback and a scalar atol."""
    return (AVAILABLE and method == "DOP853" and progress is None and np.ndim(atol) == 0
            and encode_drive(length) is not None and encode_drive(angle) is not None)


def model_arrays(model):
    I = model.integrals
    e = model.effects
    sc = np.zeros(N_SCALARS)
    sc[_RHO], sc[_LT], sc[_ME], sc[_JH] = model.mass_per_length, model.total_length, model.tip_mass, model.hub_inertia
    sc[_MB], sc[_EI], sc[_G] = model.beam_mass, model.flexural_rigidity, model.gravity
    sc[_PTIP] = 1.0 if model.tip_stiffening == "paper" else 0.0
    sc[_CF] = float(e["centrifugal_stiffening"])
    sc[_CP] = float(e["centripetal_softening"])
    sc[_AX] = float(e["axial_inertia"])
    sc[_GA] = float(e["gravity_axial"])
    sc[_GT] = float(e["gravity_transverse"])
    sc[_BK] = model.stiffness_damping
    sc[_DAMPED] = 1.0 if model.damped else 0.0
    sc[_ND] = model.n_modes  # dynamic modes (all unless simulate chooses quasi-static ones)
    sc[_QSTOL] = QS_TOL_FACTOR * 1e-9
    # transposed, so that the kernel's products run down contiguous rows (axpy form, SIMD)
    mats = np.ascontiguousarray(np.stack([I.M.T, I.S.T, I.N.T, I.P.T, I.H.T]))  # (5, k, k)
    vecs = np.ascontiguousarray(np.stack([I.d, I.tip, I.tip_slope, I.c, I.a, I.eps**2]))  # (6, k)
    zeta = np.asarray(model.modal_damping, dtype=float)
    return sc, mats, vecs, zeta


# ============================================================================ kernel
@njit(cache=True, error_model="numpy")
def _drive_eval(kind, P, j, t):
    p0, p1, p2, p3 = P[j, 0], P[j, 1], P[j, 2], P[j, 3]
    if kind == 0:
        return p0, 0.0, 0.0
    if kind == 1:
        return p0 + p1 * t, p1, 0.0
    if kind == 2:
        x0, x1, dur, st = p0, p1, p2, p3
        tau = (t - st) / dur
        if tau <= 0.0:
            return x0, 0.0, 0.0
        if tau >= 1.0:
            return x1, 0.0, 0.0
        a = 2.0 * math.pi * tau
        dx = x1 - x0
        return (x0 + dx * (tau - math.sin(a) / (2.0 * math.pi)), dx / dur * (1.0 - math.cos(a)),
                dx / (dur * dur) * 2.0 * math.pi * math.sin(a))
    if kind == 3:
        w = 2.0 * math.pi * p2
        a = w * t + p3
        A = p1
        return p0 + A * (math.sin(a) - math.sin(p3)), A * w * math.cos(a), -A * w * w * math.sin(a)
    if kind == 4:
        Ws, Ts, x0 = p0, p1, p2
        c = Ts / (2.0 * math.pi)
        if t <= Ts:
            a = t / c
            return (x0 + Ws / Ts * (0.5 * t * t + c * c * (math.cos(a) - 1.0)), Ws / Ts * (t - c * math.sin(a)),
                    Ws / Ts * (1.0 - math.cos(a)))
        return x0 + Ws / Ts * 0.5 * Ts * Ts + Ws * (t - Ts), Ws, 0.0
    return 0.0, 0.0, 0.0


@njit(cache=True, error_model="numpy")
def _qs_correct(sc, mats, vecs, w, nd):
    """One correction of the quasi-static coordinates w[0, 2+nd:] from their rows' residuals
    w[12] (see _rhs_impl): q_h += r_h / kappa_h, kappa_h the diagonal of d(b_h + Mt_h0
    L_ddot)/dq_h. True if the correction was below sc[_QSTOL] of the largest modal coordinate
    (then the accelerations of the assembly that produced the residuals stand)."""
    k = mats.shape[1]
    L = w[0, 0]
    l = w[1, 0]
    om = w[1, 1]
    rho = sc[0]
    L2 = L * L
    beta = sc[2] / (rho * L)
    cf, cp, ax = sc[8], sc[9], sc[10]
    Lacc = w[10, 0]  # L_ddot: prescribed, or the free joint's value of this pass
    EIr = sc[5] / (rho * L2 * L2)
    gsin = sc[6] * math.sin(w[0, 1]) if sc[11] > 0.5 else 0.0
    dmax = 0.0
    qmax = 0.0
    for i in range(nd, k):
        p_i = vecs[1, i]
        Mii, Sii, Nii, Pii, Hii = mats[0, i, i], mats[1, i, i], mats[2, i, i], mats[3, i, i], mats[4, i, i]
        e2 = vecs[5, i]
        dgA = (2.0 * Mii + 0.5 * beta * p_i * p_i + ax * (2.0 * Hii + 4.0 * beta * Pii)) / L2
        dCL = (beta * p_i * p_i - Nii + ax * (Hii + 2.0 * beta * Pii)) / L2
        if sc[7] > 0.5:
            dct = 4.0 * beta * vecs[2, i] * vecs[2, i]
        else:
            dct = 2.0 * beta * Pii
        dgD = cp * (2.0 + 2.0 * beta * p_i * p_i) - cf * (Sii + dct)
        kap = (e2 * e2 * EIr + l * l * (dCL - 0.5 * dgA) - 0.5 * om * om * dgD - gsin / L * (Hii + beta * Pii)
               + Lacc * (Nii - 0.5 * beta * p_i * p_i - ax * (Hii + beta * Pii)) / L)
        dqi = w[12, 2 + i] / kap
        w[0, 2 + i] += dqi
        if abs(dqi) > dmax:
            dmax = abs(dqi)
    for i in range(k):
        if abs(w[0, 2 + i]) > qmax:
            qmax = abs(w[0, 2 + i])
    return dmax <= sc[18] * qmax


def _distinct(fn, quasi_static):
    """Give each variant of a factory-made kernel its own name before compiling it.

    Closures of one function share a qualified name, and numba derives the symbols of cached
    machine code from it: two variants compiled in different processes can then carry the
    same symbol, and a process that loads both from the cache links the second one's calls to
    the first one's code (seen as the quasi-static loop running the all-dynamic kernel after
    an all-dynamic run in the same process). Distinct names give distinct symbols and cache
    files."""
    suffix = "_quasi_static" if quasi_static else "_dynamic"
    fn.__name__ = fn.__name__ + suffix
    fn.__qualname__ = "_" + fn.__name__
    return fn


def _make_rhs(quasi_static):
    """The right-hand side, compiled twice: with quasi-static passes (``quasi_static`` is a
    compile-time constant of the closure, so the all-dynamic kernel has no pass loop at all)."""

    def rhs(t, y, dy, sc, mats, vecs, zeta, dkind, dpar, M, b, w, Amat, Q):
        """dy = f(t, y); Q[0:2] = joint loads (F, T); returns False if the solved block of Mt is
        not positive definite (or the quasi-static modes do not converge).

        y = [s_r, sdot_r, W, D] with s_r = [L, theta, q_1..q_nd] (nd = sc[_ND]; n = k + 2). On
        return w[0, :n], w[1, :n] hold the full coordinates and rates at (t, y).

        Each pass assembles Mt and the bias at the full state in w[0], w[1] (modes >= nd with
        zero rate; modes >= jq at zero), solves the unknown accelerations (free joints, modes <
        nd; the other modes' accelerations are zero) into w[10], the prescribed joints' loads into
        Q and the residuals (Q - b - Mt sddot) of the rows of modes >= nd into w[12]. With
        quasi-static modes (nd < k) their coordinates are then corrected, q_h <- q_h + r_h /
        kappa_h with kappa_h the diagonal of d(b_h + Mt_h0 L_ddot)/dq_h (eq 43 frequencies plus
        the diagonal of the stiffening terms), and the pass repeats until the correction is below
        sc[_QSTOL] of the largest modal coordinate (simulate._System is the plain-path
        reference of the same iteration). One pass when all modes are dynamic.
        """
        k = mats.shape[1]
        n = k + 2
        nd = int(sc[17])
        nr = nd + 2
        for i in range(nr):
            w[0, i] = y[i]
            w[1, i] = y[nr + i]
        for i in range(nr, n):
            w[0, i] = 0.0
            w[1, i] = 0.0
        acc0 = 0.0
        acc1 = 0.0
        if dkind[0] != 5:
            w[0, 0], w[1, 0], acc0 = _drive_eval(dkind[0], dpar, 0, t)
        if dkind[1] != 5:
            w[0, 1], w[1, 1], acc1 = _drive_eval(dkind[1], dpar, 1, t)
        if w[0, 0] < 1e-6 * sc[1]:
            w[0, 0] = 1e-6 * sc[1]
        ok = True
        converged = nd == k
        jq = nd
        for _ in range(41 if quasi_static else 1):
            L = w[0, 0]
            th = w[0, 1]
            l = w[1, 0]
            om = w[1, 1]
            rho, Lt, me = sc[0], sc[1], sc[2]
            cf, cp, ax, ga, gt = sc[8], sc[9], sc[10], sc[11], sc[12]
            # modal products (mats holds the transposed matrices: column j of M is mats[0, j])
            if k <= 8:
                # dot products: fastest for a few modes
                for i in range(k):
                    a0 = 0.0
                    a1 = 0.0
                    a2 = 0.0
                    a3 = 0.0
                    a4 = 0.0
                    for j in range(jq):
                        qj = w[0, 2 + j]
                        a0 += mats[0, j, i] * qj
                        a1 += mats[1, j, i] * qj
                        a2 += mats[2, j, i] * qj
                        a3 += mats[3, j, i] * qj
                        a4 += mats[4, j, i] * qj
                    b2 = 0.0
                    b3 = 0.0
                    b4 = 0.0
                    for j in range(nd):
                        vj = w[1, 2 + j]
                        b2 += mats[2, j, i] * vj
                        b3 += mats[3, j, i] * vj
                        b4 += mats[4, j, i] * vj
                    w[2, i] = a0
                    w[3, i] = a1
                    w[4, i] = a2
                    w[5, i] = a3
                    w[6, i] = a4
                    w[7, i] = b2
                    w[9, i] = b3
                    w[8, i] = b4
            else:
                # axpy down contiguous columns: vectorizes for many modes
                for i in range(k):
                    for m in range(2, 10):
                        w[m, i] = 0.0
                for j in range(jq):
                    qj = w[0, 2 + j]
                    for i in range(k):
                        w[2, i] += mats[0, j, i] * qj
                        w[3, i] += mats[1, j, i] * qj
                        w[4, i] += mats[2, j, i] * qj
                        w[5, i] += mats[3, j, i] * qj
                        w[6, i] += mats[4, j, i] * qj
                for j in range(nd):
                    vj = w[1, 2 + j]
                    for i in range(k):
                        w[7, i] += mats[2, j, i] * vj
                        w[9, i] += mats[3, j, i] * vj
                        w[8, i] += mats[4, j, i] * vj
            dq = 0.0
            pq = 0.0
            sq = 0.0
            cq = 0.0
            qMq = 0.0
            qq = 0.0
            qSq = 0.0
            qHq = 0.0
            qPq = 0.0
            pv = 0.0
            vHv = 0.0
            vPv = 0.0
            for i in range(k):
                qi = w[0, 2 + i]
                vi = w[1, 2 + i]
                dq += vecs[0, i] * qi
                pq += vecs[1, i] * qi
                sq += vecs[2, i] * qi
                cq += vecs[3, i] * qi
                qMq += qi * w[2, i]
                qq += qi * qi
                qSq += qi * w[3, i]
                qHq += qi * w[6, i]
                qPq += qi * w[5, i]
                pv += vecs[1, i] * vi
                vHv += vi * w[8, i]
                vPv += vi * w[9, i]
            iL = 1.0 / L  # reciprocals: the loops below multiply instead of dividing
            iL2 = iL * iL
            beta = me * iL / rho
            if sc[7] > 0.5:
                ctip = 2.0 * beta * sq * sq
            else:
                ctip = beta * qPq
            r = math.sqrt(rho * L)
            L2 = L * L
            tail = Lt - L
            # mass matrix
            M[0, 0] = sc[4] + me + (qMq + 0.25 * beta * pq * pq + ax * (qHq + 2.0 * beta * qPq)) * iL2
            M[0, 1] = r * (dq - 1.5 * beta * pq)
            M[1, 0] = M[0, 1]
            M[1, 1] = (sc[3] + rho * (L2 * L + tail * tail * tail) / 3.0 + me * L2 + cp * (qq + beta * pq * pq)
                       - cf * (0.5 * qSq + ctip))
            for i in range(k):
                p_i = vecs[1, i]
                row = (w[4, i] - 0.5 * beta * pq * p_i - ax * (w[6, i] + beta * w[5, i])) * iL
                M[0, 2 + i] = row
                M[2 + i, 0] = row
                E = r * L * (vecs[4, i] + beta * p_i)
                M[1, 2 + i] = E
                M[2 + i, 1] = E
                for j in range(nd):
                    M[2 + i, 2 + j] = beta * p_i * vecs[1, j]
                if i < nd:
                    M[2 + i, 2 + i] += 1.0
            # bias
            A_L = -(2.0 * qMq + 0.75 * beta * pq * pq + ax * (2.0 * qHq + 6.0 * beta * qPq)) * (iL2 * iL)
            B_L = 0.5 * r * iL * (dq + 1.5 * beta * pq)
            D_L = rho * (L2 - tail * tail) + 2.0 * me * L - (cp * beta * pq * pq - cf * ctip) * iL
            gAv = 0.0
            gBv = 0.0
            ELv = 0.0
            gDv = 0.0
            om2q2 = 0.0
            EIr = sc[5] * iL2 * iL2 / rho
            for i in range(k):
                p_i = vecs[1, i]
                vi = w[1, 2 + i]
                qi = w[0, 2 + i]
                gA = (2.0 * w[2, i] + 0.5 * beta * pq * p_i + ax * (2.0 * w[6, i] + 4.0 * beta * w[5, i])) * iL2
                gB = r * (vecs[0, i] - 1.5 * beta * p_i)
                if sc[7] > 0.5:
                    gct = 4.0 * beta * sq * vecs[2, i]
                else:
                    gct = 2.0 * beta * w[5, i]
                gD = cp * (2.0 * qi + 2.0 * beta * pq * p_i) - cf * (w[3, i] + gct)
                EL = r * (1.5 * vecs[4, i] + 0.5 * beta * p_i)
                CL = (beta * pq * p_i - w[4, i] + ax * (w[6, i] + 2.0 * beta * w[5, i])) * iL2
                e2 = vecs[5, i]
                om2 = e2 * e2 * EIr
                gAv += gA * vi
                gBv += gB * vi
                ELv += EL * vi
                gDv += gD * vi
                om2q2 += om2 * qi * qi
                bq = (l * l * (CL - 0.5 * gA) + l * om * (EL - gB) + (2.0 * l * iL) * w[7, i]
                      - (beta * iL) * l * pv * p_i - 0.5 * om * om * gD + om2 * qi)
                if sc[14] > 0.5:
                    omi = e2 * math.sqrt(EIr)
                    bq += (2.0 * zeta[i] * omi + sc[13] * omi * omi) * vi
                b[2 + i] = bq
            b[0] = (0.5 * A_L * l * l + l * gAv + om * gBv - 0.5 * D_L * om * om - om * ELv
                    - (ax * (vHv + beta * vPv) + 2.0 * om2q2) * iL)
            b[1] = l * (B_L * l + gBv) + om * (D_L * l + gDv) + l * ELv
            g = sc[6]
            if g != 0.0:
                sn = math.sin(th)
                cs = math.cos(th)
                b[0] += g * sn * (sc[4] + me)
                b[1] += g * cs * (rho * (L * Lt - 0.5 * Lt * Lt) + me * L)
                if gt > 0.5:
                    b[0] += g * cs * (r / (2.0 * L)) * (cq - beta * pq)
                    b[1] -= g * sn * r * (cq + beta * pq)
                    for i in range(k):
                        b[2 + i] += g * cs * r * (vecs[3, i] + beta * vecs[1, i])
                if ga > 0.5:
                    b[0] += g * sn / (2.0 * L2) * (qHq + 2.0 * beta * qPq)
                    b[1] -= g * cs / (2.0 * L) * (qHq + beta * qPq)
                    for i in range(k):
                        b[2 + i] -= (g * sn / L) * (w[6, i] + beta * w[5, i])
            # loads and unknown accelerations
            Q[0] = dpar[0, 2] if dkind[0] == 5 else 0.0
            Q[1] = dpar[1, 2] if dkind[1] == 5 else 0.0
            w[10, 0] = acc0
            w[10, 1] = acc1
            free0 = dkind[0] == 5
            free1 = dkind[1] == 5
            # unknown index list
            nu = 0
            if free0:
                w[11, nu] = 0
                nu += 1
            if free1:
                w[11, nu] = 1
                nu += 1
            for i in range(nd):
                w[11, nu] = 2 + i
                nu += 1
            A = Amat
            if not free0 and not free1:
                # both joints prescribed (the common case): the unknowns are the modes < nd
                for a in range(nu):
                    w[13, a] = -b[2 + a] - M[2 + a, 0] * acc0 - M[2 + a, 1] * acc1
                    for c in range(nu):
                        A[a, c] = M[2 + a, 2 + c]
            else:
                for a in range(nu):
                    ia = int(w[11, a])
                    val = -b[ia]
                    if ia < 2:
                        val += Q[ia]
                    if not free0:
                        val -= M[ia, 0] * acc0
                    if not free1:
                        val -= M[ia, 1] * acc1
                    w[13, a] = val
                    for c in range(nu):
                        A[a, c] = M[ia, int(w[11, c])]
            # Cholesky in place (lower), then solve
            for j in range(nu):
                d = A[j, j]
                for m in range(j):
                    d -= A[j, m] * A[j, m]
                if not d > 0.0:
                    ok = False
                    break
                d = math.sqrt(d)
                A[j, j] = d
                for i in range(j + 1, nu):
                    x = A[i, j]
                    for m in range(j):
                        x -= A[i, m] * A[j, m]
                    A[i, j] = x / d
            if not ok:
                break
            for i in range(nu):
                x = w[13, i]
                for m in range(i):
                    x -= A[i, m] * w[13, m]
                w[13, i] = x / A[i, i]
            for i in range(nu - 1, -1, -1):
                x = w[13, i]
                for m in range(i + 1, nu):
                    x -= A[m, i] * w[13, m]
                w[13, i] = x / A[i, i]
            if not free0 and not free1:
                for a in range(nu):
                    w[10, 2 + a] = w[13, a]
            else:
                for a in range(nu):
                    w[10, int(w[11, a])] = w[13, a]
            for i in range(nd, k):
                w[10, 2 + i] = 0.0
            nr = nd + 2
            for i in range(nd, k):
                x = -b[2 + i]
                for c in range(nr):
                    x -= M[2 + i, c] * w[10, c]
                w[12, 2 + i] = x
            # drive loads of prescribed joints: Q = Mt sddot + b
            for jnt in range(2):
                if dkind[jnt] != 5:
                    x = b[jnt]
                    for c in range(n):
                        x += M[jnt, c] * w[10, c]
                    Q[jnt] = x
            if not quasi_static:  # a closure constant: the all-dynamic kernel ends here
                break
            if converged or not ok:
                break
            converged = _qs_correct(sc, mats, vecs, w, nd)
            if converged:
                break
            jq = k
        for i in range(nr):
            dy[i] = w[1, i]
            dy[nr + i] = w[10, i]
        dy[2 * nr] = Q[0] * w[1, 0] + Q[1] * w[1, 1]
        diss = 0.0
        if sc[14] > 0.5:
            EIr = sc[5] / (sc[0] * w[0, 0] ** 4)
            for i in range(nd):
                omi = vecs[5, i] * math.sqrt(EIr)
                vi = w[1, 2 + i]
                diss += (2.0 * zeta[i] * omi + sc[13] * omi * omi) * vi * vi
        dy[2 * nr + 1] = diss
        return ok and converged

    return njit(cache=True, error_model="numpy")(_distinct(rhs, quasi_static))


_rhs_dynamic = _make_rhs(False)
_rhs_quasi_static = _make_rhs(True)


@njit(cache=True, error_model="numpy")
def _events(t, y, sc, vecs, dkind, dpar, n):
    """Signed distances to the domain limits: L - min_length, Lt - L, ratio*L - |u(L)|."""
    L = y[0]
    if dkind[0] != 5:
        L = _drive_eval(dkind[0], dpar, 0, t)[0]
    u = 0.0
    for i in range(int(sc[17])):  # the dynamic modes' tip deflection
        u += vecs[1, i] * y[2 + i]
    u /= math.sqrt(sc[0] * max(L, 1e-300))
    return L - sc[15], sc[1] - L, sc[16] * L - abs(u)


@njit(cache=True, error_model="numpy")
def _err_norm(K, h, y, y_new, rtol, atol, E3, E5):
    ny = y.shape[0]
    e5 = 0.0
    e3 = 0.0
    for i in range(ny):
        scale = atol + max(abs(y[i]), abs(y_new[i])) * rtol
        a5 = 0.0
        a3 = 0.0
        for m in range(K.shape[0]):
            a5 += K[m, i] * E5[m]
            a3 += K[m, i] * E3[m]
        a5 /= scale
        a3 /= scale
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * ny)


def _make_rk_step(quasi_static):
    """One DOP853 step with one of the two kernels (closure constant, see _make_integrator)."""

    def rk_step(t, y, f, h, K, ytmp, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q, A_, B_, C_, y_new, f_new):
        ns = B_.shape[0]
        ny = y.shape[0]
        for i in range(ny):
            K[0, i] = f[i]
        ok = True
        for st in range(1, ns):
            for i in range(ny):
                acc = 0.0
                for m in range(st):
                    acc += A_[st, m] * K[m, i]
                ytmp[i] = y[i] + h * acc
            if quasi_static:  # a closure constant: the other branch is pruned
                ok &= _rhs_quasi_static(t + C_[st] * h, ytmp, K[st], sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
            else:
                ok &= _rhs_dynamic(t + C_[st] * h, ytmp, K[st], sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
        for i in range(ny):
            acc = 0.0
            for m in range(ns):
                acc += B_[m] * K[m, i]
            y_new[i] = y[i] + h * acc
        if quasi_static:  # a closure constant: the other branch is pruned
            ok &= _rhs_quasi_static(t + h, y_new, f_new, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
        else:
            ok &= _rhs_dynamic(t + h, y_new, f_new, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
        for i in range(ny):
            K[ns, i] = f_new[i]
        return ok

    return njit(cache=True, error_model="numpy")(_distinct(rk_step, quasi_static))


_rk_step_dynamic = _make_rk_step(False)
_rk_step_quasi_static = _make_rk_step(True)


def _make_integrator(quasi_static):
    """The compiled DOP853 loop around one of the two right-hand side kernels (``quasi_static``
    is a closure constant, so numba prunes the other branch): each kernel gets its own loop,
    compiled on first use, and an all-dynamic run never compiles the quasi-static kernel.
    (A closure over the kernel itself would not be cached: numba keys the cache on it.)"""

    def integrate(y0, t0, t_out, rtol, atol, max_step, sc, mats, vecs, zeta, dkind, dpar, A_, B_, C_, E3, E5,
                   Y, QF, h_init):
        """Integrate from t0 through the output times t_out (t_out[0] may equal t0).

        Writes outputs into Y (n_out, ny) and loads into QF (n_out, 2). Returns (n_written,
        status, code, t_last, nfev, h_last): status 0 done, 1 event (code 0 min length, 1 total
        length, 2 deflection, 3 lost definiteness), -1 step too small."""
        k = mats.shape[1]
        n = k + 2
        ny = y0.shape[0]
        ns = B_.shape[0]
        K = np.zeros((ns + 1, ny))
        ytmp = np.empty(ny)
        y = y0.copy()
        f = np.empty(ny)
        y_new = np.empty(ny)
        f_new = np.empty(ny)
        M = np.empty((n, n))
        b = np.empty(n)
        wv = np.zeros((14, n))  # work vectors of _rhs_impl
        Amat = np.zeros((n, n))
        Q = np.zeros(2)
        nfev = 0
        t = t0
        if quasi_static:  # a closure constant: the other branch is pruned
            ok = _rhs_quasi_static(t, y, f, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
        else:
            ok = _rhs_dynamic(t, y, f, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
        nfev += 1
        i_out = 0
        n_out = t_out.shape[0]
        if n_out > 0 and t_out[0] <= t0:
            _record(t, y, wv, Q, Y, QF, i_out, dkind, dpar, n)
            i_out += 1
        if not ok:
            return i_out, 1, 3, t, nfev, 0.0
        h_abs = h_init
        if h_abs <= 0.0:
            # Hairer's initial step selection (SciPy's select_initial_step)
            d0 = 0.0
            d1 = 0.0
            for i in range(ny):
                sc_i = atol + abs(y[i]) * rtol
                d0 += (y[i] / sc_i) ** 2
                d1 += (f[i] / sc_i) ** 2
            d0 = math.sqrt(d0 / ny)
            d1 = math.sqrt(d1 / ny)
            h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
            for i in range(ny):
                ytmp[i] = y[i] + h0 * f[i]
            if quasi_static:  # a closure constant: the other branch is pruned
                _rhs_quasi_static(t + h0, ytmp, f_new, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
            else:
                _rhs_dynamic(t + h0, ytmp, f_new, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
            nfev += 1
            d2 = 0.0
            for i in range(ny):
                sc_i = atol + abs(y[i]) * rtol
                d2 += ((f_new[i] - f[i]) / sc_i) ** 2
            d2 = math.sqrt(d2 / ny) / h0
            if d1 <= 1e-15 and d2 <= 1e-15:
                h1 = max(1e-6, h0 * 1e-3)
            else:
                h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
            h_abs = min(100 * h0, h1)
            if quasi_static:  # a closure constant: the other branch is pruned
                _rhs_quasi_static(t, y, f, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
            else:
                _rhs_dynamic(t, y, f, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q)
        g_prev = _events(t, y, sc, vecs, dkind, dpar, n)
        status = 0
        code = -1
        while i_out < n_out:
            min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
            if h_abs > max_step:
                h_abs = max_step
            target = t_out[i_out]
            accepted = False
            rejected = False
            while not accepted:
                if h_abs < min_step:
                    return i_out, -1, -1, t, nfev, h_abs
                h = h_abs
                clamped = False
                if t + h >= target - 1e-14 * max(1.0, abs(target)):
                    h = target - t
                    clamped = True
                if quasi_static:
                    ok = _rk_step_quasi_static(t, y, f, h, K, ytmp, sc, mats, vecs, zeta, dkind, dpar, M, b, wv,
                        Amat, Q, A_, B_, C_, y_new, f_new)
                else:
                    ok = _rk_step_dynamic(t, y, f, h, K, ytmp, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q,
                        A_, B_, C_, y_new, f_new)
                nfev += ns
                err = _err_norm(K, h, y, y_new, rtol, atol, E3, E5) if ok else 2.0
                if err < 1.0:
                    factor = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / 8.0))
                    if rejected:
                        factor = min(1.0, factor)
                    h_next = h * factor
                    if clamped:
                        h_next = max(h_next, h_abs)
                    accepted = True
                else:
                    if not ok:
                        h_abs *= 0.25
                    else:
                        h_abs *= max(0.2, 0.9 * err ** (-1.0 / 8.0))
                    rejected = True
            # events at the end of the step?
            g = _events(t + h, y_new, sc, vecs, dkind, dpar, n)
            hit = -1
            for e in range(3):
                if g_prev[e] > 0.0 and g[e] <= 0.0:
                    hit = e
                    break
            if hit >= 0:
                # bisect the step size from the step start
                lo = 0.0
                hi = h
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    if quasi_static:
                        _rk_step_quasi_static(t, y, f, mid, K, ytmp, sc, mats, vecs, zeta, dkind, dpar, M, b, wv,
                            Amat, Q, A_, B_, C_, y_new, f_new)
                    else:
                        _rk_step_dynamic(t, y, f, mid, K, ytmp, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q,
                            A_, B_, C_, y_new, f_new)
                    nfev += ns
                    gm = _events(t + mid, y_new, sc, vecs, dkind, dpar, n)
                    gval = gm[0] if hit == 0 else (gm[1] if hit == 1 else gm[2])
                    if gval > 0.0:
                        lo = mid
                    else:
                        hi = mid
                    if hi - lo < 1e-12:
                        break
                if quasi_static:
                    _rk_step_quasi_static(t, y, f, hi, K, ytmp, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q,
                        A_, B_, C_, y_new, f_new)
                else:
                    _rk_step_dynamic(t, y, f, hi, K, ytmp, sc, mats, vecs, zeta, dkind, dpar, M, b, wv, Amat, Q, A_,
                        B_, C_, y_new, f_new)
                nfev += ns
                t = t + hi
                for i in range(ny):
                    y[i] = y_new[i]
                _record(t, y, wv, Q, Y, QF, i_out, dkind, dpar, n)
                return i_out + 1, 1, hit, t, nfev, h_abs
            t = t + h
            for i in range(ny):
                y[i] = y_new[i]
                f[i] = f_new[i]
            g_prev = g
            if not ok:
                return i_out, 1, 3, t, nfev, h_abs
            if clamped:
                _record(t, y, wv, Q, Y, QF, i_out, dkind, dpar, n)
                i_out += 1
            h_abs = h_next
        return i_out, status, code, t, nfev, h_abs


    return njit(cache=True, error_model="numpy")(_distinct(integrate, quasi_static))


@njit(cache=True, error_model="numpy")
def _record(t, y, w, Q, Y, QF, i, dkind, dpar, n):
    """Output row i: the full [s, sdot, W, D] at (t, y); w holds the full coordinates from the
    right-hand side's last evaluation, which is always at (t, y) when this is called."""
    for j in range(n):
        Y[i, j] = w[0, j]
        Y[i, n + j] = w[1, j]
    Y[i, 2 * n] = y[y.shape[0] - 2]
    Y[i, 2 * n + 1] = y[y.shape[0] - 1]
    if dkind[0] == 5:
        Y[i, 0] = y[0]
    for jnt in range(2):
        if dkind[jnt] != 5:
            p, v, a = _drive_eval(dkind[jnt], dpar, jnt, t)
            Y[i, jnt] = p
            Y[i, n + jnt] = v
    QF[i, 0] = Q[0]
    QF[i, 1] = Q[1]


_integrate_dynamic = _make_integrator(False)
_integrate_quasi_static = _make_integrator(True)


def _integrator(sc, k):
    """The compiled loop for a run: with quasi-static modes iff sc[_ND] < k."""
    return _integrate_quasi_static if int(sc[_ND]) < k else _integrate_dynamic


# ============================================================================ Python side
_EVENT_TEXT = (
    "free length reached min_length = {:.6g} m at t = {:.6g} s",
    "free length reached total_length = {:.6g} m at t = {:.6g} s (beam fully deployed)",
    "tip deflection exceeded max_deflection_ratio = {:.6g} of L at t = {:.6g} s (small-deflection limit)",
    "mass matrix lost positive definiteness at t = {1:.6g} s (the second-order model left its validity domain; "
    "with quasi-static modes: or they did not converge, raise dynamic_modes)",
)


def _pack_drives(length, angle):
    dk = np.empty(2, dtype=np.int64)
    dp = np.zeros((2, 5))
    for j, d in enumerate((length, angle)):
        kind, par = encode_drive(d)
        dk[j], dp[j] = kind, par
    return dk, dp


def simulate_fast(model, length, angle, y0, t0, t_eval, rtol, atol, max_step, min_length, max_deflection_ratio,
                  chunk=400, dynamic_modes=None):
    """Compiled integration on the output grid ``t_eval``; returns the fields of a
    SimulationResult as a dict (see :func:`flexarm.simulate`, which calls this).

    ``y0`` is the ODE state [s_r, sdot_r, W, D] of the ``dynamic_modes`` integrated modes
    (default all); the outputs hold all k modes (the quasi-static ones with zero rates)."""
    import time

    from .simulate import reduce_state

    A_, B_, C_, E3, E5 = _tableau()
    sc, mats, vecs, zeta = model_arrays(model)
    sc[_LMIN], sc[_RATIO] = min_length, max_deflection_ratio
    n = model.n_dof
    nd = model.n_modes if dynamic_modes is None else int(dynamic_modes)
    sc[_ND], sc[_QSTOL] = nd, QS_TOL_FACTOR * rtol
    dk, dp = _pack_drives(length, angle)
    if y0.size != 2 * (nd + 2) + 2:
        raise ValueError(f"y0 must have 2 (dynamic_modes + 2) + 2 = {2 * (nd + 2) + 2} entries, got {y0.size}")
    Y = np.empty((t_eval.size, 2 * n + 2))
    QF = np.empty((t_eval.size, 2))
    y = np.array(y0, dtype=float)
    t = float(t0)
    written = 0
    nfev = 0
    h = 0.0
    status, message = 0, "The solver successfully reached the end of the integration interval."
    t_event = None
    integrate = _integrator(sc, model.n_modes)
    wall0 = time.perf_counter()
    try:
        start = 0
        while start < t_eval.size:
            stop = min(start + chunk, t_eval.size)
            Yc = Y[start:stop]
            Qc = QF[start:stop]
            nw, st, code, t_last, nf, h = integrate(y, t, t_eval[start:stop], rtol, atol, max_step, sc, mats, vecs,
                                                   zeta, dk, dp, A_, B_, C_, E3, E5, Yc, Qc, h)
            nfev += nf
            written = start + nw
            if st != 0:
                status = st
                if st == 1:
                    t_event = float(t_last)
                    param = (min_length, model.total_length, max_deflection_ratio, 0.0)[code]
                    message = _EVENT_TEXT[code].format(param, t_last)
                else:
                    message = f"integration failed at t = {t_last:.6g} s: required step size is less than spacing " \
                              "between numbers"
                break
            y = reduce_state(Y[stop - 1], n, nd + 2)
            t = float(t_eval[stop - 1])
            start = stop
            if start < t_eval.size and t_eval[start] <= t:
                start += 1
    except KeyboardInterrupt:
        status, message = 2, f"interrupted at t = {t:.6g} s; the result holds everything computed so far"
    wall = time.perf_counter() - wall0
    ts = t_eval[:written].copy()
    if status == 1 and written:
        ts[-1] = t_event  # the event row holds the state at the event time
    Yw = Y[:written]
    return dict(t=ts, s=Yw[:, :n], sdot=Yw[:, n:2 * n], work=Yw[:, 2 * n], dissipated=Yw[:, 2 * n + 1],
                force=QF[:written, 0].copy(), torque=QF[:written, 1].copy(), status=status, message=message,
                nfev=nfev, njev=0, nlu=0, wall_time=wall, t_event=t_event)


def _make_batch(quasi_static):
    """The parallel loop over the cases of :func:`simulate_batch`, one per integrator."""

    def batch(Y0, T0, t_outs, n_outs, rtol, atol, max_step, SC, mats, vecs, ZETA, DK, DP, A_, B_, C_, E3, E5, Yall,
              Qall, info):
        ncase = Y0.shape[0]
        for c in prange(ncase):
            if quasi_static:  # a closure constant: the other branch is pruned
                nw, st, code, tl, nf, h = _integrate_quasi_static(
                    Y0[c], T0[c], t_outs[c, :n_outs[c]], rtol, atol, max_step, SC[c], mats, vecs, ZETA[c], DK[c],
                    DP[c], A_, B_, C_, E3, E5, Yall[c], Qall[c], 0.0)
            else:
                nw, st, code, tl, nf, h = _integrate_dynamic(
                    Y0[c], T0[c], t_outs[c, :n_outs[c]], rtol, atol, max_step, SC[c], mats, vecs, ZETA[c], DK[c],
                    DP[c], A_, B_, C_, E3, E5, Yall[c], Qall[c], 0.0)
            info[c, 0] = nw
            info[c, 1] = st
            info[c, 2] = code
            info[c, 3] = tl
            info[c, 4] = nf

    return njit(parallel=True, cache=True)(_distinct(batch, quasi_static))


_batch_dynamic = _make_batch(False)
_batch_quasi_static = _make_batch(True)


def simulate_batch(models, lengths, angles, t_end, *, t_start=0.0, tip_deflection=None, q0=None, q_rate0=None,
                   output_step=None, rtol=1e-9, atol=1e-12, max_step=np.inf, min_length=None,
                   max_deflection_ratio=None, dynamic_modes="auto"):
    """Integrate many cases together on the compiled path, in parallel over the cores.

    Parameters
    ----------
    models : Model or sequence of Model
        One model for all cases or one per case; all with the same ``n_modes``.
    lengths, angles : drive or sequence of drives
        Built-in drives (see :func:`eligible`), one for all cases or one per case.
    t_end : float or sequence of float
        Final time per case [s].
    tip_deflection, q0, q_rate0 : per case or shared, as in :func:`flexarm.simulate`.
    output_step : float, optional
        Output spacing [s] shared by all cases (default: (max t_end - t_start)/1000).
    rtol, atol, max_step, min_length, max_deflection_ratio : as in :func:`flexarm.simulate`
        (``min_length`` as a fraction-free length [m] per case or shared).
    dynamic_modes : "auto", "all" or int
        As in :func:`flexarm.simulate` (chosen from ``models[0]``, shared by all cases).

    Returns
    -------
    list of SimulationResult
        One per case, identical (to the tolerance) to running each case with
        :func:`flexarm.simulate`. No Python work is done per case per step: the cases run in a
        numba ``prange`` loop over the cores (``NUMBA_NUM_THREADS``).
    """
    import time

    from .model import Model
    from .results import SimulationResult
    from .simulate import (DEFAULT_MAX_DEFLECTION_RATIO, DEFAULT_MIN_LENGTH_RATIO, _quasi_static_rates, initial_state,
                           reduce_state, select_dynamic_modes)

    if not AVAILABLE:
        raise RuntimeError("simulate_batch needs numba (pip install numba)")
    lens = [len(x) for x in (models, lengths, angles, t_end) if isinstance(x, (list, tuple, np.ndarray))]
    ncase = max(lens) if lens else 1
    if any(n != ncase for n in lens):
        raise ValueError(f"per-case arguments must all have the same length, got {sorted(set(lens))}")

    def per_case(x):
        return list(x) if isinstance(x, (list, tuple, np.ndarray)) else [x] * ncase

    from .simulate import _as_drive

    models = per_case(models)
    lengths = [_as_drive(d, "lengths") for d in per_case(lengths)]
    angles = [_as_drive(d, "angles") for d in per_case(angles)]
    t_ends = np.array(per_case(t_end), dtype=float)
    tips = per_case(tip_deflection)
    q0s = [None] * ncase if q0 is None else (list(q0) if np.ndim(q0) == 2 else [q0] * ncase)
    qd0s = [None] * ncase if q_rate0 is None else (list(q_rate0) if np.ndim(q_rate0) == 2 else [q_rate0] * ncase)
    k = models[0].n_modes
    for i, m in enumerate(models):
        if not isinstance(m, Model):
            raise ValueError(f"models[{i}] must be a flexarm.Model")
        if m.n_modes != k:
            raise ValueError(f"all models must have the same n_modes; models[{i}] has {m.n_modes}, models[0] {k}")
    for i, (a, b) in enumerate(zip(lengths, angles)):
        if encode_drive(a) is None or encode_drive(b) is None:
            raise ValueError(f"case {i}: simulate_batch takes built-in drives only (use flexarm.simulate otherwise)")
    if not np.all(np.isfinite(t_ends)) or np.any(t_ends <= t_start):
        raise ValueError("t_end must be finite and > t_start for every case")
    step = (t_ends.max() - t_start) / 1000.0 if output_step is None else float(output_step)
    if not step > 0:
        raise ValueError(f"output_step must be > 0, got {output_step!r}")
    n_out = np.floor((t_ends - t_start) / step + 1e-9).astype(np.int64) + 1
    extra = (t_start + (n_out - 1) * step) < t_ends - 1e-12 * np.maximum(1.0, np.abs(t_ends))
    n_out = n_out + extra
    nmax = int(n_out.max())
    t_outs = np.empty((ncase, nmax))
    for c in range(ncase):
        grid = np.minimum(t_start + step * np.arange(n_out[c]), t_ends[c])
        grid[-1] = t_ends[c]
        t_outs[c, :n_out[c]] = grid
        t_outs[c, n_out[c]:] = t_ends[c]
    nd = select_dynamic_modes(models[0], dynamic_modes)
    ny = 2 * (k + 2) + 2
    Y0 = np.empty((ncase, 2 * (nd + 2) + 2))
    SC = np.empty((ncase, N_SCALARS))
    ZETA = np.empty((ncase, k))
    DK = np.empty((ncase, 2), dtype=np.int64)
    DP = np.empty((ncase, 2, 5))
    ratio = DEFAULT_MAX_DEFLECTION_RATIO if max_deflection_ratio is None else float(max_deflection_ratio)
    mins = per_case(min_length)
    mats = vecs = None
    for c in range(ncase):
        m = models[c]
        Y0[c] = reduce_state(initial_state(m, lengths[c], angles[c], q0=q0s[c], q_rate0=qd0s[c],
                                      tip_deflection=tips[c], t0=t_start), k + 2, nd + 2)
        sc, mats_c, vecs_c, zeta = model_arrays(m)
        if mats is None:
            mats, vecs = mats_c, vecs_c
        lmin = DEFAULT_MIN_LENGTH_RATIO * m.total_length if mins[c] is None else float(mins[c])
        sc[_LMIN], sc[_RATIO], sc[_ND], sc[_QSTOL] = lmin, ratio, nd, QS_TOL_FACTOR * rtol
        SC[c], ZETA[c] = sc, zeta
        DK[c], DP[c] = _pack_drives(lengths[c], angles[c])
    A_, B_, C_, E3, E5 = _tableau()
    Yall = np.empty((ncase, nmax, ny))
    Qall = np.empty((ncase, nmax, 2))
    info = np.zeros((ncase, 5))
    T0 = np.full(ncase, float(t_start))
    wall0 = time.perf_counter()
    batch = _batch_quasi_static if nd < k else _batch_dynamic
    batch(Y0, T0, t_outs, n_out, float(rtol), float(atol), float(max_step), SC, mats, vecs, ZETA, DK, DP, A_, B_, C_,
           E3, E5, Yall, Qall, info)
    wall = time.perf_counter() - wall0
    n = k + 2
    results = []
    for c in range(ncase):
        nw, st, code, tl, nf = int(info[c, 0]), int(info[c, 1]), int(info[c, 2]), info[c, 3], int(info[c, 4])
        ts = t_outs[c, :nw].copy()
        if st == 1:
            param = (SC[c, _LMIN], models[c].total_length, ratio, 0.0)[code]
            msg = _EVENT_TEXT[code].format(param, tl)
            if nw:
                ts[-1] = tl
        elif st == -1:
            msg = f"integration failed at t = {tl:.6g} s: required step size is less than spacing between numbers"
        else:
            msg = "The solver successfully reached the end of the integration interval."
        Yw = Yall[c, :nw]
        sdot = Yw[:, n:2 * n].copy()
        _quasi_static_rates(ts, Yw[:, :n], sdot, nd)
        res = SimulationResult(
            model=models[c], t=ts, s=Yw[:, :n], sdot=sdot, work=Yw[:, 2 * n], dissipated=Yw[:, 2 * n + 1],
            force=Qall[c, :nw, 0].copy(), torque=Qall[c, :nw, 1].copy(), status=st, message=msg, nfev=nf, njev=0,
            nlu=0, method="DOP853", rtol=rtol, atol=atol, wall_time=wall / ncase, t_event=tl if st == 1 else None,
            backend="fast-batch")
        res.dynamic_modes = nd
        results.append(res)
    return results
