#!/usr/bin/env python
r"""Independent symbolic reference for the sliding/rotating flexible beam
(Al-Bedoor & Khulief, J. Sound Vib. 190(2), 1996), k = 2 modes.

Run from the repository root:   python tests/reference/sympy_derive.py
Writes tests/reference/sympy_k2.json (next to this file), or PATH with --out PATH.

Nothing is imported from src/; everything is derived here from the energies.

Route
-----
1.  Generalized coordinates s = (L, theta, q1, q2).  A material point of the
    free part sits at hub-frame abscissa X(t) with dX/dt = dL/dt (the beam
    slides as a whole).  Shape functions Y_i(X, L) = phi_i(X/L)/sqrt(rho L),
    phi_i an *undefined* sympy Function.  The material derivative dY_i/dt is
    obtained by sympy's chain rule on Y_i(X(t), L(t)) followed by the
    substitution dX/dt -> dL/dt and X -> xi L (xi in [0,1] fixed).  Spatial
    derivatives Y', Y'' come from differentiating Y_i(x, L) w.r.t. x.
    After differentiation phi_i(xi), phi_i'(xi), phi_i''(xi) are replaced by
    plain symbols P_i, D_i, DD_i (they are constants in time at fixed xi).
2.  Lagrangian = int_0^1 ell(xi; s, sdot) dxi + (closed-form parts):
      ell   = L * [ rho/2 |v|^2 - EI/2 (u'')^2
                    - rho/4 thd^2 (L^2 - x^2) (u')^2
                    - c_cons * me/2 thd^2 L (u')^2 ],   x = xi L,
      v     = (Ldot - thd u, du/dt + thd x)
      rigid part (x in [L-Lt, 0], u=0) integrated with sympy.integrate,
      tip mass: xi -> 1 (P_i -> phi_i(1), D_i -> phi_i'(1)),
      hub 1/2 Jh thd^2, gravity V_g (sympy.integrate), and
      c_paper * me thd^2 L^2 u'(L)^2.
    c_paper / c_cons in {0,1} select the tip-stiffening option.
3.  Because the xi-limits are fixed, the Euler-Lagrange operator
    d/dt(d/d sdot) - d/ds is applied to the integrand (and separately to the
    closed-form part).  M_eff = d(EL)/d(sddot), bias = EL|_{sddot=0}
    (so M_eff sddot + bias = Q).  V_r depends on thd, so its
    -d^2 V_r/d thd^2 contribution lands automatically in M_eff[theta,theta].
4.  Integrands are lambdified (modules='mpmath', cse) and integrated over
    xi in [0,1] with Gauss-Legendre quadrature at mp.dps = 30.  phi_i,
    phi_i', phi_i'' are evaluated from closed forms in mpmath with
    eps_i = roots of 1 + cos(e) cosh(e) = 0 (mpmath.findroot, dps 30).
    Accuracy is estimated by comparing a 24-point and a 48-point rule; a
    double-precision (numpy) evaluation is also compared.
5.  Self-checks (printed): orthonormality of phi_i and of phi_i'' (eps^4),
    eigen-frequencies, symmetry of M_eff, closed-form modal reconstruction
    of the centrifugal terms (stiffness K_r, softening, M_eff[theta,theta]),
    an independent finite-difference Euler-Lagrange check of M_eff and bias
    computed straight from the numerically integrated Lagrangian, and the
    energy identity d/dt(T + V_s + V_g - V_r) = sdot . (M_eff sddot + bias).
"""
import json
import os
import sys
import time

import mpmath as mp
import numpy as np
import sympy as sp

T0 = time.time()
mp.mp.dps = 30
K = 2
HERE = os.path.dirname(os.path.abspath(__file__))
# optional output path (default: next to this file), e.g. a temporary file for the test that
# checks the stored reference regenerates without overwriting it: --out PATH
OUT = os.path.join(HERE, "sympy_k2.json")
if "--out" in sys.argv[1:]:
    OUT = os.path.abspath(sys.argv[sys.argv.index("--out") + 1])

# ----------------------------------------------------------------------------
# 1. symbolic derivation
# ----------------------------------------------------------------------------
t = sp.Symbol("t", real=True)
xi = sp.Symbol("xi", real=True)
x_sym = sp.Symbol("x", real=True)
rho, EI, Jh, me, g, Lt = sp.symbols("rho EI Jh me g Lt", positive=True)
c_pap, c_con = sp.symbols("c_paper c_consistent", real=True)

Lf = sp.Function("L", real=True)(t)
thf = sp.Function("theta", real=True)(t)
qf = [sp.Function(f"q{i+1}", real=True)(t) for i in range(K)]
coords = [Lf, thf] + qf
phis = [sp.Function(f"phi{i+1}", real=True) for i in range(K)]

