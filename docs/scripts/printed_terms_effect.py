#!/usr/bin/env python
"""Effect of each printed difference of AK96 eqs 45-46 on the paper's figures (docs/theory.md).

Run from the repository root (about 10-15 min on one core):

    PYTHONPATH=src:tests/reference python docs/scripts/printed_terms_effect.py > printed_effect.md

For every paper case (``src/flexarm/data/paper/*.toml``, Figs 2-7, plus the no-rotation
baseline of the Fig 5 statement) it integrates the equations of the test-only
``tests/reference/printed_eom.py`` with ``scipy.integrate.solve_ivp`` (DOP853, rtol 1e-9,
atol 1e-12): prescribed joints take (L, L_dot, L_ddot) and (theta, theta_dot, theta_ddot)
from the drives, the unknown accelerations (modal rows, plus any free joint) come from the
partition Mt_uu a_u = Q_u - b_u - Mt_up a_p. It prints Markdown tables:

1. the driver with every switch off against ``flexarm.simulate`` (validates the driver);
2. the eq 46 switches: max |Delta u(L)| per case [mm] and relative to the case's peak |u(L)|;
3. whether the paper's qualitative statements (``flexarm.paper.FIGURES[...].check``) still
   hold with each switch;
4. the eq 45 switches: with both joints prescribed (every paper case) the theta row is not
   integrated, so u(L) is unchanged by construction; the table gives the change of the hub
   torque T that the row returns, and Delta u(L) for one force-driven variant (not a paper
   case: Fig 7 with end mass, hub free with T = 0, J_h = 6.5 kg m^2, theta_dot(0) = 0.785 rad/s).
"""

from __future__ import annotations

import sys
import time
from types import SimpleNamespace

import numpy as np
from scipy.integrate import solve_ivp

import flexarm
from flexarm.drives import Free
from flexarm.paper import FIGURES, load_paper_scenario
from flexarm.integrate import initial_state
from printed_eom import EQ45_FLAGS, EQ46_FLAGS, READING_A, READING_B, PrintedAssembler

RTOL, ATOL = 1e-9, 1e-12
CASES = ["fig2_fast", "fig2_slow", "fig3_end_mass", "fig3_no_mass", "fig4_fast", "fig4_slow",
         "fig5_fast", "fig5_slow", "fig6_fast", "fig6_slow", "fig6_none", "fig7_end_mass", "fig7_no_mass"]
EXTRA = {"fig5_none": ("fig5_slow", {"motion.angle": {"profile": "constant", "initial": 0.0}})}
#: eq 46 configurations measured: each flag alone, and the two readings with all their flags
CONFIGS = {f: (f,) for f in EQ46_FLAGS}
CONFIGS["reading B (all)"] = READING_B
CONFIGS["reading A (all)"] = READING_A


def scenario(key):
    if key in EXTRA:
        base, changes = EXTRA[key]
        return load_paper_scenario(base).replace(changes)
    return load_paper_scenario(key)


def integrate(model, length, angle, kw, flags=(), t_eval=None):
    """solve_ivp of the printed-switch equations; returns (t, s, sdot, sddot, asm)."""
    asm = PrintedAssembler(model, **{f: True for f in flags})
    n = model.n_modes + 2
    drives = (length, angle)
    pres = [i for i in (0, 1) if drives[i].prescribed]
    unk = [i for i in range(n) if i not in pres]
    y0 = initial_state(model, length, angle, q0=kw.get("q0"), q_rate0=kw.get("q_rate0"),
                       tip_deflection=kw.get("tip_deflection"))[:2 * n]
    t_end = kw["t_end"]
    if t_eval is None:
        step = kw.get("output_step", t_end / 1000.0)
        t_eval = np.minimum(step * np.arange(int(np.floor(t_end / step + 1e-9)) + 1), t_end)
    Q = np.zeros(n)

    def accel(t, y):
        s, sd = y[:n].copy(), y[n:].copy()
        acc = np.zeros(n)
        for i in pres:
            s[i], sd[i], acc[i] = drives[i].evaluate(t)
        for i in (0, 1):
            if i not in pres:
                Q[i] = drives[i].value(t, s, sd)
        M, b = asm(s, sd)
        rhs = Q[unk] - b[unk] - M[np.ix_(unk, pres)] @ acc[pres]
        acc[unk] = np.linalg.solve(M[np.ix_(unk, unk)], rhs)
        return s, sd, acc

    def f(t, y):
        _, sd, acc = accel(t, y)
        return np.concatenate([sd, acc])

    sol = solve_ivp(f, (0.0, t_end), y0, method="DOP853", rtol=RTOL, atol=ATOL, t_eval=t_eval)
    if sol.status != 0:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    out = [accel(t, y) for t, y in zip(sol.t, sol.y.T)]
    S, SD, A = (np.array([o[j] for o in out]) for j in range(3))
    return sol.t, S, SD, A, asm


