"""Deploy and slew the paper's beam under sampled control: the scenario file
examples/control_deploy_slew.toml (its [control] table, run by flexarm.simulate_sampled).

The paper's beam (L_t = 3.657 m, rho = 4.015 kg/m, EI = 756.65 N m^2) on a free hub with
J_h = 1 kg m^2: the length is prescribed (Smooth 1.8 -> 3.6 m over 4 s) while the hub, driven by
a torque sampled at 1 kHz, follows a Smooth 90 deg slew over the same 4 s. The file's [sweep] runs
five controllers: PD alone (with the rigid inertia at mid-length as feed-forward), PD +
root-strain-rate feedback, the PD with the low-passed root strain fed into its reference, an LQR on
the linear model at mid-length and an LQR gain-scheduled on the length (full state measured, no
observer). Prints peak and residual (t > 5 s, half peak-to-peak) tip vibration, peak torque and
the length joint's peak drive force (the table of docs/control.md), and writes
control_deploy_slew.png. The same from the command line: `flexarm sweep
examples/control_deploy_slew.toml`.

    PYTHONPATH=src python examples/control_deploy_slew.py
"""

from pathlib import Path

import numpy as np

import flexarm
from flexarm.plots import new_figure, save_figure

SCENARIO = Path(__file__).with_name("control_deploy_slew.toml")
LABELS = {("pd",): "PD", ("pd", "strain"): "PD + strain rate", ("pd_strain",): "PD, strain into ref.",
          ("lqr",): "LQR (2.7 m)", ("lqr_scheduled",): "LQR scheduled"}

sc = flexarm.load_scenario(SCENARIO)
settle = sc.control["controller"]["pd"]["reference"]["duration"] + 1.0  # residual window: t > 5 s
runs = {}
print(f"{'controller':22s} {'peak |u| [mm]':>14s} {'residual [mm]':>14s} {'peak |T| [N m]':>15s} "
      f"{'peak |F| [N]':>13s}")
for params, case in sc.cases():
    name = LABELS.get(tuple(params["control.active"]), " + ".join(params["control.active"]))
    res = case.run()  # flexarm.simulate_sampled: the rows are the samples
    runs[name] = res
    u = res.tip_deflection
    late = u[res.t > settle]
    print(f"{name:22s} {1e3 * abs(u).max():14.2f} {1e3 * 0.5 * np.ptp(late):14.3f} "
          f"{abs(res.torque).max():15.1f} {abs(res.force).max():13.1f}"
          + ("" if res.success else f"  ({res.message})"))

fig = new_figure("control_deploy_slew.png", (7, 5))
ax1, ax2 = fig.subplots(2, 1, sharex=True)
for name, res in runs.items():
    ax1.plot(res.t, 1e3 * res.tip_deflection, label=name, lw=0.8)
    ax2.plot(res.t, res.torque, lw=0.8)
ax1.set_ylabel("tip deflection [mm]")
ax2.set_ylabel("hub torque [N m]")
ax2.set_xlabel("t [s]")
ax1.legend(fontsize=8)
save_figure(fig, "control_deploy_slew.png", 100)