P = sp.symbols(f"P1:{K+1}", real=True)      # phi_i(xi)
D = sp.symbols(f"D1:{K+1}", real=True)      # phi_i'(xi)
DD = sp.symbols(f"DD1:{K+1}", real=True)    # phi_i''(xi)
PT = sp.symbols(f"PT1:{K+1}", real=True)    # phi_i(1)
DT = sp.symbols(f"DT1:{K+1}", real=True)    # phi_i'(1)


def phi_to_symbols(expr):
    """Replace phi_i(xi) and its xi-derivatives by plain symbols."""
    expr = expr.doit()
    rep = {}
    for i, f in enumerate(phis):
        rep[sp.Derivative(f(xi), (xi, 2))] = DD[i]
        rep[sp.Derivative(f(xi), xi)] = D[i]
    expr = expr.subs(rep)
    expr = expr.subs({f(xi): P[i] for i, f in enumerate(phis)})
    assert not expr.has(*[f for f in phis]), expr
    return expr


Xf = sp.Function("X", real=True)(t)   # hub-frame abscissa of a material point
Y_mat, dYdt, Yp, Ypp = [], [], [], []
for i, f in enumerate(phis):
    Yi_t = f(Xf / Lf) / sp.sqrt(rho * Lf)
    dYi = sp.diff(Yi_t, t).subs(sp.Derivative(Xf, t), sp.Derivative(Lf, t))
    dYi = dYi.subs(Xf, xi * Lf).doit()
    Y_mat.append(phi_to_symbols(Yi_t.subs(Xf, xi * Lf)))
    dYdt.append(phi_to_symbols(sp.simplify(dYi)))
    Yx = f(x_sym / Lf) / sp.sqrt(rho * Lf)
    Yp.append(phi_to_symbols(sp.diff(Yx, x_sym).subs(x_sym, xi * Lf)))
    Ypp.append(phi_to_symbols(sp.diff(Yx, x_sym, 2).subs(x_sym, xi * Lf)))

# sanity: the chain-rule result equals the paper's eq (10-12) form
Ld_ = sp.Derivative(Lf, t)
for i in range(K):
    paper = (Ld_ / Lf) * (-Y_mat[i] / 2 + Yp[i] * (Lf - xi * Lf))
    assert sp.simplify(dYdt[i] - paper) == 0
print("[derive] dY_i/dt from chain rule == (Ldot/L)(-Y/2 + Y'(L-x))  OK")

thd = sp.Derivative(thf, t)
Ld = sp.Derivative(Lf, t)
qd = [sp.Derivative(qi, t) for qi in qf]
xx = xi * Lf
u = sum(Y_mat[i] * qf[i] for i in range(K))
ud = sum(Y_mat[i] * qd[i] + dYdt[i] * qf[i] for i in range(K))
up = sum(Yp[i] * qf[i] for i in range(K))
upp = sum(Ypp[i] * qf[i] for i in range(K))
v1 = Ld - thd * u
v2 = ud + thd * xx

# --- integrand over xi (dx = L dxi) ---
T_free_i = Lf * rho / 2 * (v1**2 + v2**2)
Vs_i = Lf * EI / 2 * upp**2
Vr_free_i = Lf * rho / 4 * thd**2 * (Lf**2 - xx**2) * up**2
Vr_cons_i = Lf * c_con * me / 2 * thd**2 * Lf * up**2
ell = T_free_i - Vs_i - Vr_free_i - Vr_cons_i

# --- closed-form parts ---
tip = {xi: 1}
tip.update({P[i]: PT[i] for i in range(K)})
tip.update({D[i]: DT[i] for i in range(K)})
uT, udT, upT = [sp.sympify(e).subs(tip) for e in (u, ud, up)]
assert not any(e.has(xi) or e.has(*DD) for e in (uT, udT, upT))
v1e = Ld - thd * uT
v2e = udT + thd * Lf
T_tip = me / 2 * (v1e**2 + v2e**2)
T_rigid = sp.integrate(rho / 2 * (Ld**2 + thd**2 * x_sym**2), (x_sym, Lf - Lt, 0))
T_hub = Jh / 2 * thd**2
V_g = sp.integrate(rho * g * x_sym * sp.sin(thf), (x_sym, Lf - Lt, Lf)) + me * g * Lf * sp.sin(thf)
Vr_tip_paper = c_pap * me * thd**2 * Lf**2 * upT**2
lag0 = T_rigid + T_tip + T_hub - V_g - Vr_tip_paper
assert sp.simplify(T_rigid - (rho / 2 * (Lt - Lf) * Ld**2
                              + rho / 6 * thd**2 * (Lt - Lf)**3)) == 0


