"""Motion planning: rest-to-rest moves of both joints that leave (nearly) no vibration.

* :mod:`.shapers` — ZV, ZVD, ZVDD, EI input shapers (closed forms) and their residual ratio;
* :mod:`.modal` — the design frequencies at a frozen length, the length schedule, and the
  vibration left in a final state (modal amplitudes, energy, tip amplitude);
* :mod:`.shaping` — shaped commands sum_i A_i x(t - t_i) of any rest-to-rest profile as compiled
  piecewise polynomials (fixed or length-scheduled impulse times);
* :mod:`.optimize` — :func:`plan_motion`, optimization on the nonlinear model through
  :func:`flexarm.simulate_batch` (finite-difference gradients, limits, robust and minimum-time).
"""

from .modal import FinalStateResidual, design_mode, length_schedule  # noqa: F401
from .optimize import LIMIT_KEYS, PlanResult, kinematic_min_duration, plan_motion  # noqa: F401
from .shapers import SHAPERS, Shaper, ei, residual_ratio, shaper, zv, zvd, zvdd  # noqa: F401
from .shaping import ShapedProfile, shape  # noqa: F401
