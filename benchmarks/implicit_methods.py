"""Many modes: explicit DOP853, SciPy's implicit methods with the analytic Jacobian, and
quasi-static high modes, on the first 0.5 s of Fig 2 fast (L = 1.8 + 0.5 t, D = -5 mm).

    python benchmarks/implicit_methods.py [--k 3,12] [--t-end 0.5]      # ~1.5 min

Accuracy = max |tip - tip_ref| / max |tip_ref| against the all-dynamic model of the same k at
rtol = 1e-11 (DOP853, compiled path). The question it answers: does an implicit method with
an exact Jacobian beat the explicit one on the stiff, many-mode problem? (Here it does not:
the high modes are undamped oscillators, so any method that follows them to the tolerance
needs steps of the order of their period; quasi-static high modes remove them instead.)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

try:
    import flexarm
except ImportError:  # run from a source checkout without installing
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
    import flexarm
from flexarm.drives import ConstantRate

BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)


def run(model, t_end, **kw):
    t0 = time.perf_counter()
    r = flexarm.simulate(model, ConstantRate(1.8, 0.5), 0.0, t_end, tip_deflection=-0.005, output_step=t_end / 100,
                         **kw)
    return time.perf_counter() - t0, r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--k", default="3,12", help="comma-separated numbers of modes (default 3,12)")
    ap.add_argument("--t-end", type=float, default=0.5, help="simulated time [s] (default 0.5)")
    args = ap.parse_args(argv)
    t_end = args.t_end
    print(f"Fig 2 fast, first {t_end:g} s; rtol = 1e-8, atol = 1e-11 unless noted")
    print(f"{'k':>3} {'method':<34} {'wall':>9} {'nfev':>8} {'njev':>5} {'nlu':>6} {'accuracy':>9}")
    for k in (int(x) for x in args.k.split(",")):
        model = flexarm.Model(**BEAM, n_modes=k)
        _, ref = run(model, t_end, rtol=1e-11, atol=1e-14, dynamic_modes="all")
        amp = np.max(np.abs(ref.tip_deflection))
        rows = [("DOP853, compiled", dict(dynamic_modes="all")),
                ("DOP853, plain (SciPy)", dict(dynamic_modes="all", backend="plain"))]
        rows += [(f"{m}, plain, analytic Jacobian", dict(method=m, dynamic_modes="all")) for m in ("Radau", "BDF",
                                                                                                    "LSODA")]
        if k >= 6:
            rows.append(("DOP853, compiled, 4 dynamic + QS", dict(dynamic_modes=4)))
        for label, kw in rows:
            run(model, min(t_end, 0.01), **kw)  # warm-up (compilation, imports)
            wall, r = run(model, t_end, rtol=1e-8, atol=1e-11, **kw)
            acc = np.max(np.abs(r.tip_deflection - ref.tip_deflection)) / amp if r.status == 0 else float("nan")
            print(f"{k:>3} {label:<34} {wall:>8.3f}s {r.nfev:>8} {r.njev:>5} {r.nlu:>6} {acc:>9.1e}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
