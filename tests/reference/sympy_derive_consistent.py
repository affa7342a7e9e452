#!/usr/bin/env python
r"""Independent symbolic reference for the *consistent second-order* model of the
sliding/rotating flexible beam (Al-Bedoor & Khulief 1996 kinematics plus axial
foreshortening), k = 2 modes.

Run from the repository root:   python tests/reference/sympy_derive_consistent.py
Writes tests/reference/sympy_consistent_k2.json (next to this file), or PATH with --out PATH.

Nothing is imported from src/; everything is derived here from the energies.
Conventions (coordinates, shapes, material motion, quadrature) follow
tests/reference/sympy_derive.py.

Route
-----
1.  s = (L, theta, q1, q2).  Y_i(X, L) = phi_i(X/L)/sqrt(rho L); a material point
    has dX/dt = dL/dt.  Axial foreshortening
        w(X) = -1/2 int_0^X (u')^2 = -(1/(2 rho L^2)) sum_ij q_i q_j H_ij(X/L),
    H_ij an *undefined* function with dH_ij/dxi = phi_i' phi_j' (checked
    symbolically: dw/dx = -u'^2/2, w(0) = 0).  Material derivatives du/dt,
    dw/dt come from sympy's chain rule on functions of X(t), L(t), q(t) with
    dX/dt -> dL/dt, X -> xi L; then phi, phi', phi'', H, H' -> plain symbols.
2.  Order bookkeeping: with abstract symbols u, udot (O(lam)) and w, wdot
    (O(lam^2)) -- homogeneity in (q, qdot) of the actual expressions is asserted --
    |v|^2 = (Ldot + wdot - thd u)^2 + (udot + thd (x + w))^2 is expanded in lam;
    the lam^3, lam^4 terms are printed and dropped; every lam^2 term is
    classified (centrifugal thd^2 x w, centripetal thd^2 u^2, axial inertia
    Ldot wdot, or the paper's udot^2) and multiplied by its switch symbol.
    Same for the inertial height (x + w) sin th + u cos th of V_g.
3.  Lagrangian = int_0^1 ell dxi + closed-form parts (rigid tail, tip mass at
    xi = 1, hub); Euler-Lagrange d/dt(dLag/dsdot) - dLag/ds applied
    symbolically (sympy functions of t) to the integrand and to the closed part;
    M_eff = d(EL)/d(sddot), bias = EL|sddot=0.
4.  Lambdified (mpmath, cse) and integrated by Gauss-Legendre on [0,1]
    (48 pts; 24 pts for a convergence estimate) at mp.dps = 30; H_ij(xi_node)
    by a nested Gauss-Legendre rule on [0, xi_node] (checked vs mpmath.quad).
5.  Self-checks (printed): M_eff symmetry; FD Euler-Lagrange from the
    numerically integrated Lagrangian; energy identity d/dt(T+V) =
    sdot.(M sddot + bias); paper-like thd^2 terms of the q equations;
    gravity_axial static stiffness; axial-inertia term = Ldot d/dt G(L,q);
    reduction to the earlier sympy_k2.json reference when the w-terms that
    the earlier model lacks are switched off.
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
OUT = os.path.join(HERE, "sympy_consistent_k2.json")
if "--out" in sys.argv[1:]:
    OUT = os.path.abspath(sys.argv[sys.argv.index("--out") + 1])
OLD = os.path.join(HERE, "sympy_k2.json")
EFFECTS = ["centrifugal", "centripetal", "axial_inertia", "gravity_axial", "gravity_transverse"]

# ----------------------------------------------------------------------------
# 1. kinematics (functions of t -> plain symbols)
# ----------------------------------------------------------------------------
t = sp.Symbol("t", real=True)
xi = sp.Symbol("xi", real=True)
x_sym = sp.Symbol("x", real=True)
rho, EI, Jh, me, g, Lt = sp.symbols("rho EI Jh me g Lt", positive=True)
c_cf, c_cp, c_ax, c_ga, c_gt = sp.symbols("c_cf c_cp c_ax c_ga c_gt", real=True)
SW = dict(zip(EFFECTS, (c_cf, c_cp, c_ax, c_ga, c_gt)))

Lf = sp.Function("L", real=True)(t)
thf = sp.Function("theta", real=True)(t)
qf = [sp.Function(f"q{i+1}", real=True)(t) for i in range(K)]
coords = [Lf, thf] + qf
phis = [sp.Function(f"phi{i+1}", real=True) for i in range(K)]
PAIRS = [(i, j) for i in range(K) for j in range(i, K)]
Hfun = {p: sp.Function(f"H{p[0]+1}{p[1]+1}", real=True) for p in PAIRS}


def Hf(i, j):
    return Hfun[(min(i, j), max(i, j))]


P = sp.symbols(f"P1:{K+1}", real=True)      # phi_i(xi)
D = sp.symbols(f"D1:{K+1}", real=True)      # phi_i'(xi)
DD = sp.symbols(f"DD1:{K+1}", real=True)    # phi_i''(xi)
HH = {p: sp.Symbol(f"HH{p[0]+1}{p[1]+1}", real=True) for p in PAIRS}   # H_ij(xi)
PT = sp.symbols(f"PT1:{K+1}", real=True)    # phi_i(1)
DT = sp.symbols(f"DT1:{K+1}", real=True)    # phi_i'(1)
HT = {p: sp.Symbol(f"HT{p[0]+1}{p[1]+1}", real=True) for p in PAIRS}   # H_ij(1)
HHl = [HH[p] for p in PAIRS]
HTl = [HT[p] for p in PAIRS]


def to_symbols(expr, z=xi):
    """Replace phi_i(z), phi_i', phi_i'', H_ij(z), H_ij'(z) by plain symbols."""
    expr = expr.doit()
    rep = {}
    for i, f in enumerate(phis):
        rep[sp.Derivative(f(z), (z, 2))] = DD[i]
        rep[sp.Derivative(f(z), z)] = D[i]
    for (i, j), h in Hfun.items():
        rep[sp.Derivative(h(z), z)] = D[i] * D[j]       # dH_ij/dxi = phi_i' phi_j'
    expr = expr.subs(rep)
    rep0 = {f(z): P[i] for i, f in enumerate(phis)}
    rep0.update({h(z): HH[p] for p, h in Hfun.items()})
    expr = expr.subs(rep0)
    assert not expr.has(*phis, *Hfun.values()), expr
    return expr


sv = sp.symbols("L theta q1 q2", real=True)
vv = sp.symbols("Ld thd qd1 qd2", real=True)
av = sp.symbols("Ldd thdd qdd1 qdd2", real=True)
Ls, ths = sv[0], sv[1]
qs, Lds, thds, qds = sv[2:], vv[0], vv[1], vv[2:]


def to_plain(expr):
    rep2 = {sp.Derivative(c, (t, 2)): a for c, a in zip(coords, av)}
    rep1 = {sp.Derivative(c, t): v for c, v in zip(coords, vv)}
    rep0 = {c: s for c, s in zip(coords, sv)}
    expr = sp.sympify(expr).subs(rep2).subs(rep1).subs(rep0)
    assert not expr.has(t)
    return expr


def to_funcs(expr):
    rep = {v: sp.Derivative(c, t) for c, v in zip(coords, vv)}
    rep.update({s: c for c, s in zip(coords, sv)})
    return sp.sympify(expr).subs(rep, simultaneous=True)


Xf = sp.Function("X", real=True)(t)      # hub-frame arc length of a material point


def material(expr_X):
    """value and material time derivative (dX/dt = dL/dt) at X = xi L, as plain symbols."""
    d = sp.diff(expr_X, t).subs(sp.Derivative(Xf, t), sp.Derivative(Lf, t))
    d = d.subs(Xf, xi * Lf).doit()
    return to_plain(to_symbols(expr_X.subs(Xf, xi * Lf))), to_plain(to_symbols(d))


u_X = sum(phis[i](Xf / Lf) / sp.sqrt(rho * Lf) * qf[i] for i in range(K))
w_X = -sum(qf[i] * qf[j] * Hf(i, j)(Xf / Lf) for i in range(K) for j in range(K)) / (2 * rho * Lf**2)
u_e, ud_e = material(u_X)
w_e, wd_e = material(w_X)
u_x = sum(phis[i](x_sym / Ls) / sp.sqrt(rho * Ls) * qs[i] for i in range(K))
up_e = to_symbols(sp.diff(u_x, x_sym).subs(x_sym, xi * Ls))
upp_e = to_symbols(sp.diff(u_x, x_sym, 2).subs(x_sym, xi * Ls))

# --- checks of the kinematics ---
w_x = -sum(qs[i] * qs[j] * Hf(i, j)(x_sym / Ls) for i in range(K) for j in range(K)) / (2 * rho * Ls**2)
assert sp.simplify(to_symbols(sp.diff(w_x, x_sym).subs(x_sym, xi * Ls)) + up_e**2 / 2) == 0
print("[derive] w = -(1/(2 rho L^2)) q^T H(xi) q satisfies dw/dx = -u'^2/2 (and w(0)=0 as H(0)=0)  OK")
Yv = [P[i] / sp.sqrt(rho * Ls) for i in range(K)]
Ypv = [D[i] / (Ls * sp.sqrt(rho * Ls)) for i in range(K)]
ud_paper = sum(Yv[i] * qds[i] + (Lds / Ls) * (-Yv[i] / 2 + Ypv[i] * (Ls - xi * Ls)) * qs[i] for i in range(K))
assert sp.simplify(ud_e - ud_paper) == 0
qHq = sum(qs[i] * qs[j] * HH[(min(i, j), max(i, j))] for i in range(K) for j in range(K))
qHqd = sum(qs[i] * qds[j] * HH[(min(i, j), max(i, j))] for i in range(K) for j in range(K))
qDq = sum(qs[i] * qs[j] * D[i] * D[j] for i in range(K) for j in range(K))
wd_hand = Lds / (rho * Ls**3) * qHq - qHqd / (rho * Ls**2) - Lds * (1 - xi) / (2 * rho * Ls**3) * qDq
assert sp.simplify(wd_e - wd_hand) == 0
print("[derive] du/dt == q.Y' + (Ldot/L)(-Y/2 + Y'(L-x)) q  OK")
print("[derive] dw/dt == Ldot/(rho L^3) qHq - qHqdot/(rho L^2) - Ldot(1-xi)/(2 rho L^3) (q.phi')^2  OK")

# homogeneity in (q, qdot): u, udot ~ lam ; w, wdot ~ lam^2
lam = sp.Symbol("lam", positive=True)
scl = {**{q_: lam * q_ for q_ in qs}, **{q_: lam * q_ for q_ in qds}}
for e, n in ((u_e, 1), (ud_e, 1), (w_e, 2), (wd_e, 2), (upp_e, 1)):
    assert sp.expand(e.subs(scl, simultaneous=True) - lam**n * e) == 0
print("[derive] u, du/dt, u'' homogeneous of degree 1 and w, dw/dt of degree 2 in (q, qdot)  OK")

# ----------------------------------------------------------------------------
# 2. order bookkeeping and switches (abstract symbols)
# ----------------------------------------------------------------------------
Ua, Uda, Wa, Wda, Xa = sp.symbols("u udot w wdot x_pos", real=True)
absc = {Ua: lam * Ua, Uda: lam * Uda, Wa: lam**2 * Wa, Wda: lam**2 * Wda}
vsq = (Lds + Wda - thds * Ua)**2 + (Uda + thds * (Xa + Wa))**2
vsq_l = sp.expand(vsq.subs(absc, simultaneous=True))
cvs = [vsq_l.coeff(lam, n) for n in range(5)]
assert sp.expand(sum(c * lam**n for n, c in enumerate(cvs)) - vsq_l) == 0
print("\n[orders] |v|^2 = (Ldot + wdot - thd u)^2 + (udot + thd (x + w))^2, by order in q:")
for n, c in enumerate(cvs):
    print(f"   O(q^{n}): {c}")
print("   -> O(q^3), O(q^4) terms are dropped.")
paper_vsq = sp.expand((Lds - thds * Ua)**2 + (Uda + thds * Xa)**2)
classes = {"centrifugal": [], "centripetal": [], "axial_inertia": [], "paper": [], "other": []}
for term in sp.Add.make_args(cvs[2]):
    if term.has(Wa) and sp.degree(term, thds) == 2 and term.has(Xa):
        classes["centrifugal"].append(term)
    elif term.has(Wda) and term.has(Lds) and not term.has(thds):
        classes["axial_inertia"].append(term)
    elif term.has(Ua) and sp.degree(term, thds) == 2 and sp.degree(term, Ua) == 2:
        classes["centripetal"].append(term)
    elif term in sp.Add.make_args(paper_vsq):
        classes["paper"].append(term)
    else:
        classes["other"].append(term)
print("[orders] classification of the O(q^2) terms of |v|^2:")
for k_, v_ in classes.items():
    print(f"   {k_:14s}: {v_}")
assert not classes["other"], "unclassified second-order term"
# terms of the paper's model (no w) vs the consistent second-order |v|^2
extra = sp.expand(cvs[0] + cvs[1] + cvs[2] - paper_vsq)
print(f"[orders] second-order |v|^2 minus the paper's |v|^2 (no w) = {extra}")
print("[orders] => the only extra second-order kinetic terms are 2 thd^2 x w (centrifugal) and "
      "2 Ldot wdot (axial inertia); -2 thd u wdot, 2 thd w udot are O(q^3), wdot^2, thd^2 w^2 are O(q^4)")
EXTRA_TERMS = [str(x_) for x_ in sp.Add.make_args(extra)]
DROPPED = {"O(q^3)": str(cvs[3]), "O(q^4)": str(cvs[4])}
vsq_tr = cvs[0] + cvs[1]
for k_, v_ in classes.items():
    fac = SW[k_] if k_ in SW else 1
    vsq_tr += fac * sum(v_)

Yin = (Xa + Wa) * sp.sin(ths) + Ua * sp.cos(ths)
Yin_l = sp.expand(Yin.subs(absc, simultaneous=True))
cyg = [Yin_l.coeff(lam, n) for n in range(3)]
assert sp.expand(cyg[0] + cyg[1] * lam + cyg[2] * lam**2 - Yin_l) == 0
print(f"[orders] inertial height: O(1) {cyg[0]}, O(q) {cyg[1]} [gravity_transverse], "
      f"O(q^2) {cyg[2]} [gravity_axial]  (exact: w is exactly quadratic)")
Yin_tr = cyg[0] + c_gt * cyg[1] + c_ga * cyg[2]

# ----------------------------------------------------------------------------
# 3. Lagrangian and Euler-Lagrange
# ----------------------------------------------------------------------------
free_sub = {Ua: u_e, Uda: ud_e, Wa: w_e, Wda: wd_e, Xa: xi * Ls}
T_free_i = Ls * rho / 2 * vsq_tr.subs(free_sub, simultaneous=True)
Vs_i = Ls * EI / 2 * upp_e**2
Vg_i = Ls * rho * g * Yin_tr.subs(free_sub, simultaneous=True)
ell = T_free_i - Vs_i - Vg_i

tip = {xi: 1}
tip.update({P[i]: PT[i] for i in range(K)})
tip.update({D[i]: DT[i] for i in range(K)})
tip.update({HH[p]: HT[p] for p in PAIRS})
tip_vals = {a: sp.expand(e.subs(tip)) for a, e in ((Ua, u_e), (Uda, ud_e), (Wa, w_e), (Wda, wd_e))}
for a, e in tip_vals.items():
    assert not e.has(xi, *DD, *DT), (a, e)     # dX/dt = dL/dt: no phi' at the material end
tip_vals[Xa] = Ls
T_tip = me / 2 * vsq_tr.subs(tip_vals, simultaneous=True)
Vg_tip = me * g * Yin_tr.subs(tip_vals, simultaneous=True)
T_rigid = sp.integrate(rho / 2 * (Lds**2 + thds**2 * x_sym**2), (x_sym, Ls - Lt, 0))
Vg_rigid = sp.integrate(rho * g * x_sym * sp.sin(ths), (x_sym, Ls - Lt, 0))
T_hub = Jh / 2 * thds**2
lag0 = T_rigid + T_tip + T_hub - Vg_rigid - Vg_tip


def euler_lagrange(lag):
    return [sp.diff(sp.diff(lag, sp.Derivative(c, t)), t) - sp.diff(lag, c) for c in coords]


t1 = time.time()
EL_int = [sp.expand(to_plain(e)) for e in euler_lagrange(to_funcs(ell))]
EL_0 = [sp.expand(to_plain(e)) for e in euler_lagrange(to_funcs(lag0))]
M_int = [[sp.diff(EL_int[j], av[k]) for k in range(4)] for j in range(4)]
M_0 = [[sp.diff(EL_0[j], av[k]) for k in range(4)] for j in range(4)]
zero_a = {a: 0 for a in av}
B_int = [EL_int[j].subs(zero_a) for j in range(4)]
B_0 = [EL_0[j].subs(zero_a) for j in range(4)]
for j in range(4):
    for k in range(4):
        assert not M_int[j][k].has(*av) and not M_0[j][k].has(*av)
print(f"\n[derive] Euler-Lagrange done in {time.time()-t1:.1f} s; "
      f"integrand ops ~ {sum(sp.count_ops(e) for e in EL_int)}")

E_int = [T_free_i, Vs_i, Vg_i]
E_0 = [T_rigid + T_tip + T_hub, sp.sympify(0), Vg_rigid + Vg_tip]
params = (Lt, rho, EI, Jh, me, g, c_cf, c_cp, c_ax, c_ga, c_gt)
state = sv + vv
pt_args = (xi,) + P + D + DD + tuple(HHl)
tip_args = PT + DT + tuple(HTl)
flat_int = [M_int[j][k] for j in range(4) for k in range(4)] + B_int + E_int + [ell]
flat_0 = [M_0[j][k] for j in range(4) for k in range(4)] + B_0 + E_0 + [lag0]
f_int = sp.lambdify(pt_args + state + params, flat_int, modules="mpmath", cse=True)
f_0 = sp.lambdify(tip_args + state + params, flat_0, modules="mpmath", cse=True)
f_Eint = sp.lambdify(pt_args + state + params, E_int, modules="mpmath", cse=True)
f_E0 = sp.lambdify(tip_args + state + params, E_0, modules="mpmath", cse=True)
f_Lint = sp.lambdify(pt_args + state + params, ell, modules="mpmath", cse=True)
f_L0 = sp.lambdify(tip_args + state + params, lag0, modules="mpmath", cse=True)
IB = slice(16, 20)
IE = slice(20, 23)

# ----------------------------------------------------------------------------
# 4. shape functions, H_ij, quadrature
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
    xs0 = np.polynomial.legendre.leggauss(n)[0]
    nodes, weights = [], []
    for x0 in xs0:
        r = mp.findroot(lambda z: mp.legendre(n, z), mp.mpf(x0))
        dp = n * (r * mp.legendre(n, r) - mp.legendre(n - 1, r)) / (r**2 - 1)
        nodes.append((r + 1) / 2)
        weights.append(1 / ((1 - r**2) * dp**2))
    return nodes, weights


GL = {n: gauss_legendre_01(n) for n in (24, 48)}


def H_mp(i, j, z, n=48):
    """H_ij(z) = int_0^z phi_i' phi_j' by Gauss-Legendre on [0, z]."""
    nd, wt = GL[n]
    return z * mp.fsum(w * phi_mp(i, z * y, 1) * phi_mp(j, z * y, 1) for y, w in zip(nd, wt))


RULES = {}
for n in (24, 48):
    nd, wt = GL[n]
    shp = [tuple([z] + [phi_mp(i, z, 0) for i in range(K)] + [phi_mp(i, z, 1) for i in range(K)]
                 + [phi_mp(i, z, 2) for i in range(K)] + [H_mp(i, j, z, n) for (i, j) in PAIRS])
           for z in nd]
    RULES[n] = (wt, shp)
TIP = tuple([phi_mp(i, 1, 0) for i in range(K)] + [phi_mp(i, 1, 1) for i in range(K)]
            + [H_mp(i, j, 1) for (i, j) in PAIRS])

hq_err = max(abs(H_mp(i, j, z) - mp.quad(lambda y: phi_mp(i, y, 1) * phi_mp(j, y, 1), [0, z]))
             for z in (mp.mpf("0.3"), mp.mpf("0.77"), mp.mpf(1)) for (i, j) in PAIRS)
print(f"\n[check] nested Gauss-Legendre H_ij(xi) vs mpmath.quad: max abs err {mp.nstr(hq_err, 3)}")
print("[check] eps_i:", [mp.nstr(e, 20) for e in eps],
      " H_ij(1) =", {f"{i+1}{j+1}": mp.nstr(H_mp(i, j, 1), 15) for (i, j) in PAIRS})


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


def evaluate(st, par, n=48):
    vi = quad_mp(f_int, n, *st, *par)
    v0 = f_0(*TIP, *st, *par)
    tot = [a + b for a, b in zip(vi, v0)]
    M = mp.matrix(4, 4)
    for j in range(4):
        for k in range(4):
            M[j, k] = tot[4 * j + k]
    return M, tot[IB], tot[IE]


def energies(st, par, n=48):
    vi = quad_mp(f_Eint, n, *st, *par)
    v0 = f_E0(*TIP, *st, *par)
    return [a + b for a, b in zip(vi, v0)]


def lagrangian(st, par, n=24):
    return quad_mp(f_Lint, n, *st, *par) + f_L0(*TIP, *st, *par)


def fd_euler_lagrange(st, par):
    """M = d2Lag/dsdot2, bias = d2Lag/dsdot ds . sdot - dLag/ds from the numerically integrated
    Lagrangian (24-pt rule), central differences h = 1e-12 at 50 digits."""
    with mp.workdps(50):
        h = mp.mpf("1e-12")
        z0 = [mp.mpf(v) for v in st]
        n = 4

        def lag(idx, d):
            z = list(z0)
            for i_, d_ in zip(idx, d):
                z[i_] += d_
            return lagrangian(z, par, 24)
        M = mp.matrix(n, n)
        C = mp.matrix(n, n)
        gs = mp.matrix(n, 1)
        for j in range(n):
            for k in range(n):
                for (a, b, MM) in ((n + j, n + k, M), (n + j, k, C)):
                    MM[j, k] = (lag([a, b], [h, h]) - lag([a, b], [h, -h]) - lag([a, b], [-h, h])
                                + lag([a, b], [-h, -h])) / (4 * h * h)
            gs[j] = (lag([j], [h]) - lag([j], [-h])) / (2 * h)
        bias = C * mp.matrix(z0[n:]) - gs
        return M, bias


def modal(L, par):
    """Independent modal matrices: K_s, K_r = 1/2 int (1-xi^2) phi'phi', C = int (1-xi) phi'phi',
    H(1), Y(L)."""
    Ltot, rh, ei, jh, m_e, grav = par[:6]
    wt, shp = RULES[48]
    Ks, Kr, Cm, H1 = mp.matrix(K, K), mp.matrix(K, K), mp.matrix(K, K), mp.matrix(K, K)
    for i in range(K):
        Ks[i, i] = ei * eps[i]**4 / (rh * L**4)
        for j in range(K):
            Kr[i, j] = mp.quad(lambda y: (1 - y**2) * phi_mp(i, y, 1) * phi_mp(j, y, 1), [0, 1]) / 2
            Cm[i, j] = mp.quad(lambda y: (1 - y) * phi_mp(i, y, 1) * phi_mp(j, y, 1), [0, 1])
            H1[i, j] = mp.quad(lambda y: phi_mp(i, y, 1) * phi_mp(j, y, 1), [0, 1])
    return Ks, Kr, Cm, H1


# ----------------------------------------------------------------------------
# 5. cases
# ----------------------------------------------------------------------------
def mkcase(name, Ltot, rh, ei, jh, m_e, grav, off):
    return {"name": name, "params": {"total_length": Ltot, "mass_per_length": rh,
                                     "flexural_rigidity": ei, "hub_inertia": jh,
                                     "tip_mass": m_e, "gravity": grav, "n_modes": K,
                                     "variant": "consistent", "effects_off": list(off)}}


PB = (3.657, 4.015, 756.65, 0.5)
CASES = [mkcase("A_paper_beam_tip_gravity_full", *PB, 2.0, 9.81, []),
         mkcase("B_paper_beam_no_tip_no_gravity_full", *PB, 0.0, 0.0, [])]
for letter, eff in zip("CDEFG", EFFECTS):
    CASES.append(mkcase(f"{letter}_paper_beam_tip_gravity_no_{eff}", *PB, 2.0, 9.81, [eff]))
CASES.append(mkcase("H_long_beam_tip_gravity_full", 10.0, 1.2, 14000.0, 2.0, 0.5, 9.81, []))
NSTATES = 3


def par_tuple(p, off=None):
    off = p["effects_off"] if off is None else off
    sw = [0 if e in off else 1 for e in EFFECTS]
    return tuple(mp.mpf(v) for v in (p["total_length"], p["mass_per_length"], p["flexural_rigidity"],
                                     p["hub_inertia"], p["tip_mass"], p["gravity"], *sw))


def draw_state(seed, Ltot):
    rng = np.random.default_rng(seed)
    L = rng.uniform(0.2 * Ltot, 0.95 * Ltot)
    th = rng.uniform(-np.pi, np.pi)
    q = 1e-2 * rng.normal(size=K)
    Ld_, thd_, qd_ = rng.normal(), rng.normal(), rng.normal(size=K)
    return ([float(L), float(th)] + [float(v) for v in q],
            [float(Ld_), float(thd_)] + [float(v) for v in qd_])


def relmax(a, b, scale):
    return max(abs(x - y) for x, y in zip(a, b)) / scale


CHK = {"sym": mp.mpf(0), "quad": mp.mpf(0), "fd_M": mp.mpf(0), "fd_b": mp.mpf(0), "energy": mp.mpf(0),
       "thd2_paper": mp.mpf(0), "grav_axial": mp.mpf(0), "axial_G": mp.mpf(0)}
results = []
for ci, case in enumerate(CASES):
    p = case["params"]
    par = par_tuple(p)
    Ltot_m, rh, ei, jh, m_e, grav = par[:6]
    out = dict(case)
    out["states"] = []
    print(f"\n=== case {case['name']}  effects_off={p['effects_off']}")
    for si in range(NSTATES):
        seed = 1000 * (ci + 1) + si
        s, sd = draw_state(seed, p["total_length"])
        st = tuple(mp.mpf(v) for v in s + sd)
        M, bias, en = evaluate(st, par, 48)
        M24, bias24, en24 = evaluate(st, par, 24)
        scM = max(abs(M[j, k]) for j in range(4) for k in range(4))
        scb = max(abs(b) for b in bias)
        dq = max(relmax(M, M24, scM), relmax(bias, bias24, scb),
                 max(abs(a - b) / abs(a) for a, b in zip(en, en24) if a != 0))
        sym = max(abs(M[j, k] - M[k, j]) for j in range(4) for k in range(4)) / scM
        CHK["quad"] = max(CHK["quad"], dq)
        CHK["sym"] = max(CHK["sym"], sym)
        msg = f"  seed {seed}: s={[round(v, 5) for v in s]} sym {mp.nstr(sym, 2)} quad24/48 {mp.nstr(dq, 2)}"

        # energy identity along s(tau) = s + tau sdot + tau^2/2 sddot (5-point stencil, 30 digits)
        sdd = [mp.mpf(v) for v in np.random.default_rng(seed + 7).normal(size=4)]

        def h_at(tau):
            z = [st[k] + tau * st[4 + k] + tau**2 / 2 * sdd[k] for k in range(4)] + \
                [st[4 + k] + tau * sdd[k] for k in range(4)]
            return mp.fsum(energies(z, par))
        dt_ = mp.mpf("1e-7")
        dh = (-h_at(2 * dt_) + 8 * h_at(dt_) - 8 * h_at(-dt_) + h_at(-2 * dt_)) / (12 * dt_)
        sdv = mp.matrix(st[4:])
        power = (sdv.T * (M * mp.matrix(sdd) + mp.matrix(bias)))[0]
        scale_p = mp.fsum(abs(sdv[j]) * (mp.fsum(abs(M[j, k] * sdd[k]) for k in range(4)) + abs(bias[j]))
                          for j in range(4))
        eid = abs(dh - power) / scale_p
        CHK["energy"] = max(CHK["energy"], eid)
        msg += f" energy-id {mp.nstr(eid, 2)}"

        if si == 0 and ci in (0, 1, 4, 7):
            Mfd, bfd = fd_euler_lagrange(st, par)
            eM = relmax(M, Mfd, scM)
            eb = relmax(bias, bfd, scb)
            CHK["fd_M"], CHK["fd_b"] = max(CHK["fd_M"], eM), max(CHK["fd_b"], eb)
            msg += f" FD-EL M {mp.nstr(eM, 2)} bias {mp.nstr(eb, 2)}"

        L = st[0]
        q = mp.matrix(st[2:4])
        Ks, Kr, Cm, H1 = modal(L, par)
        if ci == 1:
            # thd^2 coefficient of the q equations (me = 0, g = 0, all on) vs (K_r - I) q
            def bq(thv):
                return evaluate(st[:5] + (mp.mpf(thv),) + st[6:], par, 48)[1][2:]
            bp, bm_, b0 = bq(1), bq(-1), bq(0)
            coef = [(bp[i] + bm_[i] - 2 * b0[i]) / 2 for i in range(K)]
            expect = (Kr - mp.eye(K)) * q
            e_ = max(abs(coef[i] - expect[i]) for i in range(K)) / max(abs(expect[i]) for i in range(K))
            CHK["thd2_paper"] = max(CHK["thd2_paper"], e_)
            msg += f" thd^2-q-terms vs (K_r - I)q {mp.nstr(e_, 2)}"
        if "axial_inertia" not in p["effects_off"]:
            # T_axial = Ldot d/dt G,  G = int rho w dx + me w(L) = -q^T C q/(2L) - me q^T H(1) q/(2 rho L^2)
            T_off = energies(st, par[:8] + (mp.mpf(0),) + par[9:])[0]
            qd = mp.matrix(st[6:8])
            Ldv = st[4]
            Gd = ((Ldv / (2 * L**2)) * (q.T * Cm * q)[0] - (q.T * Cm * qd)[0] / L
                  + m_e * ((Ldv / (rh * L**3)) * (q.T * H1 * q)[0] - (q.T * H1 * qd)[0] / (rh * L**2)))
            e_ = abs((en[0] - T_off) - Ldv * Gd) / abs(Ldv * Gd)
            CHK["axial_G"] = max(CHK["axial_G"], e_)
            msg += f" T_ax=Ld*dG/dt {mp.nstr(e_, 2)}"
        print(msg)
        out["states"].append({
            "seed": seed, "s": s, "sdot": sd,
            "M_eff": [[float(M[j, k]) for k in range(4)] for j in range(4)],
            "bias": [float(b) for b in bias],
            "T": float(en[0]), "V_s": float(en[1]), "V_g": float(en[2])})
    results.append(out)

# --- gravity_axial static stiffness, upright beam theta = pi/2, no motion ---
print("\n[check] gravity_axial: static stiffness of the upright beam (theta=pi/2, sdot=0)")
GRAV = {}
for cname, ci in (("A (me=2)", 0), ("H (me=0.5)", 7)):
    p = CASES[ci]["params"]
    for Lv in (mp.mpf(p["total_length"]) * mp.mpf("0.6"),):
        parf = par_tuple(p)
        par_noga = par_tuple(p, ["gravity_axial"])
        Kq = mp.matrix(K, K)
        Kq0 = mp.matrix(K, K)
        for j in range(K):
            qq = [mp.mpf(0)] * K
            qq[j] = mp.mpf(1)
            stj = (Lv, mp.pi / 2, *qq, 0, 0, 0, 0)
            b1 = evaluate(stj, parf)[1]
            b0 = evaluate(stj, par_noga)[1]
            for i in range(K):
                Kq[i, j] = b1[2 + i]
                Kq0[i, j] = b0[2 + i]
        Ks, Kr, Cm, H1 = modal(Lv, parf)
        rh, m_e, grav = parf[1], parf[4], parf[5]
        dK = Kq - Kq0
        beam = -(grav / Lv) * Cm
        tipk = -(m_e * grav / (rh * Lv**2)) * H1
        e1 = max(abs(dK[i, j] - beam[i, j] - tipk[i, j]) for i in range(K) for j in range(K))
        e2 = max(abs(Kq0[i, j] - Ks[i, j]) for i in range(K) for j in range(K))
        CHK["grav_axial"] = max(CHK["grav_axial"], e1 / max(abs(dK[i, j]) for i in range(K) for j in range(K)))
        print(f"  case {cname}, L={mp.nstr(Lv, 6)}: K_q(total) - K_q(gravity_axial off) =",
              [[mp.nstr(dK[i, j], 12) for j in range(K)] for i in range(K)])
        print("     -(g/L) int(1-xi)phi_i'phi_j' =", [[mp.nstr(beam[i, j], 12) for j in range(K)] for i in range(K)],
              "\n     -(me g/(rho L^2)) int_0^1 phi_i'phi_j' =",
              [[mp.nstr(tipk[i, j], 12) for j in range(K)] for i in range(K)],
              f"\n     abs err of sum {mp.nstr(e1, 3)};  K_q(gravity_axial off) - K_s (EI eps^4/(rho L^4)) {mp.nstr(e2, 3)}")
        GRAV[cname] = {"L": float(Lv), "dK": [[float(dK[i, j]) for j in range(K)] for i in range(K)]}
print("  int_0^1 (1-xi) phi_i'phi_j' dxi =", [[mp.nstr(Cm[i, j], 15) for j in range(K)] for i in range(K)])

# --- reduction to the earlier (paper-model) reference sympy_k2.json ---
print("\n[check] reduction to tests/reference/sympy_k2.json (earlier, independent derivation):")
RED = {}
if os.path.exists(OLD):
    old = json.load(open(OLD))
    for oc in old["cases"]:
        op = oc["params"]
        if op["tip_mass"] == 0 and op["gravity"] == 0:
            off = ["axial_inertia"]
        elif op["tip_stiffening"] == "consistent":
            off = ["axial_inertia", "gravity_axial", "gravity_transverse"]
        else:
            continue   # the 'paper' tip stiffening (me thd^2 L^2 u'(L)^2) has no analogue here
        pp = dict(op, effects_off=off)
        par = par_tuple(pp)
        err = 0.0
        for ost in oc["states"]:
            st = tuple(mp.mpf(v) for v in ost["s"] + ost["sdot"])
            M, bias, en = evaluate(st, par)
            Mo = ost["M_eff"]
            scM = max(abs(v) for r in Mo for v in r)
            scb = max(abs(v) for v in ost["bias"])
            err = max(err, max(abs(float(M[j, k]) - Mo[j][k]) for j in range(4) for k in range(4)) / scM,
                      max(abs(float(bias[j]) - ost["bias"][j]) for j in range(4)) / scb,
                      abs(float(en[2]) - ost["V_g"]) / max(abs(ost["V_g"]), 1e-300) if ost["V_g"] else 0.0)
        RED[oc["name"]] = {"effects_off": off, "max_rel_err": err}
        print(f"  {oc['name']} == consistent with off={off}: max rel err {err:.2e}")
else:
    print("  (sympy_k2.json not found; skipped)")

print("\n=========== summary ===========")
for k_, v_ in CHK.items():
    print(f"  {k_:12s}: {mp.nstr(v_, 3)}")
print(f"  nested-H vs mpmath.quad: {mp.nstr(hq_err, 3)}")

doc = {
    "description": (
        "Independent sympy reference for the CONSISTENT SECOND-ORDER model of the sliding+rotating beam "
        "(Al-Bedoor & Khulief 1996 kinematics, k=2 modes) with axial foreshortening "
        "w(x) = -1/2 int_0^x u'^2 = -(1/(2 rho L^2)) q^T H(xi) q, H_ij(xi) = int_0^xi phi_i' phi_j'. "
        "Material point of the free part at (x+w, u), velocity (Ldot + dw/dt - thd u, du/dt + thd (x+w)) "
        "with material derivatives (dx/dt = Ldot); tip mass at x=L likewise; rigid tail behind the hub u=w=0. "
        "T = 1/2 int rho|v|^2 + 1/2 me|v_e|^2 + 1/2 Jh thd^2 and V_g = g[int rho Y + me Y_tip], "
        "Y = (x+w) sin th + u cos th, both truncated to O(q^2); V_s = 1/2 int EI u''^2; no centrifugal potential. "
        "Second-order terms of |v|^2 beyond the paper's (Ldot - thd u)^2 + (udot + thd x)^2: exactly "
        "2 thd^2 x w ('centrifugal') and 2 Ldot dw/dt ('axial_inertia'); no others. Dropped: O(q^3) "
        "-2 thd u dw/dt + 2 thd w du/dt; O(q^4) (dw/dt)^2 + thd^2 w^2. Effects switched off (params.effects_off) "
        "are deleted from the energies before the Euler-Lagrange step: centrifugal = thd^2 x w (beam) and "
        "thd^2 L w(L) (tip) terms of T; centripetal = thd^2 u^2 terms of T (beam, tip); axial_inertia = "
        "Ldot dw/dt terms of T (beam, tip); gravity_axial = g sin th w terms of V_g; gravity_transverse = "
        "g cos th u terms of V_g. Note: int_0^L rho Ldot dw/dt dx + me Ldot dw(L)/dt = Ldot dG/dt with "
        "G = int rho w dx + me w(L) = -q^T C q/(2L) - me q^T H(1) q/(2 rho L^2), C = int_0^1 (1-xi) phi'phi'; "
        "V_g gravity_axial = g sin th G; the centrifugal T term thd^2 (int rho x w + me L w(L)) equals "
        "-thd^2/2 q^T (K_r + me H(1)/(rho L)) q, K_r = 1/2 int_0^1 (1-xi^2) phi'phi', i.e. minus the paper's "
        "beam V_r and minus the 'consistent' tip V_r of sympy_k2.json. Euler-Lagrange symbolic on the xi-integrand (fixed limits) "
        "plus closed-form tail/tip/hub parts; integrals by 48-pt Gauss-Legendre in mpmath at 30 digits, "
        "H_ij at the nodes by nested 48-pt Gauss-Legendre. "
        "States: rng=numpy.random.default_rng(seed); draws in order L=uniform(0.2Lt,0.95Lt), "
        "theta=uniform(-pi,pi), q=1e-2*normal(size=2), Ldot=normal(), thetadot=normal(), qdot=normal(size=2). "
        "T is the full (truncated, switched) kinetic energy incl. rigid tail, tip and hub; V_g incl. tail and tip. "
        f"Self-checks: M_eff symmetric to {float(CHK['sym']):.1e}; 24 vs 48 pt rule {float(CHK['quad']):.1e}; "
        f"FD Euler-Lagrange (M, bias) {float(CHK['fd_M']):.1e}, {float(CHK['fd_b']):.1e}; energy identity "
        f"d/dt(T+V_s+V_g) = sdot.(M sddot + bias) {float(CHK['energy']):.1e}; thd^2 part of q-equations "
        f"(me=g=0) equals thd^2 (1/2 int(1-xi^2)phi'phi' - I) q to {float(CHK['thd2_paper']):.1e}; "
        f"gravity_axial upright static stiffness = -(g/L) C - me g H(1)/(rho L^2) to {float(CHK['grav_axial']):.1e}; "
        "with the effects absent from the earlier paper model switched off the data reproduce sympy_k2.json "
        "cases: " + "; ".join(f"{k}: {v['max_rel_err']:.1e}" for k, v in RED.items()) + ". "
        "Values stored as float64."),
    "state_order": ["L", "theta", "q1", "q2"],
    "convention": "M_eff(s) sddot + bias(s, sdot) = Q",
    "eps": [mp.nstr(e, 25) for e in eps],
    "second_order_terms": {
        "T_extra_vs_paper (|v|^2, times rho/2 or me/2)": EXTRA_TERMS,
        "dropped_from_|v|^2": DROPPED,
        "V_g_inertial_height_orders": [str(c) for c in cyg],
    },
    "cases": results,
}
with open(OUT, "w") as fh:
    json.dump(doc, fh, indent=1)
print(f"\nwrote {OUT}")
print(f"total run time {time.time()-T0:.1f} s")