def euler_lagrange(lag):
    return [sp.diff(sp.diff(lag, sp.Derivative(c, t)), t) - sp.diff(lag, c) for c in coords]


sv = sp.symbols("L theta q1 q2", real=True)
vv = sp.symbols("Ld thd qd1 qd2", real=True)
av = sp.symbols("Ldd thdd qdd1 qdd2", real=True)


def to_plain(expr):
    rep2 = {sp.Derivative(c, (t, 2)): a for c, a in zip(coords, av)}
    rep1 = {sp.Derivative(c, t): v for c, v in zip(coords, vv)}
    rep0 = {c: s for c, s in zip(coords, sv)}
    expr = sp.sympify(expr).subs(rep2).subs(rep1).subs(rep0)
    assert not expr.has(t)
    return expr


t1 = time.time()
EL_int = [sp.expand(to_plain(e)) for e in euler_lagrange(ell)]
EL_0 = [sp.expand(to_plain(e)) for e in euler_lagrange(lag0)]
M_int = [[sp.diff(EL_int[j], av[k]) for k in range(4)] for j in range(4)]
M_0 = [[sp.diff(EL_0[j], av[k]) for k in range(4)] for j in range(4)]
zero_a = {a: 0 for a in av}
B_int = [EL_int[j].subs(zero_a) for j in range(4)]
B_0 = [EL_0[j].subs(zero_a) for j in range(4)]
# linearity in accelerations
for j in range(4):
    for k in range(4):
        assert not M_int[j][k].has(*av) and not M_0[j][k].has(*av)
print(f"[derive] Euler-Lagrange done in {time.time()-t1:.1f} s; "
      f"integrand ops ~ {sum(sp.count_ops(e) for e in EL_int)}")

E_int = [to_plain(e) for e in (T_free_i, Vs_i, Vr_free_i + Vr_cons_i)]
E_0 = [to_plain(e) for e in (T_rigid + T_tip + T_hub, V_g, Vr_tip_paper)]
L_int = to_plain(ell)
L_0 = to_plain(lag0)

params = (Lt, rho, EI, Jh, me, g, c_pap, c_con)
state = sv + vv
pt_args = (xi,) + P + D + DD
tip_args = PT + DT

flat_int = [M_int[j][k] for j in range(4) for k in range(4)] + B_int + E_int + [L_int]
flat_0 = [M_0[j][k] for j in range(4) for k in range(4)] + B_0 + E_0 + [L_0]
args_int = pt_args + state + params
args_0 = tip_args + state + params
f_int_mp = sp.lambdify(args_int, flat_int, modules="mpmath", cse=True)
f_0_mp = sp.lambdify(args_0, flat_0, modules="mpmath", cse=True)
f_int_np = sp.lambdify(args_int, flat_int, modules="numpy", cse=True)
f_0_np = sp.lambdify(args_0, flat_0, modules="numpy", cse=True)
f_Lint_mp = sp.lambdify(args_int, L_int, modules="mpmath", cse=True)
f_L0_mp = sp.lambdify(args_0, L_0, modules="mpmath", cse=True)
NM = 16
IB = slice(16, 20)
IE = slice(20, 23)

# ----------------------------------------------------------------------------
# 2. shape functions in mpmath
# ----------------------------------------------------------------------------
eps = [mp.findroot(lambda e: 1 + mp.cos(e) * mp.cosh(e), g0) for g0 in (1.875, 4.694)][:K]
sig = [(mp.cosh(b) + mp.cos(b)) / (mp.sinh(b) + mp.sin(b)) for b in eps]


def phi_mp(i, z, d=0):
    b, s = eps[i], sig[i]
    bz = b * z
    if d == 0:
        return mp.cosh(bz) - mp.cos(bz) - s * (mp.sinh(bz) - mp.sin(bz))
    if d == 1:
        return b * (mp.sinh(bz) + mp.sin(bz) - s * (mp.cosh(bz) - mp.cos(bz)))
    if d == 2:
        return b**2 * (mp.cosh(bz) + mp.cos(bz) - s * (mp.sinh(bz) + mp.sin(bz)))
    if d == 3:
        return b**3 * (mp.sinh(bz) - mp.sin(bz) - s * (mp.cosh(bz) + mp.cos(bz)))
    raise ValueError


def gauss_legendre_01(n):
    """n-point Gauss-Legendre nodes/weights on [0,1] at current mp precision."""
    xs0 = np.polynomial.legendre.leggauss(n)[0]
    nodes, weights = [], []
    for x0 in xs0:
        r = mp.findroot(lambda z: mp.legendre(n, z), mp.mpf(x0))
        # exact derivative via recurrence: P_n'(x) = n (x P_n - P_{n-1})/(x^2-1)
        dp = n * (r * mp.legendre(n, r) - mp.legendre(n - 1, r)) / (r**2 - 1)
        w = 2 / ((1 - r**2) * dp**2)
        nodes.append((r + 1) / 2)
        weights.append(w / 2)
    return nodes, weights


