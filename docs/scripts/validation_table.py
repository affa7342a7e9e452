"""Print the validation table of docs/validation.md (every number is computed here).

Run from the repository root:  python docs/scripts/validation_table.py
"""

import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

import flexarm
from flexarm.analysis import frozen_frequencies, linearized_modal_matrices, static_equilibrium
from flexarm.drives import ConstantRate, Free, SpinUp
from flexarm.paper.measure import measure_window

ROOT = Path(__file__).parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from validation.ritz import rotating_cantilever_frequencies  # noqa: E402

DATA = ROOT / "tests" / "data" / "exudyn"
RHO, EI, LT = 4.015, 756.65, 3.657
rows = []


def row(case, source, quantity, ref, ours, err, k):
    rows.append(f"| {case} | {source} | {quantity} | {ref} | {ours} | {err} | {k} |")


# V1
m = flexarm.Model(LT, RHO, EI, variant="paper")
q = m.static_modal_coordinates(1.8, -0.005)
for i, printed in enumerate(("-6.5e-3", "1.66e-4", "-3e-5")):
    row("V1 eq 48", "AK96 §3 (printed)", f"q{i + 1} at L = 1.8 m [m kg^½]", printed, f"{q[i]:.4g}",
        f"{abs(q[i] / float(printed) - 1):.1%}" if i < 2 else "misprint (closed form −2.119e−5)", 3)
# V2
L = 2.0
unit = math.sqrt(EI / (RHO * L**4))
w = frozen_frequencies(flexarm.Model(LT, RHO, EI, n_modes=5), L) / unit
row("V2 cantilever", "1 + cos ε cosh ε = 0", "ω₁/√(EI/ρL⁴)", "3.516015", f"{w[0]:.6f}", f"{abs(w[0] / 1.875104**2 - 1):.1e}", 5)
mu = 1.0
f = lambda b: 1 + math.cos(b) * math.cosh(b) + mu * b * (math.cos(b) * math.sinh(b) - math.sin(b) * math.cosh(b))  # noqa: E731
exact = brentq(f, 0.3, 1.8751) ** 2
for k in (3, 12):
    wk = frozen_frequencies(flexarm.Model(LT, RHO, EI, tip_mass=mu * RHO * L, n_modes=k), L)[0] / unit
    row("V2 tip mass μ = 1", "Laura et al. JSV 37(2) 1974", "ω₁/√(EI/ρL⁴)", f"{exact:.6f}", f"{wk:.6f}", f"{wk / exact - 1:+.1e}", k)
# V3
for lam, ref in ((1.0, 3.6816), (2.0, 4.1373), (5.0, 6.4495), (10.0, 11.2023)):
    wc = frozen_frequencies(flexarm.Model(LT, RHO, EI, n_modes=14), L, lam * unit)[0] / unit
    fl = math.sqrt(wc**2 + lam**2)
    row(f"V3 rotating, λ = {lam:g}", "Wright et al. 1982; Hodges & Rutkowski 1981", "√(ω_c² + Ω²)/√(EI/ρL⁴)",
        f"{ref}", f"{fl:.4f}", f"{fl / ref - 1:+.1e}", 14)
for lam in (1.0, 5.0):
    W = lam * unit
    ritz = rotating_cantilever_frequencies(L, RHO, EI, W, tip_mass=RHO * L)[0]
    ref_c = math.sqrt(ritz**2 - W**2)
    cons = flexarm.Model(LT, RHO, EI, tip_mass=RHO * L, n_modes=12)
    wc = frozen_frequencies(cons, L, W)[0]
    wp = frozen_frequencies(cons.replace(variant="paper", tip_stiffening="paper"), L, W)[0]
    row(f"V3 rotating + tip μ = 1, λ = {lam:g}", "Ritz, polynomial basis (tests/validation/ritz.py)", "in-plane ω₁ [rad/s]",
        f"{ref_c:.4f}", f"{wc:.4f} (paper tip term: {'unstable' if np.isnan(wp) else f'{wp:.4f}'})",
        f"{wc / ref_c - 1:+.1e}", 12)
# V6
for me in (0.0, 2.0):
    mg = flexarm.Model(LT, RHO, EI, tip_mass=me, gravity=9.81, n_modes=12)
    tip = static_equilibrium(mg, 1.8) @ mg.integrals.tip / math.sqrt(RHO * 1.8)
    ex = -(RHO * 9.81 * 1.8**4 / (8 * EI) + me * 9.81 * 1.8**3 / (3 * EI))
    row(f"V6 sag, m_e = {me:g} kg", "ρgL⁴/8EI + m_e gL³/3EI", "tip sag at L = 1.8 m [mm]", f"{ex * 1e3:.3f}",
        f"{tip * 1e3:.3f}", f"{tip / ex - 1:+.1e}", 12)


