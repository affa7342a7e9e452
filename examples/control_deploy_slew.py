"""Deploy and slew the paper's beam under sampled control (flexarm.simulate_sampled).

The paper's beam (L_t = 3.657 m, rho = 4.015 kg/m, EI = 756.65 N m^2) on a free hub with
J_h = 1 kg m^2: the length is prescribed (Smooth 1.8 -> 3.6 m over 4 s) while the hub, driven by
a torque sampled at 1 kHz, follows a Smooth 90 deg slew over the same 4 s. Three controllers:
PD alone (with the rigid inertia at mid-length as feed-forward), PD + root-strain-rate feedback,
and an LQR on the linear model at mid-length (full state measured, no observer). Prints peak and
residual (t > 5 s, half peak-to-peak) tip vibration, peak torque and the length joint's peak drive
force, and writes control_deploy_slew.png.

    PYTHONPATH=src python examples/control_deploy_slew.py
"""

import math

import numpy as np

import flexarm
from flexarm.plots import new_figure, save_figure

model = flexarm.Model(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65, hub_inertia=1.0,
                      n_modes=3)
D, T_END, TS, H = 4.0, 8.0, 1e-3, 0.05
length = flexarm.Smooth(1.8, 3.6, D)
slew = flexarm.Smooth(0.0, math.pi / 2, D)
L_mid = 2.7
J_mid = 1.0 + 4.015 * (L_mid**3 + (3.657 - L_mid)**3) / 3.0  # rigid arm about the hub [kg m^2]

pd = flexarm.PDTracking("angle", slew, kp=300.0, kd=100.0, inertia=J_mid)
gains = flexarm.lqr_gains(model, L_mid, {"theta": 3000.0, "theta_rate": 100.0, "q1_rate": 1000.0}, 1.0)
lqr = flexarm.LQR(gains, references={"angle": slew}, inertia={"angle": J_mid})
cases = {
    "PD": pd,
    "PD + strain rate": pd + flexarm.StrainRateFeedback(1000.0),
    "LQR": lqr,
}
sensors = ["length", "angle", "length_rate", "angle_rate", "tip_deflection", "root_strain",
           "q1", "q2", "q3", "q1_rate", "q2_rate", "q3_rate"]
runs = {}
print(f"{'controller':18s} {'peak |u| [mm]':>14s} {'residual [mm]':>14s} {'peak |T| [N m]':>15s} "
      f"{'peak |F| [N]':>13s}")
for name, ctl in cases.items():
    r = flexarm.simulate_sampled(model, length, flexarm.Free(0.0), T_END, controller=ctl, sample_time=TS,
                                 sensors=sensors, section_height=H)
    runs[name] = r
    u = r.truth["tip_deflection"]
    late = u[r.t > D + 1.0]
    res = r.result
    print(f"{name:18s} {1e3 * abs(u).max():14.2f} {1e3 * 0.5 * np.ptp(late):14.3f} "
          f"{abs(res.torque).max():15.1f} {abs(res.force).max():13.1f}"
          + ("" if res.success else f"  ({res.message})"))

fig = new_figure("control_deploy_slew.png", (7, 5))
ax1, ax2 = fig.subplots(2, 1, sharex=True)
for name, r in runs.items():
    ax1.plot(r.t, 1e3 * r.truth["tip_deflection"], label=name, lw=0.8)
    ax2.plot(r.t, r.result.torque, lw=0.8)
ax1.set_ylabel("tip deflection [mm]")
ax2.set_ylabel("hub torque [N m]")
ax2.set_xlabel("t [s]")
ax1.legend(fontsize=8)
save_figure(fig, "control_deploy_slew.png", 100)
