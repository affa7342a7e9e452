"""A 1 kHz control loop around the arm: flexarm.Simulator against the restart approach.

The loop: the paper's beam (``flexarm.Model(3.657, 4.015, 756.65, n_modes=3)``) with
``hub_inertia = 1.0`` kg m^2, the length locked at 1.8 m, the hub free and driven by a PD torque
T = -Kp (theta - theta_ref) - Kd theta_dot computed every 1 ms from the sampled outputs (zero-order
hold), theta_ref a 0.5 rad step at t = 0 and back to 0 at t = 5 s, for 10 s (10,000 steps).

* **stepper**: ``sim.step(1e-3, torque=T)`` per sample (``flexarm.Simulator``: one compiled
  DOP853 loop kept across steps, its step size carried over);
* **step_many**: the same PD law as state feedback in one compiled call
  (``sim.step_many(1e-3, 10_000, torque=Kp theta_ref(t), gain=G)``, G with Kp and Kd in the
  torque row): no Python between the samples;
* **restart**: ``flexarm.simulate`` per sample from the last state (``q0``/``q_rate0`` and
  ``Free(theta, theta_dot, T)``): a Problem, an initial step selection and a result per sample.
  By default over the first 1,000 samples only (``--restart-steps``; the cost per sample does
  not depend on the horizon), checked against the stepper on those samples.

Run: ``python benchmarks/stepper.py`` (~10 s on the project's machine). Prints microseconds per
step (including the Python call and the controller) for each, the ratio of the restart
approach to each (all measured in the same run), and the load average (other processes share
the cores: compare ratios, not absolute times, across runs).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

if "flexarm" not in sys.modules:
    try:
        import flexarm  # noqa: F401
    except ImportError:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
import flexarm  # noqa: E402

KP, KD = 40.0, 10.0
DT = 1e-3
L0 = 1.8


def reference(t):
    return 0.5 if t < 5.0 else 0.0


def run_stepper(model, n):
    sim = flexarm.Simulator(model, L0, flexarm.Free(0.0))
    o = sim.outputs
    tips = np.empty(n)
    t0 = time.perf_counter()
    for i in range(n):
        o = sim.step(DT, torque=-KP * (o.angle - reference(o.t)) - KD * o.angle_rate)
        tips[i] = o.tip_deflection
    wall = time.perf_counter() - t0
    assert sim.status == 0, sim.message
    return wall, tips


def run_step_many(model, n):
    sim = flexarm.Simulator(model, L0, flexarm.Free(0.0))
    k = model.n_modes
    gain = np.zeros((2, 2 * (k + 2)))
    gain[1, 1], gain[1, k + 3] = KP, KD  # torque row: theta and theta_dot
    # u_ff at step i = Kp theta_ref(t_i), t_i the step's start (the reference as the PD loop reads it)
    ff = KP * np.array([reference(i * DT) for i in range(n)])
    t0 = time.perf_counter()
    out = sim.step_many(DT, n, torque=ff, gain=gain)
    wall = time.perf_counter() - t0
    assert sim.status == 0, sim.message
    return wall, out.tip_deflection


def run_restart(model, n):
    th, thd, q, qd = 0.0, 0.0, np.zeros(model.n_modes), np.zeros(model.n_modes)
    tips = np.empty(n)
    t = 0.0
    t0 = time.perf_counter()
    for i in range(n):
        torque = -KP * (th - reference(t)) - KD * thd
        t1 = (i + 1) * DT
        r = flexarm.simulate(model, L0, flexarm.Free(th, thd, torque), t_end=t1, t_start=t, q0=q, q_rate0=qd,
                             output_step=DT)
        th, thd = r.angle[-1], r.angle_rate[-1]
        q, qd = r.s[-1, 2:], r.sdot[-1, 2:]
        tips[i] = r.tip_deflection[-1]
        t = t1
    wall = time.perf_counter() - t0
    return wall, tips


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=10_000, help="stepper samples (default 10,000 = 10 s)")
    ap.add_argument("--restart-steps", type=int, default=1_000, help="restart-approach samples (default 1,000)")
    ap.add_argument("--repeats", type=int, default=3, help="stepper repeats (the best is reported)")
    args = ap.parse_args(argv)
    model = flexarm.Model(3.657, 4.015, 756.65, n_modes=3, hub_inertia=1.0)
    print(f"flexarm {flexarm.__file__}")
    print(f"load average at start: {os.getloadavg()[0]:.2f}")
    run_stepper(model, 10)  # compile (or load numba's cache)
    run_step_many(model, 10)
    run_restart(model, 2)
    walls, walls_m = [], []
    for _ in range(args.repeats):
        wall, tips = run_stepper(model, args.steps)
        walls.append(wall)
        wall, tips_m = run_step_many(model, args.steps)
        walls_m.append(wall)
    best = min(walls)
    us_step = 1e6 * best / args.steps
    best_m = min(walls_m)
    us_many = 1e6 * best_m / args.steps
    wall_r, tips_r = run_restart(model, args.restart_steps)
    us_restart = 1e6 * wall_r / args.restart_steps
    m = min(args.restart_steps, args.steps)
    diff = np.max(np.abs(tips[:m] - tips_r[:m]))
    amp = np.max(np.abs(tips[:m]))
    print(f"stepper : {args.steps} steps in {best:.3f} s (best of {args.repeats}: "
          f"{', '.join(f'{w:.3f}' for w in walls)} s) = {us_step:.1f} us/step; max |u_tip| = {np.max(np.abs(tips)):.3e} m")
    print(f"step_many: {args.steps} steps in {best_m:.3f} s (best of {args.repeats}: "
          f"{', '.join(f'{w:.3f}' for w in walls_m)} s) = {us_many:.1f} us/step; "
          f"max |du_tip| against the stepper loop = {np.max(np.abs(tips_m - tips)) / np.max(np.abs(tips)):.1e} of the amplitude")
    print(f"restart : {args.restart_steps} steps in {wall_r:.3f} s = {us_restart:.1f} us/step "
          f"(10 s at 1 kHz: ~{us_restart * 1e-2:.1f} s)")
    print(f"ratio restart / stepper: {us_restart / us_step:.1f}x; restart / step_many: {us_restart / us_many:.1f}x")
    print(f"agreement over the first {m} samples: max |du_tip| = {diff:.2e} m = {diff / amp:.1e} of the amplitude")
    print(f"load average at end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
