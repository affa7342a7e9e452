"""Sweep the deployment rate and the tip mass with simulate_batch; plot the peak tip deflection.

Run:  python examples/sweep_deployment_rate.py [--quick]
Writes sweep_deployment_rate.png and .csv in the current directory.
"""

import sys

import numpy as np

import flexarm
from flexarm import ConstantRate

quick = "--quick" in sys.argv
rates = np.linspace(0.05, 0.5, 4 if quick else 19)          # m/s
tip_masses = np.array([0.0, 1.0, 2.0, 3.0])                  # kg
base = flexarm.Model(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65, variant="paper")

models, drives, t_end = [], [], []
for me in tip_masses:
    for r in rates:
        models.append(base.replace(tip_mass=float(me)))
        drives.append(ConstantRate(1.8, float(r)))
        t_end.append(min(3.6, 0.95 * (3.657 - 1.8) / r))  # stay inside 0 < L < Lt
results = flexarm.simulate_batch(models, drives, 0.0, t_end, tip_deflection=-0.005, output_step=0.01, rtol=1e-8,
                                 atol=1e-11)
peak = np.array([np.max(np.abs(r.tip_deflection)) for r in results]).reshape(len(tip_masses), len(rates))
assert all(r.success for r in results), [r.message for r in results if not r.success]

np.savetxt("sweep_deployment_rate.csv", np.column_stack([rates, peak.T * 1e3]), delimiter=",",
           header="rate_m_s," + ",".join(f"peak_tip_mm_me{me:g}kg" for me in tip_masses), comments="")
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(figsize=(6, 4))
for me, row in zip(tip_masses, peak):
    ax.plot(rates, row * 1e3, "o-", label=f"tip mass {me:g} kg")
ax.set_xlabel("deployment rate [m/s]")
ax.set_ylabel("peak |tip deflection| [mm]")
ax.set_title("Paper beam, L = 1.8 + v t, D = -5 mm", fontsize=9)
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig("sweep_deployment_rate.png", dpi=100)
print(f"{len(results)} cases; wrote sweep_deployment_rate.png and .csv")