RULES = {}
for n in (24, 48):
    nd, wt = gauss_legendre_01(n)
    shp = [tuple([z] + [phi_mp(i, z, 0) for i in range(K)] + [phi_mp(i, z, 1) for i in range(K)]
                 + [phi_mp(i, z, 2) for i in range(K)]) for z in nd]
    RULES[n] = (wt, shp)
TIP = tuple([phi_mp(i, 1, 0) for i in range(K)] + [phi_mp(i, 1, 1) for i in range(K)])


def quad_mp(fun, n, *rest):
    wt, shp = RULES[n]
    acc = None
    for w, pts in zip(wt, shp):
        val = fun(*pts, *rest)
        if isinstance(val, list):
            acc = [w * v for v in val] if acc is None else [a + w * v for a, v in zip(acc, val)]
        else:
            acc = w * val if acc is None else acc + w * val
    return acc


def evaluate_mp(st, par, n=48):
    """Return M (4x4 mp matrix), bias (4), [T, Vs, Vg, Vr], Lagrangian."""
    vi = quad_mp(f_int_mp, n, *st, *par)
    v0 = f_0_mp(*TIP, *st, *par)
    tot = [a + b for a, b in zip(vi, v0)]
    M = mp.matrix(4, 4)
    for j in range(4):
        for k in range(4):
            M[j, k] = tot[4 * j + k]
    bias = tot[IB]
    Tfree, Vs, Vr_free = vi[IE]
    T0_, Vg, Vr_tip = v0[IE]
    # note: E_int = (T_free, V_s, V_r free+consistent tip), E_0 = (T_rigid+tip+hub, V_g, V_r paper tip)
    en = [Tfree + T0_, Vs, Vg, Vr_free + Vr_tip]
    return M, bias, en, tot[-1]


XG, WG = np.polynomial.legendre.leggauss(40)
XG = (XG + 1) / 2
WG = WG / 2


def phi_np(i, z, d):
    b, s = float(eps[i]), float(sig[i])
    bz = b * z
    return [np.cosh(bz) - np.cos(bz) - s * (np.sinh(bz) - np.sin(bz)),
            b * (np.sinh(bz) + np.sin(bz) - s * (np.cosh(bz) - np.cos(bz))),
            b**2 * (np.cosh(bz) + np.cos(bz) - s * (np.sinh(bz) + np.sin(bz)))][d]


SHP_NP = [XG] + [phi_np(i, XG, d) for d in range(3) for i in range(K)]
TIP_NP = [float(v) for v in TIP]


def evaluate_np(st, par):
    vals = f_int_np(*SHP_NP, *st, *par)
    vi = [np.sum(WG * np.broadcast_to(v, XG.shape)) for v in vals]
    v0 = f_0_np(*TIP_NP, *st, *par)
    tot = [a + b for a, b in zip(vi, v0)]
    M = np.array(tot[:16]).reshape(4, 4)
    bias = np.array(tot[IB])
    en = [vi[20] + v0[20], vi[21], v0[21], vi[22] + v0[22]]
    return M, bias, np.array(en), tot[-1]


# ----------------------------------------------------------------------------
# 3. self-checks on shape functions
# ----------------------------------------------------------------------------
print("\n[check] eigenvalues eps_i:", [mp.nstr(e, 20) for e in eps])
print("        residual 1+cos cosh:", [mp.nstr(1 + mp.cos(e) * mp.cosh(e), 3) for e in eps])
print("        clamped-free BCs phi(0), phi'(0), phi''(1), phi'''(1):")
for i in range(K):
    print(f"          mode {i+1}:", [mp.nstr(phi_mp(i, 0, 0), 3), mp.nstr(phi_mp(i, 0, 1), 3),
                                     mp.nstr(phi_mp(i, 1, 2), 3), mp.nstr(phi_mp(i, 1, 3), 3)])
wt, shp = RULES[48]
G = [[mp.fsum(w * p[1 + i] * p[1 + j] for w, p in zip(wt, shp)) for j in range(K)] for i in range(K)]
G2 = [[mp.fsum(w * p[1 + 2 * K + i] * p[1 + 2 * K + j] for w, p in zip(wt, shp)) / eps[i]**2 / eps[j]**2
       for j in range(K)] for i in range(K)]
orth_err = max(abs(G[i][j] - (1 if i == j else 0)) for i in range(K) for j in range(K))
orth2_err = max(abs(G2[i][j] - (1 if i == j else 0)) for i in range(K) for j in range(K))
print(f"[check] max |int phi_i phi_j - delta_ij|            = {mp.nstr(orth_err, 3)}")
print(f"[check] max |int phi_i'' phi_j''/(e_i^2 e_j^2) - d_ij| = {mp.nstr(orth2_err, 3)}")
CHECKS = {"orthonormality_err": float(orth_err), "phi2_orthogonality_err": float(orth2_err)}


