"""Frozen-time modal analysis: frequencies against the free length and the hub rate, with the
hub locked and free, and the first mode shape.

Run:  python examples/campbell_and_modes.py
"""

import numpy as np

import flexarm
from flexarm.analysis import exact_cantilever_frequencies, modal_analysis

model = flexarm.Model(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65,
                      hub_inertia=2.0, tip_mass=1.0, n_modes=5)
for L in (1.0, 2.0, 3.0):
    locked = modal_analysis(model, L, angle_rate=1.0)
    free = modal_analysis(model, L, angle_rate=1.0, hub="free")
    exact = exact_cantilever_frequencies(model, L)
    print(f"L = {L} m: locked {np.round(locked.frequencies[:3], 3)}  free hub {np.round(free.frequencies[:3], 3)}"
          f"  cantilever at rest {np.round(exact[:3], 3)} rad/s")
x, u = modal_analysis(model, 2.0).shape(0)
print("first mode shape at L = 2 m (x [m], u normalized):", np.round(x[::20], 2), np.round(u[::20], 3))