def w1sq(load, L=2.0):
    mg = flexarm.Model(LT, RHO, EI, gravity=load * EI / (RHO * L**3), n_modes=8)
    M, G, K = linearized_modal_matrices(mg, L, 0.0, math.pi / 2)
    return np.linalg.eigvals(np.linalg.solve(M, K)).real.min()


crit = brentq(w1sq, 5.0, 10.0, xtol=1e-9)
row("V6 Greenhill", "Timoshenko & Gere 1961 §2.10", "ρgL³/EI at ω₁ = 0", "7.837", f"{crit:.4f}", f"{crit / 7.837 - 1:+.1e}", 8)
# V4
for ws in (4, 6, 10):
    ref = np.genfromtxt(DATA / f"spinup_ws{ws}.csv", delimiter=",", names=True)
    res = flexarm.simulate(flexarm.Model(10.000001, 1.2, 14000.0, n_modes=5), 10.0, SpinUp(float(ws), 15.0),
                           float(ref["t_s"][-1]), t_eval=ref["t_s"])
    pk = np.max(np.abs(ref["v_tip_m"]))
    row(f"V4 spin-up Ωs = {ws}", "Exudyn ANCF FE (Kane et al. 1987 case)", "peak tip lag [m]; max error over history / peak",
        f"{pk:.4f}", f"{np.max(np.abs(res.tip_deflection)):.4f}",
        f"{np.max(np.abs(res.tip_deflection - ref['v_tip_m'])) / pk:.2%}", 5)
# sliding
ref = np.genfromtxt(DATA / "sliding_deploy.csv", delimiter=",", names=True)
m3 = flexarm.Model(LT, RHO, EI, n_modes=3)
q0 = m3.static_modal_coordinates(1.8, -0.005)
res = flexarm.simulate(m3, ConstantRate(1.8, 0.5), 0.0, 3.6, q0=q0, q_rate0=-(0.5 / 1.8) * m3.integrals.N @ q0,
                       t_eval=ref["t_s"])
fe = ref["v_tip_extrap_m"]
for a, b in ((0, 1), (2, 3), (3, 3.6)):
    pf, po = measure_window(ref["t_s"], fe, a, b).peak, measure_window(res.t, res.tip_deflection, a, b).peak
    row(f"sliding: deployment, window {a}-{b} s", "Exudyn FE, extrapolated", "peak tip magnitude [mm]", f"{pf * 1e3:.3f}",
        f"{po * 1e3:.3f}", f"{po / pf - 1:+.1e}", 3)
row("sliding: deployment", "Exudyn FE, extrapolated", "max error over history / peak", "—", "—",
    f"{np.max(np.abs(res.tip_deflection - fe)) / np.max(np.abs(fe)):.2%}", 3)
ref = np.genfromtxt(DATA / "sliding_retract.csv", delimiter=",", names=True)
res = flexarm.simulate(m3, ConstantRate(3.0, -0.2), ConstantRate(0.0, 0.785), 5.0, t_eval=ref["t_s"])
fe = ref["v_tip_extrap_m"]
for a, b in ((0, 1), (4, 5)):
    pf, po = measure_window(ref["t_s"], fe, a, b).peak, measure_window(res.t, res.tip_deflection, a, b).peak
    row(f"sliding: rotating retraction, {a}-{b} s", "Exudyn FE, extrapolated", "peak tip magnitude [mm]", f"{pf * 1e3:.3f}",
        f"{po * 1e3:.3f}", f"{po / pf - 1:+.1e}", 3)
row("sliding: rotating retraction", "Exudyn FE, extrapolated", "max error over history / peak", "—", "—",
    f"{np.max(np.abs(res.tip_deflection - fe)) / np.max(np.abs(fe)):.2%}", 3)
# V5
mc = flexarm.Model(LT, RHO, EI, hub_inertia=1.0)
for rtol in (1e-7, 1e-10):
    r = flexarm.simulate(mc, Free(1.8, 0.3), Free(-0.05, 0.3), 5.0, tip_deflection=-0.005, rtol=rtol, atol=rtol * 1e-3,
                         output_step=0.01)
    h = r.jacobi_integral
    row("V5 Jacobi integral, free joints", "conservation law", f"relative drift over 5 s, rtol = {rtol:g}", "0",
        f"{np.max(np.abs(h - h[0])) / np.max(np.abs(h)):.1e}", "—", 3)

print("| case | reference (source) | quantity | reference value | flexarm | error | k |")
print("|---|---|---|---|---|---|---|")
print("\n".join(rows))