# ----------------------------------------------------------------------------
# 4. cases and states
# ----------------------------------------------------------------------------
def mkcase(name, Ltot, rh, ei, jh, m_e, grav, tipopt):
    return {"name": name, "params": {"total_length": Ltot, "mass_per_length": rh,
                                     "flexural_rigidity": ei, "hub_inertia": jh,
                                     "tip_mass": m_e, "gravity": grav, "n_modes": K,
                                     "tip_stiffening": tipopt}}


CASES = [
    mkcase("A_paper_beam_no_tip_no_gravity", 3.657, 4.015, 756.65, 0.5, 0.0, 0.0, "paper"),
    mkcase("B_paper_beam_tip_gravity_paper", 3.657, 4.015, 756.65, 0.5, 2.0, 9.81, "paper"),
    mkcase("C_paper_beam_tip_gravity_consistent", 3.657, 4.015, 756.65, 0.5, 2.0, 9.81, "consistent"),
    mkcase("D_long_beam_tip_gravity_paper", 10.0, 1.2, 14000.0, 2.0, 0.5, 9.81, "paper"),
]
NSTATES = 4


def par_tuple(p):
    cp = 1 if p["tip_stiffening"] == "paper" else 0
    return tuple(mp.mpf(v) for v in (p["total_length"], p["mass_per_length"], p["flexural_rigidity"],
                                     p["hub_inertia"], p["tip_mass"], p["gravity"], cp, 1 - cp))


def draw_state(seed, Ltot):
    rng = np.random.default_rng(seed)
    L = rng.uniform(0.2 * Ltot, 0.95 * Ltot)
    th = rng.uniform(-np.pi, np.pi)
    q = 1e-2 * rng.normal(size=K)
    Ld_ = rng.normal()
    thd_ = rng.normal()
    qd_ = rng.normal(size=K)
    s = [float(L), float(th)] + [float(v) for v in q]
    sd = [float(Ld_), float(thd_)] + [float(v) for v in qd_]
    return s, sd


def modal_mats(L, par):
    """Closed-form-by-modes matrices, built without the Lagrangian:
    K_s = diag(eps^4) EI/(rho L^4),  K_r (V_r = 1/2 thd^2 q^T K_r q),
    Y(L) vector, int rho x Y_i dx."""
    Ltot, rh, ei, jh, m_e, grav, cp, cc = par
    wt, shp = RULES[48]
    Ks = mp.matrix(K, K)
    Kr = mp.matrix(K, K)
    Sx = mp.matrix(K, 1)
    for i in range(K):
        Ks[i, i] = ei * eps[i]**4 / (rh * L**4)
        Sx[i] = mp.fsum(w * p[0] * L * p[1 + i] for w, p in zip(wt, shp)) * L * rh / mp.sqrt(rh * L)
        for j in range(K):
            # Y_i' = phi_i'/(L sqrt(rho L)), dx = L dxi
            I1 = mp.fsum(w * (1 - p[0]**2) * p[1 + K + i] * p[1 + K + j] for w, p in zip(wt, shp))
            I2 = mp.fsum(w * p[1 + K + i] * p[1 + K + j] for w, p in zip(wt, shp))
            fac = 1 / (L**2 * rh * L) * L           # Y_i'Y_j' dx factor
            Kr[i, j] = (rh / 2 * L**2 * I1 * fac
                        + cc * m_e * L * I2 * fac
                        + cp * 2 * m_e * L**2 * TIP[K + i] * TIP[K + j] / (L**2 * rh * L))
    YL = mp.matrix(K, 1)
    for i in range(K):
        YL[i] = TIP[i] / mp.sqrt(rh * L)
    return Ks, Kr, YL, Sx


def fd_euler_lagrange(st, par):
    """Independent numerical E-L: M = d2Lag/dsdot2, bias = d2Lag/dsdot ds . sdot - dLag/ds
    (Lag evaluated by quadrature of the *Lagrangian* only), central differences with
    h = 1e-12 at 50 digits (the 24-point rule is a fixed functional, so FD of it is exact
    up to O(h^2))."""
    with mp.workdps(50):
        return _fd_el(st, par, mp.mpf("1e-12"))


