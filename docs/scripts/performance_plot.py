"""Cost of the compiled path against simulated time, number of modes and ensemble size.

Run from the repository root:  python docs/scripts/performance_plot.py
Writes docs/figures/performance_scaling.png and prints the measured numbers.
"""

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import flexarm  # noqa: E402
from flexarm.drives import ConstantRate  # noqa: E402

OUT = Path(__file__).parents[2] / "docs" / "figures" / "performance_scaling.png"
BEAM = dict(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65)
TOL = dict(rtol=1e-8, atol=1e-11, output_step=0.01)


def timed(f, repeats=3):
    f()  # warm-up (compilation, caches)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t)
    return float(np.median(ts)), out


def main():
    model = flexarm.Model(**BEAM, variant="paper")
    # 1. simulated time: slow deployment L = 1.8 + 0.1 t
    spans = [1.0, 2.0, 4.0, 8.0, 16.0]
    t_span = [timed(lambda T=T: flexarm.simulate(model, ConstantRate(1.8, 0.1), 0.0, T, tip_deflection=-0.005,
                                                 **TOL))[0] for T in spans]
    # 2. modes: Fig 2 fast, all modes dynamic and with the automatic quasi-static high modes
    ks = [3, 5, 10, 20]
    ks_auto = [3, 5, 10, 12, 20, 40]
    t_k, nf_k, t_auto = [], [], []
    for k in ks:
        m = model.replace(n_modes=k)
        w, r = timed(lambda m=m: flexarm.simulate(m, ConstantRate(1.8, 0.5), 0.0, 3.6, tip_deflection=-0.005,
                                                  dynamic_modes="all", **TOL), repeats=1 if k > 10 else 3)
        t_k.append(w)
        nf_k.append(r.nfev)
    for k in ks_auto:
        m = model.replace(n_modes=k)
        t_auto.append(timed(lambda m=m: flexarm.simulate(m, ConstantRate(1.8, 0.5), 0.0, 3.6, tip_deflection=-0.005,
                                                         **TOL), repeats=1 if k == 10 else 3)[0])
    # 3. ensemble size: batch of Fig-2-like cases
    rng = np.random.default_rng(1)
    sizes = [10, 100, 400]
    t_b = []
    for n in sizes:
        rates = rng.uniform(0.05, 0.5, n)
        t_end = np.minimum(3.6, 0.95 * (3.657 - 1.8) / rates)
        models = [model.replace(tip_mass=float(x)) for x in rng.uniform(0, 3, n)]
        Ls = [ConstantRate(1.8, float(r)) for r in rates]
        Th = [ConstantRate(0.0, float(w)) for w in rng.uniform(0, 1, n)]
        t_b.append(timed(lambda: flexarm.simulate_batch(models, Ls, Th, t_end, tip_deflection=-0.005, **TOL),
                         repeats=1)[0])
    for name, xs, ys in (("simulated time [s]", spans, t_span), ("k, all dynamic", ks, t_k),
                         ("k, dynamic_modes='auto'", ks_auto, t_auto), ("ensemble size", sizes, t_b)):
        print(name, " ".join(f"{x:g}: {y * 1e3:.2f} ms" for x, y in zip(xs, ys)))
    print("nfev vs k:", dict(zip(ks, nf_k)))
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2))
    axes[0].loglog(spans, np.array(t_span) * 1e3, "o-")
    axes[0].set_xlabel("simulated time [s] (L = 1.8 + 0.1t)")
    axes[1].loglog(ks, np.array(t_k) * 1e3, "o-", label="all modes dynamic")
    axes[1].loglog(ks_auto, np.array(t_auto) * 1e3, "s-", label="auto (quasi-static above mode 4, k ≥ 12)")
    axes[1].loglog(ks, np.array(t_k[0]) * 1e3 * (np.array(ks) / 3.0) ** 3, "k:", label="∝ k³")
    axes[1].set_xlabel("modes k (Fig. 2 fast)")
    axes[1].legend(fontsize=7)
    axes[2].loglog(sizes, np.array(t_b) * 1e3, "o-", label="simulate_batch")
    axes[2].loglog(sizes, np.array(sizes) * t_b[0] / sizes[0] * 1e3, "k:", label="∝ n")
    axes[2].set_xlabel("cases in the ensemble")
    axes[2].legend(fontsize=7)
    from matplotlib.ticker import LogLocator, NullFormatter, ScalarFormatter

    for ax, ticks in zip(axes, (spans, [3, 5, 10, 20, 40], sizes)):
        ax.set_xticks(ticks)
        ax.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_major_formatter(ScalarFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.set_ylabel("wall [ms]")
        ax.grid(alpha=0.3, which="both")
    fig.suptitle("flexarm compiled path, rtol = 1e-8 (2-core machine)", fontsize=9)
    fig.tight_layout()
    fig.savefig(OUT, dpi=90)
    print("wrote", OUT)


if __name__ == "__main__":
    main()
