"""Scenario files: one simulation of the sliding, rotating beam described in TOML (SI units).

A scenario names the beam, the hub, the tip mass, gravity, the discretization, the motion
(or load) of both joints, the initial deflection and the integrator settings; nothing in it
is ever evaluated as code. Load it with :func:`load_scenario` (a path or an already-parsed
dict) and run it with :func:`run_scenario` or :meth:`Scenario.run`::

    >>> import flexarm
    >>> sc = flexarm.load_scenario("deploy.toml")                  # doctest: +SKIP
    >>> res = sc.run(t_end=1.0)                                    # doctest: +SKIP
    >>> fast = sc.replace(**{"motion.length.rate": 1.0})           # doctest: +SKIP

File format (every key in SI units; "Al-Bedoor & Khulief 1996" equation numbers)::

    title = "optional free text"
    description = "optional free text"

    [beam]                       # required
    total_length = 3.657         # Lt [m], > 0: free part L plus the part behind the hub
    mass_per_length = 4.015      # rho [kg/m], > 0
    flexural_rigidity = 756.65   # EI [N m^2], > 0 (strain energy, eq 22)

    [hub]                        # optional
    inertia = 0.0                # Jh [kg m^2], >= 0, default 0 (kinetic energy, eqs 13-21)

    [tip]                        # optional
    mass = 0.0                   # m_e [kg], >= 0, default 0 (point mass at x = L)

    [environment]                # optional
    gravity = 0.0                # g [m/s^2], default 0 = horizontal plane (eqs 23-24)

    [model]                      # optional
    n_modes = 3                  # k [-], integer 1..60, default 3 (assumed modes, eq 3)
    tip_stiffening = "paper"     # "paper" (eqs 28, 41) or "consistent", default "paper"

    [motion.length]              # required: the prismatic joint, coordinate L [m]
    profile = "constant_rate"
    initial = 1.8                # [m], must lie in (0, total_length)
    rate = 0.5                   # [m/s]

    [motion.angle]               # required: the revolute joint, coordinate theta [rad]
    profile = "constant"
    initial = 0.0                # [rad]

    [initial]                    # optional; default start = "auto" (the static equilibrium with
                                 # gravity on the deflection, else the undeflected beam at rest)
    tip_deflection = -0.005      # D [m]: static tip-load shape of eq 47, projected by eq 48
    # q = [...]                  # or modal coordinates q_i [m kg^1/2] (n_modes entries)
    # q_rate = [...]             # modal rates [m kg^1/2 / s] (with either of the above)

    [simulation]                 # required
    t_end = 3.6                  # [s], > 0
    output_step = 0.005          # [s], > 0         (default: flexarm.simulate's)
    rtol = 1e-9                  # [-], > 0          (default: flexarm.simulate's)
    atol = 1e-12                 # [-], > 0          (default: flexarm.simulate's)
    method = "DOP853"            # one of flexarm.integrate.METHODS
    min_length = 0.2             # [m], in (0, total_length) (default 0.05 total_length)
    max_deflection_ratio = 0.25  # [-], > 0          (default 0.25)
    dynamic_modes = "auto"       # "auto", "all" or 1..n_modes: the higher modes are quasi-static

    [sweep]                      # optional: a list of cases (a parameter sweep), see below
    mode = "grid"                # "grid" (every combination, default) or "zip" (element-wise)
    "motion.length.rate" = [0.05, 0.1, 0.2]   # [m/s] any dotted key that Scenario.replace takes
    "tip.mass" = [0.0, 1.0, 3.0]              # [kg]

Profiles of ``[motion.length]`` / ``[motion.angle]`` (positions in m or rad, rates in m/s
or rad/s; see :mod:`flexarm.drives`):

=================  ==========================================  ==========================
profile            keys (optional ones with their default)      drive
=================  ==========================================  ==========================
``constant``       initial                                      :class:`~flexarm.drives.Constant`
``constant_rate``  initial, rate                                :class:`~flexarm.drives.ConstantRate`
``smooth``         initial, final, duration [s], start [s] = 0  :class:`~flexarm.drives.Smooth`
``sinusoid``       initial, amplitude, frequency [Hz], phase    :class:`~flexarm.drives.Sinusoid`
                   [rad] = 0
``spin_up``        final_rate, duration [s], initial = 0        :class:`~flexarm.drives.SpinUp`
``free``           initial, rate = 0, and ``force`` [N] on      :class:`~flexarm.drives.Free`
                   motion.length or ``torque`` [N m] on         (constant applied load)
                   motion.angle, = 0
=================  ==========================================  ==========================

Sweeps. The optional ``[sweep]`` table turns the file into a list of cases: every other key in
it is a dotted scenario key (quoted, ``"tip.mass"``; an unquoted ``tip.mass`` works as well,
TOML reads it as a nested table) with a non-empty array of values, each value as it would be
written at that key (numbers, strings, arrays, inline tables for a whole table such as
``"motion.angle" = [{profile = "constant", initial = 0.0}, ...]``). ``mode = "grid"`` (default)
runs the Cartesian product, in the order of :func:`itertools.product` over the keys as written
(the last key varies fastest); ``mode = "zip"`` takes the i-th value of every key (the arrays
must have equal lengths). Each case is ``base.replace(**{key: value, ...})`` with the rules of
:meth:`Scenario.replace` (a profile change drops the keys the new profile does not take, ...).
Every case is validated when the file is loaded (at most ``MAX_SWEEP_CASES`` cases); a bad
value is reported as ``sweep.tip.mass[2]: must be >= 0, got -1.0`` (plus the case when several
keys are swept), a bad combination as ``sweep: case 7 (...): <key>: <reason>``. The rest of
the file, without ``[sweep]``, is the *base case*: :meth:`Scenario.run`, :meth:`Scenario.model`,
``flexarm run`` and the other single-run commands use it; :meth:`Scenario.cases` lists the
cases and :func:`run_sweep` (``flexarm sweep``) runs them all, in one parallel compiled batch
(:func:`flexarm.simulate_batch`) when they allow it.

Every problem raises :class:`ScenarioError` (a ``ValueError``) whose message starts with the
full dotted key (``beam.flexural_rigidity: must be > 0, got -1.0``) and names the file when
the scenario was read from one.

Layout: :mod:`~flexarm.scenario.schema` (the key tables, units, comments, ScenarioError),
:mod:`~flexarm.scenario.validate` (the checks), :mod:`~flexarm.scenario.tomlio` (TOML parsing
and writing), :mod:`~flexarm.scenario.scenario` (Scenario, loading, running, the expansion of
``[sweep]``), :mod:`~flexarm.scenario.sweep` (run_sweep, SweepResult). The names below are the
public API; the submodules' other names are for the package itself.
"""

from .schema import PROFILES, ScenarioError
from .scenario import MAX_SWEEP_CASES, SWEEP_MODES, Scenario, default_scenario, load_scenario, run_scenario
from .sweep import SweepResult, run_sweep

__all__ = [
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "run_scenario",
    "default_scenario",
    "run_sweep",
    "SweepResult",
    "PROFILES",
    "SWEEP_MODES",
    "MAX_SWEEP_CASES",
]