def _fd_el(st, par, h):
    def lag(z):
        return quad_mp(f_Lint_mp, 24, *z, *par) + f_L0_mp(*TIP, *z, *par)
    z0 = [mp.mpf(v) for v in st]
    n = 4

    def sh(z, idx, d):
        z = list(z)
        for i_, d_ in zip(idx, d):
            z[i_] += d_
        return z
    M = mp.matrix(n, n)
    C = mp.matrix(n, n)   # d2 Lag / d sdot_j d s_k
    gs = mp.matrix(n, 1)
    for j in range(n):
        for k in range(n):
            a, b = n + j, n + k
            M[j, k] = (lag(sh(z0, [a, b], [h, h])) - lag(sh(z0, [a, b], [h, -h]))
                       - lag(sh(z0, [a, b], [-h, h])) + lag(sh(z0, [a, b], [-h, -h]))) / (4 * h * h)
            a, b = n + j, k
            C[j, k] = (lag(sh(z0, [a, b], [h, h])) - lag(sh(z0, [a, b], [h, -h]))
                       - lag(sh(z0, [a, b], [-h, h])) + lag(sh(z0, [a, b], [-h, -h]))) / (4 * h * h)
        gs[j] = (lag(sh(z0, [j], [h])) - lag(sh(z0, [j], [-h]))) / (2 * h)
    sd = mp.matrix(z0[n:])
    bias = C * sd - gs
    return M, bias


results = []
max_sym = mp.mpf(0)
max_quad = mp.mpf(0)
max_np = 0.0
max_fd_M = mp.mpf(0)
max_fd_b = mp.mpf(0)
max_modal = mp.mpf(0)
max_energy_id = 0.0
for ci, case in enumerate(CASES):
    par = par_tuple(case["params"])
    parf = tuple(float(v) for v in par)
    Ltot = case["params"]["total_length"]
    Ltot_m, rh, ei, jh, m_e, grav, cp, cc = par
    out = dict(case)
    out["states"] = []
    print(f"\n=== case {case['name']}  (tip option {case['params']['tip_stiffening']})")
    om = [float(e**2 * mp.sqrt(ei / (rh * Ltot_m**4))) for e in eps]
    print(f"[check] omega_i = eps_i^2 sqrt(EI/(rho L^4)) at L=Lt: {om} rad/s")
    for si in range(NSTATES):
        seed = 1000 * (ci + 1) + si
        s, sd = draw_state(seed, Ltot)
        st = tuple(mp.mpf(v) for v in s + sd)
        M, bias, en, lag_val = evaluate_mp(st, par, 48)
        M24, bias24, en24, _ = evaluate_mp(st, par, 24)
        # quadrature-rule convergence (relative to entry scale)
        scaleM = max(abs(M[j, k]) for j in range(4) for k in range(4))
        scaleb = max(abs(b) for b in bias)
        dq = max([abs(M[j, k] - M24[j, k]) / scaleM for j in range(4) for k in range(4)]
                 + [abs(a - b) / scaleb for a, b in zip(bias, bias24)]
                 + [abs(a - b) / max(abs(a), mp.mpf(1e-300)) for a, b in zip(en, en24) if a != 0])
        max_quad = max(max_quad, dq)
        sym = max(abs(M[j, k] - M[k, j]) for j in range(4) for k in range(4)) / scaleM
        max_sym = max(max_sym, sym)
        # double precision cross-check
        Mn, bn, enn, _ = evaluate_np(tuple(s + sd), parf)
        Mm = np.array([[float(M[j, k]) for k in range(4)] for j in range(4)])
        bm = np.array([float(b) for b in bias])
        dn = max(np.max(np.abs(Mn - Mm)) / float(scaleM), np.max(np.abs(bn - bm)) / float(scaleb))
        max_np = max(max_np, dn)

        # ---- centrifugal / modal reconstruction checks (independent formulas) ----
        L = st[0]
        q = mp.matrix(st[2:4])
        thdv = st[5]
        Ks, Kr, YL, Sx = modal_mats(L, par)
        Vr_modal = thdv**2 / 2 * (q.T * Kr * q)[0]
        Vs_modal = (q.T * Ks * q)[0] / 2
        uL = (YL.T * q)[0]
        # M_theta_theta = Jh + rho(L^3+(Lt-L)^3)/3 + |q|^2 + me(L^2+u(L)^2) - q^T K_r q
        Mtt_modal = (jh + rh * (L**3 + (Ltot_m - L)**3) / 3 + (q.T * q)[0]
                     + m_e * (L**2 + uL**2) - (q.T * Kr * q)[0])
        # M_qq = I + me Y(L) Y(L)^T ; M_theta,q_i = int rho x Y_i + me L Y_i(L)
        Mqq_modal = mp.eye(K) + m_e * YL * YL.T
        Mtq_modal = Sx + m_e * L * YL
        # bias_q at Ldot = qdot = 0 : [K_s + thd^2 (K_r - I - me Y Y^T)] q
        st0 = (st[0], st[1], st[2], st[3], mp.mpf(0), thdv, mp.mpf(0), mp.mpf(0))
        _, bias0, _, _ = evaluate_mp(st0, par, 48)
        bq_modal = (Ks + thdv**2 * (Kr - Mqq_modal)) * q
        # bias_q at thd=Ldot=qdot=0 is pure bending K_s q ; bias_L, bias_theta = gravity
        rel = lambda a, b: abs(a - b) / max(abs(b), mp.mpf(1e-30))
        errs = [rel(en[3], Vr_modal), rel(en[1], Vs_modal), rel(M[1, 1], Mtt_modal)]
        errs += [abs(M[2 + i, 2 + j] - Mqq_modal[i, j]) for i in range(K) for j in range(K)]
        errs += [rel(M[1, 2 + i], Mtq_modal[i]) for i in range(K)]
        errs += [abs(bias0[2 + i] - bq_modal[i]) / max(abs(b) for b in bq_modal) for i in range(K)]
        Vg_closed = (rh * grav * mp.sin(st[1]) * (L**2 - (L - Ltot_m)**2) / 2
                     + m_e * grav * L * mp.sin(st[1]))
        if grav != 0:
            errs.append(rel(en[2], Vg_closed))
        modal_err = max(errs)
        max_modal = max(max_modal, modal_err)

        # ---- finite-difference Euler-Lagrange check (first state of each case) ----
        if si == 0:
            Mfd, bfd = fd_euler_lagrange(st, par)
            eM = max(abs(M[j, k] - Mfd[j, k]) for j in range(4) for k in range(4)) / scaleM
            eb = max(abs(bias[j] - bfd[j]) for j in range(4)) / scaleb
            max_fd_M = max(max_fd_M, eM)
            max_fd_b = max(max_fd_b, eb)
            print(f"[check] FD Euler-Lagrange vs symbolic: rel err M {mp.nstr(eM, 3)}, bias {mp.nstr(eb, 3)}")

        # ---- energy identity: dh/dt = sdot.(M sddot + bias), h = T+Vs+Vg-Vr ----
        rng2 = np.random.default_rng(seed + 7)
        sdd = rng2.normal(size=4)
        sv_ = np.array(s)
        sdv = np.array(sd)

        def h_at(tau):
            z = tuple(sv_ + tau * sdv + 0.5 * tau**2 * sdd) + tuple(sdv + tau * sdd)
            e = evaluate_np(z, parf)[2]
            return e[0] + e[1] + e[2] - e[3]
        dt_ = 1e-4
        dh = (-h_at(2 * dt_) + 8 * h_at(dt_) - 8 * h_at(-dt_) + h_at(-2 * dt_)) / (12 * dt_)
        power = float(sdv @ (Mm @ sdd + bm))
        eid = abs(dh - power) / max(abs(power), 1e-300, np.abs(sdv) @ (np.abs(Mm) @ np.abs(sdd) + np.abs(bm)))
        max_energy_id = max(max_energy_id, eid)

        print(f"  state seed {seed}: s={[round(v, 5) for v in s]}  sym {mp.nstr(sym, 2)}  "
              f"quad24/48 {mp.nstr(dq, 2)}  np {dn:.1e}  modal {mp.nstr(modal_err, 2)}  "
              f"energy-id {eid:.1e}")
        out["states"].append({
            "seed": seed, "s": s, "sdot": sd,
            "M_eff": [[float(M[j, k]) for k in range(4)] for j in range(4)],
            "bias": [float(b) for b in bias],
            "T": float(en[0]), "V_s": float(en[1]), "V_g": float(en[2]), "V_r": float(en[3]),
        })
    results.append(out)

