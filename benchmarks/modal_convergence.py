"""How many modes does the tip deflection need? Fig 2 fast deployment (consistent model),
k = 3 ... 20 against k = 40, all on the compiled path at rtol 1e-9.

Run from the repository root:  python benchmarks/modal_convergence.py
Prints k, the max tip error over the history relative to the peak, RHS evaluations and the
integration wall time. (Used in docs/performance.md to justify a quasi-static treatment of
the high modes.)
"""

import numpy as np

import flexarm
from flexarm import ConstantRate

BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)


def run(k, t_eval):
    return flexarm.simulate(flexarm.Model(**BEAM, n_modes=k), ConstantRate(1.8, 0.5), 0.0, 3.6, tip_deflection=-0.005,
                            t_eval=t_eval, rtol=1e-9, atol=1e-12)


if __name__ == "__main__":
    te = np.arange(0, 3.6001, 0.01)
    ref = run(40, te)
    amp = np.max(np.abs(ref.tip_deflection))
    print(f"reference k = 40: {ref.nfev} evaluations, {ref.wall_time:.2f} s")
    print("k   error/peak   evaluations   integration wall")
    for k in (3, 4, 5, 6, 8, 10, 20):
        r = run(k, te)
        print(f"{k:<3} {np.max(np.abs(r.tip_deflection - ref.tip_deflection)) / amp:10.2e}   {r.nfev:11d}   "
              f"{r.wall_time * 1e3:9.1f} ms")