def tip(model, S):
    return (S[:, 2:] @ model.integrals.tip) / np.sqrt(model.mass_per_length * S[:, 0])


def torque(model, S, SD, A, flags):
    asm = PrintedAssembler(model, **{f: True for f in flags})
    out = np.empty(len(S))
    for j, (s, sd, a) in enumerate(zip(S, SD, A)):
        M, b = asm(s, sd)
        out[j] = M[1] @ a + b[1]
    return out


def md_table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def noop(model, length, angle, flag):
    """True when a flag's printed term vanishes identically in a case (no tip mass for a tip
    term, no hub rate for a theta_dot term): its effect is then exactly zero, not run."""
    tipterm = "tip" in flag
    rotating = angle.prescribed and any(abs(angle.evaluate(t)[1]) > 0 for t in (0.0, 1.0))
    if tipterm and model.tip_mass == 0.0:
        return True
    if "thd" in flag and not rotating:
        return True
    return False


def main():
    t_start = time.perf_counter()
    log = lambda *a: print(*a, file=sys.stderr, flush=True)  # noqa: E731
    base = {}
    val_rows = []
    keys = CASES + list(EXTRA)
    for key in keys:
        sc = scenario(key)
        model, (length, angle), kw = sc.model(), sc.drives(), sc.simulate_kwargs()
        t0 = time.perf_counter()
        t, S, SD, A, _ = integrate(model, length, angle, kw)
        wall = time.perf_counter() - t0
        u = tip(model, S)
        ref = flexarm.simulate(model, length, angle, **kw)
        n = min(len(ref.t), len(t))
        assert np.allclose(ref.t[:n], t[:n])
        err = np.max(np.abs(ref.tip_deflection[:n] - u[:n]))
        peak = np.max(np.abs(u))
        val_rows.append((key, f"{peak * 1e3:.4f}", f"{err:.2e}", f"{err / peak:.1e}", f"{wall:.1f}"))
        base[key] = SimpleNamespace(t=t, S=S, SD=SD, A=A, u=u, peak=peak, model=model, length=length,
                                    angle=angle, kw=kw)
        log(f"baseline {key}: {wall:.1f} s, driver vs simulate {err / peak:.1e}")

    print("### Driver check (all switches off) against `flexarm.simulate`\n")
    print(md_table(["case", "peak abs u(L) [mm]", "max abs diff [m]", "relative to peak", "driver wall [s]"],
                   val_rows))

    # ---------------------------------------------------------------- eq 46 switches
    effect = {}
    runs = {}
    for name, flags in CONFIGS.items():
        runs[name] = {}
        for key in keys:
            B = base[key]
            if all(noop(B.model, B.length, B.angle, f) for f in flags):
                effect[name, key] = 0.0
                runs[name][key] = SimpleNamespace(t=B.t, tip_deflection=B.u)
                continue
            t0 = time.perf_counter()
            t, S, SD, A, _ = integrate(B.model, B.length, B.angle, B.kw, flags, t_eval=B.t)
            u = tip(B.model, S)
            effect[name, key] = np.max(np.abs(u - B.u))
            runs[name][key] = SimpleNamespace(t=t, tip_deflection=u)
            log(f"{name} {key}: {time.perf_counter() - t0:.1f} s, max du = {effect[name, key]:.3e}")

    print("\n### Eq 46 switches: max abs Delta u(L) [mm] (relative to the case's peak abs u(L))\n")
    rows = []
    for key in CASES:
        rows.append([key] + [("0 (term vanishes)" if effect[name, key] == 0.0 else
                              f"{effect[name, key] * 1e3:.3g} ({effect[name, key] / base[key].peak:.1%})")
                             for name in CONFIGS])
    print(md_table(["case"] + [f"`{n}`" if n in EQ46_FLAGS else n for n in CONFIGS], rows))

    print("\n### The paper's statements (flexarm.paper checks) with each eq 46 switch\n")
    base_res = {k: SimpleNamespace(t=base[k].t, tip_deflection=base[k].u) for k in keys}
    rows = []
    for fig in ("fig2", "fig3", "fig4", "fig5", "fig6", "fig7"):
        check = FIGURES[fig].check
        cells = []
        for res in [base_res] + [runs[n] for n in CONFIGS]:
            fs = check(res)
            ok = all(x.supported for x in fs)
            cells.append(("supported" if ok else "NOT supported") + (f" ({fs[0].detail})" if fs[0].detail else ""))
        rows.append([fig] + cells)
    print(md_table(["figure", "implemented"] + [f"`{n}`" if n in EQ46_FLAGS else n for n in CONFIGS], rows))

    # ---------------------------------------------------------------- eq 45 switches
    print("\n### Eq 45 switches: change of the hub torque T (both joints prescribed), max abs Delta T [N m] "
          "(relative to the case's peak abs T)\n")
    rows = []
    for key in CASES:
        B = base[key]
        T0 = torque(B.model, B.S, B.SD, B.A, ())
        Tpk = np.max(np.abs(T0))
        cells = []
        for f in EQ45_FLAGS:
            d = np.max(np.abs(torque(B.model, B.S, B.SD, B.A, (f,)) - T0))
            cells.append("0" if d == 0.0 else f"{d:.3g} ({d / Tpk:.1e})")
        cells.append(f"{np.max(np.abs(torque(B.model, B.S, B.SD, B.A, EQ45_FLAGS) - T0)):.3g}")
        rows.append([key, f"{Tpk:.3g}"] + cells)
    print(md_table(["case", "peak abs T [N m]"] + [f"`{f}`" for f in EQ45_FLAGS] + ["all eq 45"], rows))

    # one force-driven variant (not a paper case) in which the theta row is integrated
    sc = load_paper_scenario("fig7_end_mass").replace({"hub.inertia": 6.5})
    model, (length, _), kw = sc.model(), sc.drives(), sc.simulate_kwargs()
    hub = Free(0.0, rate=0.785, load=0.0)
    t, S, SD, A, _ = integrate(model, length, hub, kw)
    u0 = tip(model, S)
    ref = flexarm.simulate(model, length, hub, **kw)
    err = np.max(np.abs(ref.tip_deflection - u0)) / np.max(np.abs(u0))
    rows = [("none (implemented)", f"{np.max(np.abs(u0)) * 1e3:.4f}", f"driver vs simulate {err:.1e}",
             f"{np.ptp(S[:, 1] - 0.785 * t):.3g}")]
    for flags in [(f,) for f in EQ45_FLAGS] + [EQ45_FLAGS]:
        t1, S1, *_ = integrate(model, length, hub, kw, flags, t_eval=t)
        d = np.max(np.abs(tip(model, S1) - u0))
        dth = np.max(np.abs(S1[:, 1] - S[:, 1]))
        rows.append((" + ".join(f"`{f}`" for f in flags) if len(flags) == 1 else "all eq 45",
                     f"{np.max(np.abs(tip(model, S1))) * 1e3:.4f}", f"{d * 1e3:.3g} mm ({d / np.max(np.abs(u0)):.1%})",
                     f"{dth:.3g}"))
    print("\n### Eq 45 switches with a free hub (not a paper case: Fig 7 with end mass, hub free with T = 0, "
          "J_h = 6.5 kg m^2, theta_dot(0) = 0.785 rad/s)\n")
    print(md_table(["switch", "peak abs u(L) [mm]", "max abs Delta u(L)", "max abs Delta theta [rad] "
                    "(first row: spread of theta - 0.785 t)"], rows))
    log(f"total {time.perf_counter() - t_start:.0f} s")


if __name__ == "__main__":
    main()