# centrifugal sanity: K_r positive definite, scales like thd^2; paper vs consistent at one L
par_B, par_C = par_tuple(CASES[1]["params"]), par_tuple(CASES[2]["params"])
Lc = mp.mpf("2.5")
_, KrB, _, _ = modal_mats(Lc, par_B)
_, KrC, _, _ = modal_mats(Lc, par_C)
_, KrA, _, _ = modal_mats(Lc, par_tuple(CASES[0]["params"]))
eigA = mp.eigsy(KrA)[0]
print("\n[check] centrifugal stiffness K_r (V_r = 1/2 thd^2 q^T K_r q) at L=2.5:")
print("        case A (no tip):", [[mp.nstr(KrA[i, j], 12) for j in range(K)] for i in range(K)],
      " eigenvalues", [mp.nstr(e, 8) for e in eigA], "(positive-definite)")
print("        case B tip 'paper' extra:", [[mp.nstr(KrB[i, j] - KrA[i, j], 12) for j in range(K)] for i in range(K)])
print("        case C tip 'consistent' extra:", [[mp.nstr(KrC[i, j] - KrA[i, j], 12) for j in range(K)] for i in range(K)])
# thd-scaling of the V_r entries in the symbolic bias: bias_q(thd) - bias_q(0) quadratic in thd
st_ = (Lc, mp.mpf("0.3"), mp.mpf("0.01"), mp.mpf("-0.004"), mp.mpf(0), mp.mpf(0), mp.mpf(0), mp.mpf(0))
b_0 = evaluate_mp(st_, par_B)[1]
b_1 = evaluate_mp(st_[:5] + (mp.mpf(1),) + st_[6:], par_B)[1]
b_2 = evaluate_mp(st_[:5] + (mp.mpf(2),) + st_[6:], par_B)[1]
quad_ratio = [(b_2[i] - b_0[i]) / (b_1[i] - b_0[i]) for i in (2, 3)]
print("[check] (bias_q(thd=2)-bias_q(0))/(bias_q(thd=1)-bias_q(0)) =",
      [mp.nstr(r, 15) for r in quad_ratio], "(expect 4: centrifugal terms ~ thd^2)")
