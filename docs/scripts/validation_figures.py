"""Make the comparison figures of docs/validation.md (flexarm vs the Exudyn FE references).

Run from the repository root:  python docs/scripts/validation_figures.py
Writes docs/figures/validation_spinup.png and docs/figures/validation_sliding.png.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import flexarm  # noqa: E402
from flexarm.drives import ConstantRate, SpinUp  # noqa: E402

ROOT = Path(__file__).parents[2]
DATA = ROOT / "tests" / "data" / "exudyn"
OUT = ROOT / "docs" / "figures"


def spinup():
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4), sharey=True)
    for ax, ws in zip(axes, (4, 6, 10)):
        ref = np.genfromtxt(DATA / f"spinup_ws{ws}.csv", delimiter=",", names=True)
        model = flexarm.Model(10.000001, 1.2, 14000.0, n_modes=5)
        res = flexarm.simulate(model, 10.0, SpinUp(float(ws), 15.0), float(ref["t_s"][-1]), t_eval=ref["t_s"])
        ax.plot(ref["t_s"], ref["v_tip_m"], "k-", lw=2.5, alpha=0.35, label="Exudyn ANCF (32 el.)")
        ax.plot(res.t, res.tip_deflection, "C0-", lw=1, label="flexarm consistent, k = 5")
        ax.set_title(f"Kane spin-up, Ωs = {ws} rad/s", fontsize=9)
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("tip deflection (hub frame) [m]")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "validation_spinup.png", dpi=90)
    plt.close(fig)


def sliding():
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.4))
    ref = np.genfromtxt(DATA / "sliding_deploy.csv", delimiter=",", names=True)
    m = flexarm.Model(3.657, 4.015, 756.65, n_modes=3)
    q0 = m.static_modal_coordinates(1.8, -0.005)
    res = flexarm.simulate(m, ConstantRate(1.8, 0.5), 0.0, 3.6, q0=q0, q_rate0=-(0.5 / 1.8) * m.integrals.N @ q0,
                           t_eval=ref["t_s"])
    axes[0].plot(ref["t_s"], ref["v_tip_extrap_m"] * 1e3, "k-", lw=2.5, alpha=0.35, label="Exudyn (extrapolated)")
    axes[0].plot(res.t, res.tip_deflection * 1e3, "C0-", lw=1, label="flexarm, k = 3")
    axes[0].set_title("deployment L = 1.8 + 0.5t, D = -5 mm", fontsize=9)
    ref = np.genfromtxt(DATA / "sliding_retract.csv", delimiter=",", names=True)
    res = flexarm.simulate(m, ConstantRate(3.0, -0.2), ConstantRate(0.0, 0.785), 5.0, t_eval=ref["t_s"])
    axes[1].plot(ref["t_s"], ref["v_tip_extrap_m"] * 1e3, "k-", lw=2.5, alpha=0.35, label="Exudyn (extrapolated)")
    axes[1].plot(res.t, res.tip_deflection * 1e3, "C0-", lw=1, label="flexarm, k = 3")
    axes[1].set_title("retraction L = 3 - 0.2t, θ̇ = 0.785 rad/s", fontsize=9)
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.set_ylabel("tip deflection [mm]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "validation_sliding.png", dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    spinup()
    sliding()
    print("wrote", OUT / "validation_spinup.png", OUT / "validation_sliding.png")
