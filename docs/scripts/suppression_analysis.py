"""The root-locus tables of docs/control.md, "Why root-strain-rate feedback did not suppress":
closed-loop poles of the example's arm (the paper's beam, free hub J_h = 1 kg m^2, PD 300/100)
on the linear model (flexarm.linearize) at 1.8, 2.7 and 3.6 m, for root-strain-rate feedback
(T += g d(eps)/dt) and for the strain fed into the hub reference (the PD on theta + a w_f, w the
tip angle estimated from the root strain, low-passed at wc). Each mode is followed from the PD
alone as the gain grows (continuation), so "slow" and "first flexible" keep their identity.

    PYTHONPATH=src python docs/scripts/suppression_analysis.py [--feedforward]

With --feedforward it also runs the example's deployment with a length-scheduled feed-forward
inertia J(L) = J_h + rho (L^3 + (L_t - L)^3)/3 in place of the mid-length one (a note of
docs/control.md; not a built-in option).
"""

import numpy as np
from scipy.optimize import linear_sum_assignment

import flexarm
from flexarm.model.modes import cantilever_roots

MODEL = flexarm.Model(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65, hub_inertia=1.0,
                      n_modes=3)
KP, KD, H = 300.0, 100.0, 0.05
SYS = {L: flexarm.linearize(MODEL, L, hub="free", outputs=["root_strain", "tip_deflection"], section_height=H)
       for L in (1.8, 2.7, 3.6)}


def closed(L, kp=KP, kd=KD, alpha=0.0, wc=5.0, g=0.0):
    s = SYS[L]
    A, B, ce = s.A, s.B[:, 0], s.C[0]
    labels = list(s.state_labels)
    n = len(labels)
    th = np.zeros(n)
    th[labels.index("theta")] = 1.0
    w = ce * 2.0 * L / (cantilever_roots(1)[0] ** 2 * H)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[n, :n], M[n, n] = wc * w, -wc
    K = -kp * np.r_[th, alpha] - kd * np.r_[th @ A + alpha * wc * w, -alpha * wc] + g * np.r_[ce @ A, 0.0]
    M[:n, :] += np.outer(B, K)
    return M


def follow(path, start=None, steps=300):
    ev = np.linalg.eigvals(path(0.0))
    if start is not None:
        ev = ev[linear_sum_assignment(np.abs(start[:, None] - ev[None, :]))[1]]
    for x in np.linspace(0.0, 1.0, steps)[1:]:
        e = np.linalg.eigvals(path(x))
        ev = e[linear_sum_assignment(np.abs(ev[:, None] - e[None, :]))[1]]
    return ev


def identify(L):
    """PD-alone poles, followed from the open loop (kp = kd = 0): the rigid pair becomes the slow
    hub-beam mode, the first bending pair the first flexible mode."""
    e_open = np.linalg.eigvals(closed(L, 0.0, 0.0))
    e_pd = follow(lambda x: closed(L, x * KP, x * KD))
    slow = next(i for i in range(len(e_open)) if abs(e_open[i]) < 1e-6 and e_pd[i].imag > 0)
    first = next(i for i in np.argsort(np.abs(e_open.imag)) if e_open[i].imag > 1e-6)
    return e_pd, slow, first


def fmt(p):
    return f"{abs(p):5.2f} rad/s, ζ {-p.real / abs(p):.3f}"


def table(name, values, law):
    print(f"\n{name}")
    print("| L [m] | " + " | ".join(str(v) for v in values) + " |")
    print("|---|" + "---|" * len(values))
    for L in SYS:
        e_pd, slow, first = identify(L)
        cells_s, cells_f = [], []
        for v in values:
            e = follow(lambda x: law(L, v, x), start=e_pd)
            mark = "" if e.real.max() < 0 else " **unstable**"
            cells_s.append(fmt(e[slow]) + mark)
            cells_f.append(fmt(e[first]) + mark)
        print(f"| {L} slow | " + " | ".join(cells_s) + " |")
        print(f"| {L} first flexible | " + " | ".join(cells_f) + " |")


def feedforward_runs():
    import math
    from pathlib import Path

    from flexarm.sampled import PDTracking, Sum, simulate_sampled

    sc = flexarm.load_scenario(Path(__file__).parents[2] / "examples" / "control_deploy_slew.toml")
    model, (length, angle) = sc.model(), sc.drives()
    ref = flexarm.Smooth(0.0, math.pi / 2, 4.0)
    J_mid = 28.5155

    def scheduled_ff(t, m):
        L = m["length"]
        J = model.hub_inertia + model.mass_per_length * (L ** 3 + (model.total_length - L) ** 3) / 3.0
        return {"torque": (J - J_mid) * ref.evaluate(t)[2]}

    for name, strain in (("PD", {}), ("PD, strain into the reference", dict(strain_gain=1.0, strain_cutoff=5.0,
                                                                             section_height=H))):
        for ff in (False, True):
            pd = PDTracking("angle", ref, KP, KD, inertia=J_mid, **strain)
            r = simulate_sampled(model, length, angle, 8.0, controller=Sum(pd, scheduled_ff) if ff else pd,
                                 sample_time=1e-3, sensors=["length", "angle", "angle_rate", "root_strain"],
                                 section_height=H)
            u = r.result.tip_deflection
            print(f"{name:32s} feed-forward {'J(L)' if ff else 'J(2.7 m)':8s}: peak |u| {1e3 * abs(u).max():6.1f} mm, "
                  f"residual {1e3 * 0.5 * np.ptp(u[r.t > 5.0]):5.1f} mm, peak |T| {abs(r.commands['torque']).max():5.1f} N m")


if __name__ == "__main__":
    import sys

    if "--feedforward" in sys.argv:
        feedforward_runs()
        sys.exit()
    for L in SYS:
        e_pd, slow, first = identify(L)
        s = SYS[L]
        ev, V = np.linalg.eig(closed(L))
        n = len(s.state_labels)
        for label, i in (("slow", slow), ("first flexible", first)):
            j = np.argmin(np.abs(ev - e_pd[i]))
            tip = s.C[1] @ V[:n, j]
            th = V[list(s.state_labels).index("theta"), j]
            print(f"L = {L}: PD alone, {label}: {fmt(e_pd[i])}, |u(L)| / |L theta| = {abs(tip) / abs(L * th):.2f}")
        beta = cantilever_roots(1)[0]
        wcl = beta ** 2 / L ** 2 * np.sqrt(MODEL.flexural_rigidity / MODEL.mass_per_length)
        print(f"        clamped-free first bending frequency {wcl:.2f} rad/s; C_eps A B = "
              f"{s.C[0] @ s.A @ s.B[:, 0]:.3e} 1/(N m s^2)")
    table("strain-rate gain g [N m s]", [-1000.0, 0.0, 1000.0, 2000.0],
          lambda L, g, x: closed(L, g=x * g))
    table("strain into the reference, a (wc = 5 rad/s)", [0.5, 1.0, 1.5],
          lambda L, a, x: closed(L, alpha=x * a))