# M_eff[theta,theta] - its value without V_r equals -q^T K_r q: check V_r enters M_tt
parB_noVr = par_B[:6] + (mp.mpf(0), mp.mpf(0))
st_m = (Lc, mp.mpf("0.3"), mp.mpf("0.01"), mp.mpf("-0.004"), mp.mpf("0.2"), mp.mpf("0.7"),
        mp.mpf("0.1"), mp.mpf("0.3"))
dMtt = evaluate_mp(st_m, par_B)[0][1, 1] - evaluate_mp(st_m, parB_noVr)[0][1, 1]
qv = mp.matrix(st_m[2:4])
print("[check] tip-paper V_r contribution to M_tt:", mp.nstr(dMtt, 15),
      " vs -2 me L^2 u'(L)^2 =", mp.nstr(-2 * par_B[4] * Lc**2 * (sum(TIP[K + i] * qv[i] for i in range(K))
                                                                 / (Lc * mp.sqrt(par_B[1] * Lc)))**2, 15))

print("\n=========== summary ===========")
print(f"max rel asymmetry of M_eff               : {mp.nstr(max_sym, 3)}")
print(f"max rel change 24- vs 48-pt Gauss rule   : {mp.nstr(max_quad, 3)}")
print(f"max rel diff mpmath vs float64 numpy      : {max_np:.2e}")
print(f"max rel err modal/centrifugal reconstruct : {mp.nstr(max_modal, 3)}")
print(f"max rel err FD Euler-Lagrange (M, bias)   : {mp.nstr(max_fd_M, 3)}, {mp.nstr(max_fd_b, 3)}")
print(f"max rel err energy identity (float64 FD)  : {max_energy_id:.2e}")

acc = float(max_quad)
doc = {
    "description": (
        "Independent sympy reference for Al-Bedoor & Khulief (1996) sliding+rotating beam, k=2 modes. "
        "Lagrangian = T_b + T_e + T_h - V_s - V_g - V_r; Euler-Lagrange applied symbolically to the xi-integrand "
        "(x = xi L, fixed limits) plus closed-form rigid/tip/hub/gravity parts; integrals by Gauss-Legendre "
        "(48 pts) in mpmath at 30 digits with phi_i from mpmath roots of 1+cos e cosh e=0. "
        f"Quadrature convergence (24 vs 48 pts) max rel {acc:.1e} (mpmath, 30 digits); mpmath vs an "
        f"independent float64 numpy evaluation agree to {max_np:.1e}. Values are stored as float64, so the "
        "achieved accuracy is at the float64 rounding level (~1e-16 relative to each entry's scale, "
        "entries much smaller than the row/matrix scale carry that absolute error). "
        "States: rng=numpy.random.default_rng(seed); draws in order L=uniform(0.2Lt,0.95Lt), "
        "theta=uniform(-pi,pi), q=1e-2*normal(size=2), Ldot=normal(), thetadot=normal(), qdot=normal(size=2). "
        "T = T_b+T_e+T_h (kinetic incl. rigid part behind hub), V_r includes the selected tip option. "
        f"Self-checks: M_eff symmetric to {float(max_sym):.1e}; FD Euler-Lagrange agreement "
        f"{float(max(max_fd_M, max_fd_b)):.1e}; modal/centrifugal reconstruction {float(max_modal):.1e}."),
    "state_order": ["L", "theta", "q1", "q2"],
    "convention": "M_eff(s) sddot + bias(s, sdot) = Q",
    "eps": [mp.nstr(e, 25) for e in eps],
    "cases": results,
}
with open(OUT, "w") as fh:
    json.dump(doc, fh, indent=1)
print(f"\nwrote {OUT}")
print(f"total run time {time.time()-T0:.1f} s")
