"""A user-defined hub motion and a feedback-controlled prismatic joint.

The hub follows a user profile theta(t) (any callable returning position, rate and
acceleration); the prismatic joint is force-driven by a PD controller on L that tracks
2.5 m. Such runs take the plain path (Python callables), with progress reporting.

Run:  python examples/custom_drive_feedback.py
"""

import math

import flexarm
from flexarm import Free, UserProfile

model = flexarm.Model(total_length=3.657, mass_per_length=4.015, flexural_rigidity=756.65,
                      hub_inertia=1.0, tip_mass=0.5, n_modes=4)          # consistent model


def hub(t):  # rad, rad/s, rad/s^2: a smooth 0.5 rad swing
    w = 2 * math.pi / 4.0
    return 0.25 * (1 - math.cos(w * t)), 0.25 * w * math.sin(w * t), 0.25 * w * w * math.cos(w * t)


def pd_force(t, s, sdot, kp=400.0, kd=120.0, target=2.5):  # N, s = [L, theta, q...]
    return kp * (target - s[0]) - kd * sdot[0]


res = flexarm.simulate(model, Free(1.8, 0.0, pd_force), UserProfile(hub), 4.0, tip_deflection=-0.005)
print(res.summary())
print(f"final L = {res.length[-1]:.4f} m (target 2.5 m); peak hub torque {abs(res.torque).max():.1f} N m")
